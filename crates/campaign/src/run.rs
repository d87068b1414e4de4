//! A whole campaign: every case (and seed) through the method of the paper's Fig. 4
//! (virtual flight test, identification, validation), in parallel across cases.
//!
//! [`run_plan`] runs the jobs from one queue, longest records first, so that no thread idles
//! at the end; the airframe's validation responses are simulated alongside the first cases.
//! Each case's numerics are single-threaded, so the [`Report`] is the same for any thread
//! count. The caller sees progress and each finished case through a [`RunObserver`] (the
//! binary writes the case files from it); the report keeps only summaries, so a long
//! campaign runs in bounded memory.

use crate::error::{input, Result};
use crate::method::Method;
use crate::pipeline::{
    airframe_tests, excitation_samples, fly_batch, identify_flight, model_samples,
    reference_without_tests, validate_case, CaseOutcome, ExcitationReport, Flight, ParameterReport,
    Reference,
};
use crate::plan::Plan;
use ccar60_validate::{ModelSamples, TestResponses, Traces};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock, PoisonError};

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Number of noise seeds per case (seed, seed+1, ...).
    pub seeds: u64,
    /// Identification method (overrides the campaign's).
    pub method: Option<Method>,
    /// Validate every case (CCAR-60 objective tests).
    pub validate: bool,
    /// Keep the validation overlay traces and the whole noise-free record
    /// ([`fcs_law::ClosedLoopRun::truth`]) in each [`CaseOutcome`] handed to
    /// [`RunObserver::case_done`] (for plots); the checks do not depend on them. Without it a
    /// case keeps only its noise-free angle of attack
    /// ([`fcs_law::ClosedLoopRun::truth_alpha_rad`]), what the departure check and the summary
    /// read.
    pub keep_traces: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            seeds: 1,
            method: None,
            validate: true,
            keep_traces: false,
        }
    }
}

/// What a run tells its caller while it goes: the number of jobs before the first starts,
/// then each finished case (from worker threads, in any order). The default methods do
/// nothing; an error from either ends the run with that error.
pub trait RunObserver: Sync {
    /// The run is about to start `jobs` cases x seeds (after the reference trim succeeded).
    fn started(&self, jobs: usize) -> Result<()> {
        let _ = jobs;
        Ok(())
    }
    /// A case and seed is finished: its whole outcome (records included, dropped after this
    /// call) and the summary the report keeps. `index` is the case's index in the plan.
    fn case_done(
        &self,
        index: usize,
        outcome: &CaseOutcome,
        summary: &CaseSummary,
        reference: &Reference,
    ) -> Result<()> {
        let _ = (index, outcome, summary, reference);
        Ok(())
    }
}

/// A [`RunObserver`] that does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl RunObserver for Silent {}

/// What the report keeps of one case (the records are written and dropped, so that a long
/// campaign runs in bounded memory).
#[derive(Debug, Clone, Serialize)]
pub struct CaseSummary {
    /// Case id (`row01`, ... or the campaign file's `id`).
    pub id: String,
    /// Case name.
    pub name: String,
    /// Noise seed.
    pub seed: u64,
    /// Identification method.
    pub method: Method,
    /// Excitation.
    pub excitation: ExcitationReport,
    /// Parameters.
    pub parameters: BTreeMap<String, ParameterReport>,
    /// The names of `parameters` in the model's order (equation order, then regressor
    /// order), the order of the reports' tables.
    #[serde(skip)]
    pub parameter_order: Vec<String>,
    /// Validation (Table 2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation: Option<ccar60_validate::Validation>,
    /// Per-equation diagnostics.
    pub equations: BTreeMap<String, EquationSummary>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// Diagnosis of a failed stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Largest angle-of-attack excursion from trim, deg (true, not measured).
    pub alpha_excursion_deg: f64,
}

/// Equation diagnostics in the report.
#[derive(Debug, Clone, Serialize)]
pub struct EquationSummary {
    /// Samples used.
    pub samples: usize,
    /// Coefficient of determination.
    pub r_squared: f64,
    /// Residual RMS.
    pub residual_rms: f64,
    /// Condition number of the column-scaled regressor matrix.
    pub condition_number: f64,
    /// Largest variance-inflation factor.
    pub max_vif: f64,
    /// The regressors chosen by structure determination, in order of entry (empty when the
    /// equation has no candidates).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub selected: Vec<String>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Campaign name.
    pub campaign: String,
    /// Control law.
    pub law: String,
    /// Reference derivatives (the linearisation).
    pub reference: BTreeMap<String, f64>,
    /// Cases in campaign order, seeds inner.
    pub cases: Vec<CaseSummary>,
}

