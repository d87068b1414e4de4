//! `aeroid run CAMPAIGN`: every case (and seed) through the whole method, in parallel.

use crate::campaign::{load_campaign, Plan};
use crate::error::input_error;
use crate::fsio::write_atomic;
use crate::pipeline::{
    airframe_tests, fly_and_identify, reference_without_tests, validate_case, CaseOutcome,
    ExcitationReport, ParameterReport, Reference,
};
use ccar60_validate::{TestResponses, Traces};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output directory (report, per-case records and plots).
    pub out: Option<PathBuf>,
    /// Number of noise seeds per case (seed, seed+1, ...).
    pub seeds: u64,
    /// No progress bar.
    pub quiet: bool,
    /// Identification method (overrides the campaign's).
    pub method: Option<String>,
    /// Validate every case (CCAR-60 objective tests).
    pub validate: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            out: None,
            seeds: 1,
            quiet: true,
            method: None,
            validate: true,
        }
    }
}

/// What the report keeps of one case (the records are written and dropped, so that a long
/// campaign runs in bounded memory).
#[derive(Debug, Clone, Serialize)]
pub struct CaseSummary {
    /// Case name.
    pub name: String,
    /// Noise seed.
    pub seed: u64,
    /// Identification method.
    pub method: String,
    /// Excitation.
    pub excitation: ExcitationReport,
    /// Parameters.
    pub parameters: BTreeMap<String, ParameterReport>,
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

fn summarise(o: &CaseOutcome, r: &Reference) -> CaseSummary {
    let alpha0 = r.trim.state.alpha_rad;
    let exc = o
        .run
        .truth
        .alpha_rad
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
                        },
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    CaseSummary {
        name: o.name.clone(),
        seed: o.seed,
        method: o.method.clone(),
        excitation: o.excitation.clone(),
        parameters: o.parameters.clone(),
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
/// validation responses (with its index in the campaign).
enum Slot {
    Done(Box<CaseSummary>),
    Held(Box<CaseOutcome>, usize),
}

/// A file-system-safe directory name for a case.
pub fn slug(name: &str, seed: u64, seeds: u64) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    let s = s.trim_matches('_').to_string();
    if seeds > 1 {
        format!("{s}_seed{seed}")
    } else {
        s
    }
}

/// Runs the campaign's cases through the library, without printing anything.
pub fn run_plan(plan: &Plan, opts: &RunOptions) -> anyhow::Result<(Report, Reference)> {
    if opts.seeds == 0 {
        return Err(input_error("--seeds must be at least 1"));
    }
    let method = opts.method.clone().unwrap_or_else(|| plan.method.clone());
    crate::methods::check_method_name(&method).map_err(input_error)?;
    let mut r = reference_without_tests(plan)?;
    let validating = opts.validate && plan.validation.is_some();
    // The validation overlays are only drawn into the case files.
    let traces = if opts.out.is_some() {
        Traces::Keep
    } else {
        Traces::Skip
    };
    let jobs: Vec<(usize, u64)> = (0..plan.cases.len())
        .flat_map(|c| (0..opts.seeds).map(move |s| (c, s)))
        .collect();
    let bar = if opts.quiet || jobs.len() < 2 {
        ProgressBar::hidden()
    } else {
        let b =
            ProgressBar::with_draw_target(Some(jobs.len() as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {elapsed_precise}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    if let Some(dir) = &opts.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| input_error(format!("{}: cannot create: {e}", dir.display())))?;
    }
    // Summarises a finished case and writes its files (then its records are dropped).
    let finish = |o: CaseOutcome, ci: usize| -> anyhow::Result<CaseSummary> {
        let summary = summarise(&o, &r);
        if let Some(dir) = &opts.out {
            let case = &plan.cases[ci];
            crate::report::write_case_files(
                dir,
                &slug(&case.name, o.seed, opts.seeds),
                &o,
                &summary,
                &r,
            )?;
        }
        bar.inc(1);
        Ok(summary)
    };
    // The airframe's validation responses (a 150 s nonlinear simulation) are computed while
    // the first cases fly and identify; a case that is ready before them waits in `Slot::Held`
    // and is validated after the join, so at most a few records are held at a time. The
    // results do not depend on which cases waited.
    let ready: OnceLock<TestResponses> = OnceLock::new();
    let (tests_done, slots) = rayon::join(
        || -> anyhow::Result<()> {
            if validating {
                if let Some(t) = airframe_tests(plan, &r)? {
                    let _ = ready.set(t);
                }
            }
            Ok(())
        },
        || {
            // Longest records first, from one queue that every thread takes its next job
            // from: the last jobs to finish are short, so no thread idles long at the end.
            // Results go back into campaign order.
            let mut order: Vec<usize> = (0..jobs.len()).collect();
            order.sort_by_key(|&j| std::cmp::Reverse(plan.cases[jobs[j].0].samples));
            let next = AtomicUsize::new(0);
            let run_job = |j: usize| -> anyhow::Result<Slot> {
                let (ci, si) = jobs[j];
                let seed = plan.noise.seed.wrapping_add(si);
                let mut o = fly_and_identify(plan, &r, &plan.cases[ci], seed, &method)?;
                if !validating {
                    return finish(o, ci).map(|s| Slot::Done(Box::new(s)));
                }
                match ready.get() {
                    Some(tests) => {
                        validate_case(plan, &r, tests, &mut o, traces);
                        finish(o, ci).map(|s| Slot::Done(Box::new(s)))
                    }
                    None => Ok(Slot::Held(Box::new(o), ci)),
                }
            };
            let mut slots: Vec<(usize, anyhow::Result<Slot>)> = (0..rayon::current_num_threads())
                .into_par_iter()
                .flat_map_iter(|_| {
                    std::iter::from_fn(|| {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        order.get(k).map(|&j| (j, run_job(j)))
                    })
                    .collect::<Vec<_>>()
                })
                .collect();
            slots.sort_by_key(|(j, _)| *j);
            slots.into_iter().map(|(_, s)| s).collect::<Vec<_>>()
        },
    );
    tests_done?;
    let tests = ready.into_inner();
    let results: Vec<anyhow::Result<CaseSummary>> = slots
        .into_par_iter()
        .map(|slot| match slot? {
            Slot::Done(s) => Ok(*s),
            Slot::Held(mut o, ci) => {
                if let Some(tests) = &tests {
                    validate_case(plan, &r, tests, &mut o, traces);
                }
                finish(*o, ci)
            }
        })
        .collect();
    bar.finish_and_clear();
    let cases = results.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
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

/// `aeroid run CAMPAIGN [--out DIR] [--json] [--seeds N] [--quiet]`.
pub fn run_command(path: &Path, json: bool, opts: &RunOptions) -> anyhow::Result<String> {
    let plan = load_campaign(path)?;
    let (report, _) = run_plan(&plan, opts)?;
    let paper = crate::paper::load_for(path);
    let json_text = serde_json::to_string_pretty(&report)? + "\n";
    let text = crate::report::render_text(&report, paper.as_ref());
    if let Some(dir) = &opts.out {
        write_atomic(
            &dir.join("report.md"),
            crate::report::render_markdown(&report, paper.as_ref()).as_bytes(),
        )?;
        write_atomic(&dir.join("report.json"), json_text.as_bytes())?;
    }
    let mut s = if json { json_text } else { text };
    if let (Some(dir), false) = (&opts.out, json) {
        let _ = writeln!(s, "\nreport written to {}", dir.display());
    }
    Ok(s)
}