/// Each case's excitation for its seeds' flights: computed by the first seed to fly, copied
/// for the next, handed over (and so dropped) with the last. A case's seeds are adjacent in
/// the job queue, so only the cases in flight hold theirs.
struct Excitations<'p> {
    plan: &'p Plan,
    /// Per case: the samples once computed, and the seeds still to take them.
    slots: Vec<Mutex<(Option<Vec<f64>>, u64)>>,
}

impl<'p> Excitations<'p> {
    fn new(plan: &'p Plan, seeds: u64) -> Self {
        Excitations {
            plan,
            slots: plan
                .cases
                .iter()
                .map(|_| Mutex::new((None, seeds)))
                .collect(),
        }
    }

    /// Case `ci`'s excitation for one of its seeds.
    fn take(&self, ci: usize) -> Vec<f64> {
        let mut slot = self.slots[ci]
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let (cached, left) = &mut *slot;
        *left = left.saturating_sub(1);
        let samples = match cached.take() {
            Some(v) => v,
            None => excitation_samples(self.plan, &self.plan.cases[ci]),
        };
        if *left > 0 {
            *cached = Some(samples.clone());
        }
        samples
    }
}

/// Records longer than this fly alone: a batch holds its flights' records at once, and past
/// this length a batch would multiply the memory of a case (`MAX_CASE_MEMORY_BYTES`) for a
/// gain per sample no larger than that of a short record (100 000 samples: 1000 s at 100 Hz).
const BATCH_MAX_SAMPLES: usize = 100_000;

/// `order` (jobs, longest records first) cut into batches of up to `lanes` consecutive jobs;
/// a job of more than [`BATCH_MAX_SAMPLES`] samples is a batch of its own.
fn batches(order: &[usize], lanes: usize, samples: impl Fn(usize) -> usize) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    for &j in order {
        match out.last_mut() {
            Some(b)
                if b.len() < lanes
                    && samples(j) <= BATCH_MAX_SAMPLES
                    && samples(b[0]) <= BATCH_MAX_SAMPLES =>
            {
                b.push(j)
            }
            _ => out.push(vec![j]),
        }
    }
    out
}

/// The flights of a batch ([`fly_batch`]) for `jobs` jobs on `threads` threads: enough for
/// every thread to have a batch, at most the four lanes of one integration.
fn batch_lanes(jobs: usize, threads: usize) -> usize {
    jobs.div_ceil(threads.max(1)).clamp(1, 4)
}

fn summarise(o: &CaseOutcome, r: &Reference) -> CaseSummary {
    let alpha0 = r.trim.state.alpha_rad;
    let exc = o
        .run
        .truth_alpha()
        .iter()
        .map(|a| (a - alpha0).abs())
        .fold(0.0, f64::max)
        .to_degrees();
    let equations = o
        .estimates
        .as_ref()
        .map(|e| {
            e.equations
                .iter()
                .map(|q| {
                    (
                        q.name.clone(),
                        EquationSummary {
                            samples: q.samples,
                            r_squared: q.r_squared,
                            residual_rms: q.residual_rms,
                            condition_number: q.condition_number,
                            max_vif: q.max_vif,
                            selected: e
                                .structure
                                .iter()
                                .find(|st| st.equation == q.name)
                                .map(|st| st.selected.clone())
                                .unwrap_or_default(),
                        },
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    CaseSummary {
        id: o.id.clone(),
        name: o.name.clone(),
        seed: o.seed,
        method: o.method,
        excitation: o.excitation.clone(),
        parameters: o.parameters.clone(),
        parameter_order: o
            .estimates
            .as_ref()
            .map(|e| e.parameters.iter().map(|p| p.name.clone()).collect())
            .unwrap_or_default(),
        // The overlay traces were plotted with the case's files; the summary keeps only the
        // table, so that a long campaign runs in bounded memory.
        validation: o.validation.as_ref().map(|v| ccar60_validate::Validation {
            traces: Vec::new(),
            ..v.clone()
        }),
        equations,
        warnings: o.warnings.clone(),
        error: o.error.clone(),
        alpha_excursion_deg: exc,
    }
}

/// A case of a run: finished, or flown and identified and waiting for the airframe's
/// validation responses (with its index in the campaign and its model's phugoid samples).
enum Slot {
    Done(Box<CaseSummary>),
    Held(Box<CaseOutcome>, usize, Option<Box<ModelSamples>>),
}

/// The directory of a case's files under `run --out`: its id, with `_seed<N>` appended when
/// the run has more than one seed. Ids are ASCII letters, digits, `_` and `-`
/// ([`crate::check_case_id`]), so the name is one plain component that never collides with
/// the run's own [`REPORT_FILES`]; and since every directory of a run gets the suffix or
/// none does, and the seed is digits only, two (id, seed) pairs never share a directory.
pub fn case_dir(id: &str, seed: u64, seeds: u64) -> String {
    if seeds > 1 {
        format!("{id}_seed{seed}")
    } else {
        id.to_string()
    }
}

/// The files a run writes at the top of its output directory, beside the case directories.
pub const REPORT_FILES: [&str; 3] = ["report.json", "report.md", "report.html"];

/// The most noise seeds per case a run takes (`--seeds`).
pub const MAX_SEEDS: u64 = 10_000;

/// The most jobs (cases x seeds) a run takes: each keeps its summary (a few kB) until the
/// report is written, so 100,000 jobs stay within a few hundred MB.
pub const MAX_JOBS: u64 = 100_000;

/// Checks a seed count before any work: at least 1, at most [`MAX_SEEDS`], and at most
/// [`MAX_JOBS`] cases x seeds. The error is an input error naming `--seeds` and the limit.
pub fn check_seeds(plan: &Plan, seeds: u64) -> Result<()> {
    if seeds == 0 {
        return Err(input("--seeds must be at least 1"));
    }
    if seeds > MAX_SEEDS {
        return Err(input(format!(
            "--seeds {seeds}: at most {MAX_SEEDS} seeds per case"
        )));
    }
    let cases = plan.cases.len().max(1) as u64;
    if seeds.saturating_mul(cases) > MAX_JOBS {
        return Err(input(format!(
            "--seeds {seeds}: {cases} cases x {seeds} seeds exceed the limit of {MAX_JOBS} jobs; \
             at most {} seeds for this campaign",
            MAX_JOBS / cases
        )));
    }
    Ok(())
}

/// Runs the campaign's cases (each for `opts.seeds` noise seeds) and returns the report and
/// the shared reference (trim, linear model, the airframe's validation responses).
///
/// ```
/// use campaign::{load_campaign, run_plan, RunOptions, Silent};
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
///     .join("../../configs/campaigns/table1.toml");
/// let mut plan = load_campaign(&path)?;
/// plan.cases.truncate(1);
/// let opts = RunOptions { validate: false, ..RunOptions::default() };
/// let (report, _reference) = run_plan(&plan, &opts, &Silent)?;
/// assert_eq!(report.cases.len(), 1);
/// assert!(report.cases[0].parameters.contains_key("M_alpha"));
/// # Ok::<(), campaign::CampaignError>(())
/// ```
pub fn run_plan(
    plan: &Plan,
    opts: &RunOptions,
    observer: &dyn RunObserver,
) -> Result<(Report, Reference)> {
    check_seeds(plan, opts.seeds)?;
    let method = opts.method.unwrap_or(plan.method);
    let mut r = reference_without_tests(plan)?;
    let validating = opts.validate && plan.validation.is_some();
    // The validation overlays are only kept for the caller's plots.
    let (traces, truth) = if opts.keep_traces {
        (Traces::Keep, fcs_law::Truth::Record)
    } else {
        (Traces::Skip, fcs_law::Truth::AlphaOnly)
    };
    let jobs: Vec<(usize, u64)> = (0..plan.cases.len())
        .flat_map(|c| (0..opts.seeds).map(move |s| (c, s)))
        .collect();
    observer.started(jobs.len())?;
    // Summarises a finished case and hands it to the observer (then its records are dropped).
    let finish = |o: CaseOutcome, ci: usize| -> Result<CaseSummary> {
        let summary = summarise(&o, &r);
        observer.case_done(ci, &o, &summary, &r)?;
        Ok(summary)
    };
    // The airframe's validation responses (a 150 s nonlinear simulation) are computed while
    // the first cases fly and identify; a case that is ready before them waits in `Slot::Held`
    // and is validated after the join, so at most a few records are held at a time. The
    // results do not depend on which cases waited.
    let ready: OnceLock<TestResponses> = OnceLock::new();
    let no_tests: OnceLock<String> = OnceLock::new();
    let (tests_done, slots) = rayon::join(
        || -> Result<()> {
            if validating {
                match airframe_tests(plan, &r) {
                    Ok(Some(t)) => {
                        let _ = ready.set(t);
                    }
                    Ok(None) => {}
                    Err(e) => match crate::pipeline::airframe_divergence(plan, &e) {
                        Some(note) => {
                            let _ = no_tests.set(note);
                        }
                        None => return Err(e),
                    },
                }
            }
            Ok(())
        },
        || {
            // Longest records first, from one queue that every thread takes its next batch
            // from: the last jobs to finish are short, so no thread idles long at the end.
            // A batch is up to four jobs of similar length flown side by side
            // (`fly_batch`), then identified in parallel (an idle thread takes a batch's
            // identifications). Results go back into campaign order; a job's result does not
            // depend on its batch.
            let mut order: Vec<usize> = (0..jobs.len()).collect();
            order.sort_by_key(|&j| std::cmp::Reverse(plan.cases[jobs[j].0].samples));
            let lanes = batch_lanes(jobs.len(), rayon::current_num_threads());
            let batches = batches(&order, lanes, |j| plan.cases[jobs[j].0].samples);
            let next = AtomicUsize::new(0);
            let excitations = Excitations::new(plan, opts.seeds);
            let identify = |j: usize, flight: Flight| -> Result<CaseOutcome> {
                let (ci, si) = jobs[j];
                let seed = plan.noise.seed.wrapping_add(si);
                identify_flight(plan, &r, &plan.cases[ci], seed, method, flight)
            };
            let finish_job =
                |j: usize, mut o: CaseOutcome, samples: Option<ModelSamples>| -> Result<Slot> {
                    let ci = jobs[j].0;
                    if !validating {
                        return finish(o, ci).map(|s| Slot::Done(Box::new(s)));
                    }
                    match ready.get() {
                        Some(tests) => {
                            validate_case(plan, &r, tests, &mut o, traces, samples.as_ref());
                            finish(o, ci).map(|s| Slot::Done(Box::new(s)))
                        }
                        None => Ok(Slot::Held(Box::new(o), ci, samples.map(Box::new))),
                    }
                };
            let run_batch = |batch: &[usize]| -> Vec<(usize, Result<Slot>)> {
                let flights: Vec<(Vec<f64>, u64)> = batch
                    .iter()
                    .map(|&j| {
                        let (ci, si) = jobs[j];
                        let seed = plan.noise.seed.wrapping_add(si);
                        (excitations.take(ci), seed)
                    })
                    .collect();
                let flights = fly_batch(plan, &r, flights, truth);
                let outcomes: Vec<Result<CaseOutcome>> = batch
                    .par_iter()
                    .zip(flights)
                    .map(|(&j, f)| identify(j, f))
                    .collect();
                // The batch's models' phugoid samples side by side (a validation without
                // overlays reads only those of the phugoid test), then the validations in
                // parallel.
                let samples = if validating && traces == Traces::Skip {
                    let ok: Vec<&CaseOutcome> = outcomes.iter().flatten().collect();
                    let mut s = model_samples(plan, &r, &ok).into_iter();
                    outcomes
                        .iter()
                        .map(|o| o.as_ref().ok().and_then(|_| s.next().flatten()))
                        .collect()
                } else {
                    vec![None; outcomes.len()]
                };
                batch
                    .par_iter()
                    .zip(outcomes)
                    .zip(samples)
                    .map(|((&j, o), s)| (j, o.and_then(|o| finish_job(j, o, s))))
                    .collect()
            };
            let mut slots: Vec<(usize, Result<Slot>)> = (0..rayon::current_num_threads())
                .into_par_iter()
                .flat_map_iter(|_| {
                    std::iter::from_fn(|| {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        batches.get(k).map(|b| run_batch(b))
                    })
                    .flatten()
                    .collect::<Vec<_>>()
                })
                .collect();
            slots.sort_by_key(|(j, _)| *j);
            slots.into_iter().map(|(_, s)| s).collect::<Vec<_>>()
        },
    );
    tests_done?;
    let tests = ready.into_inner();
    let results: Vec<Result<CaseSummary>> = slots
        .into_par_iter()
        .map(|slot| match slot? {
            Slot::Done(s) => Ok(*s),
            Slot::Held(mut o, ci, samples) => {
                if let Some(tests) = &tests {
                    validate_case(plan, &r, tests, &mut o, traces, samples.as_deref());
                } else if let Some(note) = no_tests.get() {
                    o.warnings.push(note.clone());
                }
                finish(*o, ci)
            }
        })
        .collect();
    let cases = results.into_iter().collect::<Result<Vec<_>>>()?;
    r.airframe_tests = tests;
    let reference_map = r
        .derivatives
        .named()
        .iter()
        .map(|(n, v)| (n.to_string(), *v))
        .collect();
    Ok((
        Report {
            campaign: plan.name.clone(),
            law: plan.law.name().into(),
            reference: reference_map,
            cases,
        },
        r,
    ))
}

#[cfg(test)]
mod tests {
    use super::{batch_lanes, batches, case_dir, BATCH_MAX_SAMPLES};

    #[test]
    fn seed_counts_beyond_the_limits_are_input_errors_naming_seeds_before_any_work() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs/campaigns/table1.toml");
        let plan = crate::load_campaign(&path).unwrap();
        let cases = plan.cases.len() as u64;
        assert!(cases > 1);
        for seeds in [u64::MAX, 1_000_000_000, super::MAX_SEEDS + 1] {
            let start = std::time::Instant::now();
            let opts = super::RunOptions {
                seeds,
                ..super::RunOptions::default()
            };
            let e = super::run_plan(&plan, &opts, &super::Silent).unwrap_err();
            assert!(e.is_input(), "{e}");
            let m = e.one_line();
            assert!(m.contains("--seeds") && m.contains("at most 10000"), "{m}");
            assert!(
                start.elapsed().as_secs() < 2,
                "work started before the check"
            );
        }
        // Within the per-case limit but beyond the jobs budget for this many cases.
        let seeds = super::MAX_JOBS / cases + 1;
        let e = super::check_seeds(&plan, seeds).unwrap_err();
        let m = e.one_line();
        assert!(
            m.contains("--seeds") && m.contains(&format!("at most {}", super::MAX_JOBS / cases)),
            "{m}"
        );
        assert!(super::check_seeds(&plan, super::MAX_JOBS / cases).is_ok());
    }

    #[test]
    fn a_cases_excitation_is_computed_once_for_its_seeds_and_dropped_with_the_last() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs/campaigns/table1.toml");
        let plan = crate::load_campaign(&path).unwrap();
        let fresh = crate::pipeline::excitation_samples(&plan, &plan.cases[1]);
        let cache = super::Excitations::new(&plan, 3);
        for seed in 0..3 {
            assert_eq!(cache.take(1), fresh, "seed {seed}");
            let held = cache.slots[1].lock().unwrap().0.is_some();
            assert_eq!(held, seed < 2, "after seed {seed}");
        }
        // another case is its own, and one seed keeps nothing
        let once = super::Excitations::new(&plan, 1);
        assert_eq!(
            once.take(0),
            crate::pipeline::excitation_samples(&plan, &plan.cases[0])
        );
        assert!(once.slots[0].lock().unwrap().0.is_none());
        assert!(cache.slots[0].lock().unwrap().0.is_none());
    }

    #[test]
    fn batches_are_consecutive_jobs_and_long_records_fly_alone() {
        let long = BATCH_MAX_SAMPLES + 1;
        let samples = [long, long, 5000, 5000, 5000, 5000, 5000, 2300, 600];
        let order: Vec<usize> = (0..samples.len()).collect();
        let b = batches(&order, 4, |j| samples[j]);
        assert_eq!(b, vec![vec![0], vec![1], vec![2, 3, 4, 5], vec![6, 7, 8]]);
        assert_eq!(batches(&order, 1, |j| samples[j]).len(), samples.len());
        assert!(batches(&[], 4, |j| samples[j]).is_empty());
        // at the limit a record still shares its batch
        let at = [BATCH_MAX_SAMPLES; 3];
        assert_eq!(batches(&[0, 1, 2], 4, |j| at[j]), vec![vec![0, 1, 2]]);
    }

    #[test]
    fn batches_give_every_thread_work_and_hold_at_most_four_flights() {
        assert_eq!(batch_lanes(12, 2), 4);
        assert_eq!(batch_lanes(1200, 2), 4);
        assert_eq!(batch_lanes(6, 2), 3);
        assert_eq!(batch_lanes(2, 2), 1);
        assert_eq!(batch_lanes(3, 8), 1);
        assert_eq!(batch_lanes(0, 2), 1);
        assert_eq!(batch_lanes(5, 0), 4);
    }

    #[test]
    fn a_case_directory_is_the_id_with_the_seed_only_when_the_run_has_several() {
        assert_eq!(case_dir("row01", 1, 1), "row01");
        assert_eq!(case_dir("row01", 2, 3), "row01_seed2");
        // Ids that look like a directory of another case and seed stay distinct.
        let pairs = [("a", 11), ("a_seed1", 1), ("a", 1), ("a_seed11", 1)];
        let dirs: std::collections::BTreeSet<String> =
            pairs.iter().map(|(id, s)| case_dir(id, *s, 2)).collect();
        assert_eq!(dirs.len(), pairs.len(), "{dirs:?}");
        for (id, s) in pairs {
            assert!(!super::REPORT_FILES.contains(&case_dir(id, s, 1).as_str()));
        }
    }
}
