//! The method of the paper's Fig. 4 for one case: virtual flight test -> identification ->
//! validation. Orchestration only: every number comes from a library crate.

use crate::error::Result;
use crate::method::Method;
use crate::plan::{CasePlan, Plan};
use aero_model::{linearise, trim, Derivatives, FlightRecord, LinearModel, NoiseModel, Trim};
use ccar60_validate::{
    sample_models, simulate_airframe_tests, validate_against_responses_sampled,
    validate_against_responses_with, ModelSamples, TestPlan, TestResponses, Traces, Validation,
};
use fcs_law::{simulate_closed_loop, simulate_closed_loop_batch_keeping, ClosedLoopRun, Truth};
use ident_ls::{Estimates, Manoeuvre, ReferenceCondition, Signal};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::{Mutex, MutexGuard, PoisonError};

/// What every case of a campaign shares: the trim and the reference linear model.
#[derive(Debug, Clone)]
pub struct Reference {
    /// The trimmed research airplane.
    pub trim: Trim,
    /// Its linearisation: the reference values of the derivatives.
    pub linear: LinearModel,
    /// The derivatives.
    pub derivatives: Derivatives,
    /// The validation test plan.
    pub test_plan: TestPlan,
    /// The airframe's responses to the validation inputs (law cut off), computed once.
    pub airframe_tests: Option<TestResponses>,
}

/// Trims and linearises the campaign's airplane, and (when the campaign validates) simulates
/// the airframe's validation tests.
pub fn reference(plan: &Plan) -> Result<Reference> {
    let mut r = reference_without_tests(plan)?;
    r.airframe_tests = airframe_tests(plan, &r)?;
    Ok(r)
}

/// [`reference()`] without the airframe's validation responses (`airframe_tests` is `None`):
/// the part every case needs before its flight test.
pub fn reference_without_tests(plan: &Plan) -> Result<Reference> {
    let t = trim(&plan.aircraft, plan.trim)
        .map_err(|e| crate::error::input(format!("{}: [trim]: {e}", plan.path.display())))?;
    let linear = linearise(&t)?;
    let derivatives = linear.derivatives();
    let test_plan = TestPlan {
        dt_s: plan.dt_s(),
        ..TestPlan::default()
    };
    Ok(Reference {
        trim: t,
        linear,
        derivatives,
        test_plan,
        airframe_tests: None,
    })
}

/// Why the airframe's validation tests cannot be flown or evaluated, when the failure is the
/// airframe's own (an unstable bare airframe that diverges with the law cut off, or a
/// response the objective tests cannot measure: no phugoid cycle in the record at a very
/// high airspeed): a diagnosis every case reports, naming the campaign file and the cause,
/// not the end of the campaign. `None` for any other error (bad input, a bug).
pub fn airframe_divergence(plan: &Plan, e: &crate::CampaignError) -> Option<String> {
    use crate::CampaignError as C;
    let diverged = matches!(
        e,
        C::Model(aero_model::AeroError::Diverged { .. })
            | C::Validation(ccar60_validate::ValidationError::Aero(
                aero_model::AeroError::Diverged { .. }
            ))
    );
    if diverged {
        return Some(format!(
            "validation not run: the bare airframe of {} diverges in the objective tests, which fly it with the law cut off ({}); an unstable airframe cannot be validated open loop",
            plan.path.display(),
            e.one_line()
        ));
    }
    use ccar60_validate::ValidationError as V;
    let airframes_own = match e {
        C::Validation(V::InvalidPlan { .. } | V::InvalidTolerance { .. }) => false,
        C::Validation(_) | C::Model(_) => true,
        _ => false,
    };
    airframes_own.then(|| {
        format!(
            "validation not run: the objective tests of the bare airframe of {} cannot be evaluated at this trim ({}); its responses are outside what the tests measure",
            plan.path.display(),
            e.one_line()
        )
    })
}

/// The airframe's responses to the validation tests, with their phugoid fit (`None` when the
/// campaign does not validate): what every case's validation compares with. Computed once per
/// process per (aircraft, trim, test plan): a later campaign on the same trimmed airframe and
/// plan (Table 1's extra rows, each method of `cargo xtask table1 --methods all`) gets a copy
/// of the first one's.
pub fn airframe_tests(plan: &Plan, r: &Reference) -> Result<Option<TestResponses>> {
    Ok(match &plan.validation {
        Some(_) => Some(cached_airframe_tests(&r.trim, &r.test_plan)?),
        None => None,
    })
}

/// How many (trimmed airframe, test plan) responses the process keeps; the oldest goes first.
const AIRFRAME_TESTS_KEPT: usize = 8;

/// The responses computed so far, by trimmed airframe (the aircraft with its trim) and plan.
static AIRFRAME_TESTS: Mutex<Vec<(Trim, TestPlan, TestResponses)>> = Mutex::new(Vec::new());

fn airframe_tests_cache() -> MutexGuard<'static, Vec<(Trim, TestPlan, TestResponses)>> {
    // The cache holds only finished entries: one left by a panicking thread is still whole.
    AIRFRAME_TESTS
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
}

fn cached_airframe_tests(trim: &Trim, test_plan: &TestPlan) -> Result<TestResponses> {
    let same = |(t, p, _): &&(Trim, TestPlan, TestResponses)| t == trim && p == test_plan;
    if let Some((_, _, tests)) = airframe_tests_cache().iter().find(same) {
        return Ok(tests.clone());
    }
    // Computed outside the lock (150 s of simulation and a fit); errors are not kept.
    let tests = simulate_airframe_tests(trim, test_plan)?.with_phugoid_fit(test_plan)?;
    let mut cache = airframe_tests_cache();
    if !cache.iter().any(|e| same(&e)) {
        if cache.len() == AIRFRAME_TESTS_KEPT {
            cache.remove(0);
        }
        cache.push((trim.clone(), *test_plan, tests.clone()));
    }
    Ok(tests)
}

/// One parameter in a case report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterReport {
    /// SI unit, angles in rad (`ident_ls::Estimates::parameter_unit`; `-` when not known).
    pub unit: String,
    /// Estimate (SI, per rad).
    pub estimate: f64,
    /// Ordinary standard error.
    pub std_error: f64,
    /// Standard error corrected for coloured residuals.
    pub std_error_colored: f64,
    /// `100 std_error_colored / |estimate|` (none when the estimate is zero or either is
    /// not finite).
    pub relative_std_error_pct: Option<f64>,
    /// The linearisation's value (none for biases).
    pub reference: Option<f64>,
    /// The identified model's tangent at the reference, when expression terms of its
    /// equation contribute (`M_alpha + 2 M_alpha^2 alpha0`; `Estimates::tangent_parameters`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tangent: Option<f64>,
    /// `100 (value - reference) / reference`, the value being the tangent where there is
    /// one, else the estimate.
    pub relative_error_pct: Option<f64>,
}

/// The excitation of a case, in degrees and rad/s as the campaign writes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExcitationReport {
    /// Kind.
    pub kind: String,
    /// Loaded amplitude, deg.
    pub amplitude_deg: f64,
    /// Start frequency of a sweep, rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_rad_s: Option<f64>,
    /// End frequency of a sweep, rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_rad_s: Option<f64>,
    /// Band of a multisine, `[low, high]` rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_rad_s: Option<[f64; 2]>,
    /// Relative peak factor of a multisine (Morelli's: 1 for one sine).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_factor: Option<f64>,
    /// Active duration, s.
    pub duration_s: f64,
    /// Record length, s.
    pub record_s: f64,
}

/// The outcome of one case and seed.
#[derive(Debug, Clone)]
pub struct CaseOutcome {
    /// Case id.
    pub id: String,
    /// Case name.
    pub name: String,
    /// Noise seed.
    pub seed: u64,
    /// The excitation.
    pub excitation: ExcitationReport,
    /// The flight record (measured and truth).
    pub run: ClosedLoopRun,
    /// Identification method.
    pub method: Method,
    /// The estimates (None when the identification failed: see `error`).
    pub estimates: Option<Estimates>,
    /// Parameters with their reference values.
    pub parameters: BTreeMap<String, ParameterReport>,
    /// The identified linear model.
    pub model: Option<LinearModel>,
    /// The validation.
    pub validation: Option<Validation>,
    /// Warnings (identification diagnostics, actuator limits).
    pub warnings: Vec<String>,
    /// A diagnosis when a stage failed (the case is reported, not dropped).
    pub error: Option<String>,
}

fn excitation_report(c: &CasePlan) -> ExcitationReport {
    use excitation::Excitation::*;
    let (s, e) = match c.excitation {
        Sweep {
            start_rad_s,
            end_rad_s,
            ..
        } => (Some(start_rad_s), Some(end_rad_s)),
        _ => (None, None),
    };
    let band = match c.excitation {
        Multisine {
            low_rad_s,
            high_rad_s,
            ..
        } => Some([low_rad_s, high_rad_s]),
        _ => None,
    };
    ExcitationReport {
        kind: c.excitation.kind().to_string(),
        amplitude_deg: c.excitation.amplitude().to_degrees(),
        start_rad_s: s,
        end_rad_s: e,
        band_rad_s: band,
        peak_factor: c.excitation.relative_peak_factor(),
        duration_s: c.excitation.duration_s(),
        record_s: c.record_s,
    }
}

/// The columns of a measured record an identification manoeuvre reads, and their signals.
type Column = fn(&mut FlightRecord) -> &mut Vec<f64>;
const MANOEUVRE_COLUMNS: [(Signal, Column); 9] = [
    (Signal::Airspeed, |r| &mut r.airspeed_mps),
    (Signal::Alpha, |r| &mut r.alpha_rad),
    (Signal::Q, |r| &mut r.q_rad_s),
    (Signal::Theta, |r| &mut r.theta_rad),
    (Signal::Elevator, |r| &mut r.de_rad),
    (Signal::Az, |r| &mut r.az_mps2),
    (Signal::Ax, |r| &mut r.ax_mps2),
    (Signal::Axk, |r| &mut r.axk_mps2),
    (Signal::Altitude, |r| &mut r.altitude_m),
];

/// The measured record as an identification manoeuvre (SI signals); the air density (from the
/// measured altitude) only `with_density`, for the coefficient forms that need it.
pub fn manoeuvre_of(
    name: &str,
    rec: &FlightRecord,
    with_density: bool,
) -> Result<Manoeuvre, ident_ls::IdentError> {
    manoeuvre_taking(name, &mut rec.clone(), with_density)
}

/// [`manoeuvre_of`] moving the record's columns ([`MANOEUVRE_COLUMNS`]) into the manoeuvre
/// instead of copying them (the same manoeuvre, the same errors): [`restore_record`] gives
/// them back after the estimate, and on an error they are back in `rec` already. A case's
/// identification does not copy its record (ten columns of every sample; issue 19).
fn manoeuvre_taking(
    name: &str,
    rec: &mut FlightRecord,
    with_density: bool,
) -> Result<Manoeuvre, ident_ls::IdentError> {
    let density: Option<Vec<f64>> = with_density.then(|| {
        rec.altitude_m
            .iter()
            .map(|&h| aero_model::density(h))
            .collect()
    });
    let mut signals: BTreeMap<Signal, Vec<f64>> = MANOEUVRE_COLUMNS
        .iter()
        .map(|(sig, col)| (*sig, std::mem::take(col(rec))))
        .collect();
    if let Some(d) = density {
        signals.insert(Signal::Density, d);
    }
    let m = Manoeuvre {
        name: name.to_string(),
        t_s: std::mem::take(&mut rec.t_s),
        signals,
        named: BTreeMap::new(),
    };
    match Manoeuvre::check_parts(name, &m.t_s, &m.signals) {
        Ok(()) => Ok(m),
        Err(e) => {
            restore_record(rec, m);
            Err(e)
        }
    }
}

/// Puts the columns [`manoeuvre_taking`] moved out of `rec` back.
fn restore_record(rec: &mut FlightRecord, m: Manoeuvre) {
    let mut signals = m.signals;
    for (sig, col) in MANOEUVRE_COLUMNS {
        *col(rec) = signals.remove(&sig).unwrap_or_default();
    }
    rec.t_s = m.t_s;
}

/// The reference condition of the identified model: the trimmed flight the test starts from.
pub fn reference_condition(plan: &Plan, r: &Reference) -> ReferenceCondition {
    let t = &r.trim;
    ReferenceCondition {
        airspeed_mps: t.state.airspeed_mps,
        flight_path_rad: t.condition.flight_path_rad,
        alpha_rad: t.state.alpha_rad,
        az_mps2: t.evaluation.az_mps2,
        axk_mps2: t.evaluation.axk_mps2,
        mean_chord_m: Some(plan.aircraft.geometry.mean_chord_m),
        qbar_pa: Some(t.evaluation.qbar_pa),
        mass: plan.identification.aircraft,
        elevator_rad: Some(t.elevator_rad),
    }
}

/// Runs one case with one noise seed: [`fly_and_identify`], then (with `validate`)
/// [`validate_case`] against `r.airframe_tests`.
pub fn run_case(
    plan: &Plan,
    r: &Reference,
    case: &CasePlan,
    seed: u64,
    method: Method,
    validate: bool,
) -> Result<CaseOutcome> {
    let mut out = fly_and_identify(plan, r, case, seed, method)?;
    if validate {
        if let Some(tests) = &r.airframe_tests {
            validate_case(plan, r, tests, &mut out, Traces::Keep, None);
        }
    }
    Ok(out)
}

/// The CCAR-60 validation of a case's identified model against the airframe's responses
/// `tests` (nothing when the case has no model or the campaign does not validate); a failure
/// of the validation itself becomes the case's diagnosis. `traces`: whether to keep the
/// overlays (only plots need them). `samples`: the model's phugoid samples when computed
/// beforehand with other cases' models ([`model_samples`]; used without overlays only).
pub fn validate_case(
    plan: &Plan,
    r: &Reference,
    tests: &TestResponses,
    out: &mut CaseOutcome,
    traces: Traces,
    samples: Option<&ModelSamples>,
) {
    let (Some(v), Some(model)) = (&plan.validation, &out.model) else {
        return;
    };
    let validation = match (traces, samples) {
        (Traces::Skip, Some(samples)) => validate_against_responses_sampled(
            model,
            samples,
            tests,
            Some(&r.linear),
            &v.tolerances,
            &r.test_plan,
        ),
        _ => validate_against_responses_with(
            model,
            tests,
            Some(&r.linear),
            &v.tolerances,
            &r.test_plan,
            traces,
        ),
    };
    match validation {
        Ok(val) => out.validation = Some(val),
        Err(e) => out.error = Some(format!("validation: {e}")),
    }
}

/// The phugoid samples of the identified models of `outcomes` (`None` for a case without a
/// model, or when the campaign does not validate), four models at a time
/// ([`ccar60_validate::sample_models`]); each is what [`validate_case`] would compute for its
/// model alone.
pub fn model_samples(
    plan: &Plan,
    r: &Reference,
    outcomes: &[&CaseOutcome],
) -> Vec<Option<ModelSamples>> {
    if plan.validation.is_none() {
        return vec![None; outcomes.len()];
    }
    let models: Vec<&LinearModel> = outcomes.iter().filter_map(|o| o.model.as_ref()).collect();
    let mut samples = sample_models(&models, &r.test_plan).into_iter();
    outcomes
        .iter()
        .map(|o| o.model.as_ref().and_then(|_| samples.next()))
        .collect()
}

/// A departure in the (noise-free) flight: the angle of attack beyond the aircraft's stall
/// limit (`limits.alpha_max_deg`, either sign), where its aerodynamic data end. `None` when
/// the flight stays inside.
pub fn departure(plan: &Plan, run: &ClosedLoopRun) -> Option<String> {
    let limit = plan.aircraft.limits.alpha_max_rad;
    let alpha = run.truth_alpha();
    let k = alpha.iter().position(|a| a.abs() > limit)?;
    // the measured record's times are the flight's (the sensors add no noise to time); a run
    // whose measured record was taken apart gives the sample's time on the campaign's grid
    let t_s = run
        .measured
        .t_s
        .get(k)
        .copied()
        .unwrap_or(k as f64 * plan.dt_s());
    Some(format!(
        "departure at t = {:.3} s: the angle of attack reached {:.1} deg, past the stall limit {:.1} deg of {} (`limits.alpha_max_deg`), where the aerodynamic data end; the record is not identified (reduce the excitation amplitude)",
        t_s,
        alpha[k].to_degrees(),
        limit.to_degrees(),
        plan.aircraft_path.display()
    ))
}

/// A case's virtual flight test: its loaded excitation and the closed-loop run, or the reason
/// the flight failed (a diverging airframe, an invalid law).
#[derive(Debug, Clone)]
pub struct Flight {
    /// The excitation loaded onto the elevator module, rad, one value per sample.
    pub loaded_rad: Vec<f64>,
    /// The run, or the message of its failure.
    pub run: std::result::Result<ClosedLoopRun, String>,
}

/// The excitation case `case` loads onto the elevator module, rad, one value per sample.
pub fn excitation_samples(plan: &Plan, case: &CasePlan) -> Vec<f64> {
    let mut v = vec![0.0; case.samples];
    case.excitation.sample_into(plan.sample_rate_hz, &mut v);
    v
}

/// The virtual flight tests of `flights` (each a case's excitation, [`excitation_samples`], and
/// its noise seed) of one campaign, in one batched simulation
/// ([`fcs_law::simulate_closed_loop_batch_keeping`]: four flights integrated side by side),
/// keeping `truth` of each noise-free flight ([`Truth::AlphaOnly`] where nothing reads the
/// other noise-free channels: the departure check and the case summary read only alpha).
/// Each flight is bit for bit that of the case flown alone.
pub fn fly_batch(
    plan: &Plan,
    r: &Reference,
    flights: Vec<(Vec<f64>, u64)>,
    truth: Truth,
) -> Vec<Flight> {
    let noise: Vec<NoiseModel> = flights
        .iter()
        .map(|&(_, seed)| NoiseModel { seed, ..plan.noise })
        .collect();
    let refs: Vec<&[f64]> = flights.iter().map(|(l, _)| l.as_slice()).collect();
    let runs: Vec<std::result::Result<ClosedLoopRun, String>> =
        match simulate_closed_loop_batch_keeping(
            &r.trim,
            &plan.law,
            &refs,
            plan.dt_s(),
            &noise,
            truth,
        ) {
            Ok(runs) => runs
                .into_iter()
                .map(|r| r.map_err(|e| e.to_string()))
                .collect(),
            Err(e) => flights.iter().map(|_| Err(e.to_string())).collect(),
        };
    flights
        .into_iter()
        .zip(runs)
        .map(|((loaded_rad, _), run)| Flight { loaded_rad, run })
        .collect()
}

/// The virtual flight test and the identification of one case with one noise seed, up to the
/// identified model (no validation). Needs only the trim and linearisation of `r`.
pub fn fly_and_identify(
    plan: &Plan,
    r: &Reference,
    case: &CasePlan,
    seed: u64,
    method: Method,
) -> Result<CaseOutcome> {
    let flight = fly_batch(
        plan,
        r,
        vec![(excitation_samples(plan, case), seed)],
        Truth::Record,
    )
    .pop()
    .expect("one flight per case");
    identify_flight(plan, r, case, seed, method, flight)
}

/// The identification of one case's flight ([`fly_batch`]) with one noise seed, up to the
/// identified model (no validation): the second half of [`fly_and_identify`].
pub fn identify_flight(
    plan: &Plan,
    r: &Reference,
    case: &CasePlan,
    seed: u64,
    method: Method,
    flight: Flight,
) -> Result<CaseOutcome> {
    let loaded = flight.loaded_rad;
    let run = match flight.run {
        Ok(run) => run,
        Err(e) => {
            // A diverging flight (an unstable airframe flown open loop) is a diagnosis of this
            // case, not the end of the campaign.
            let empty = aero_model::FlightRecord::default();
            return Ok(CaseOutcome {
                id: case.id.clone(),
                name: case.name.clone(),
                seed,
                excitation: excitation_report(case),
                run: ClosedLoopRun {
                    measured: empty.clone(),
                    truth: empty,
                    truth_alpha_rad: Vec::new(),
                    rate_limited_steps: 0,
                    position_limited_steps: 0,
                },
                method,
                estimates: None,
                parameters: BTreeMap::new(),
                model: None,
                validation: None,
                warnings: Vec::new(),
                error: Some(format!("virtual flight test: {e}")),
            });
        }
    };
    let departure = departure(plan, &run);
    let mut warnings = Vec::new();
    if run.rate_limited_steps > 0 {
        warnings.push(format!(
            "the elevator actuator was rate limited on {} samples",
            run.rate_limited_steps
        ));
    }
    if run.position_limited_steps > 0 {
        warnings.push(format!(
            "the elevator actuator was position limited on {} samples",
            run.position_limited_steps
        ));
    }
    let mut out = CaseOutcome {
        id: case.id.clone(),
        name: case.name.clone(),
        seed,
        excitation: excitation_report(case),
        run,
        method,
        estimates: None,
        parameters: BTreeMap::new(),
        model: None,
        validation: None,
        warnings,
        error: None,
    };
    if let Some(d) = departure {
        // The aerodynamic data end at the stall: what the record shows past it is not the
        // airplane's, and a model identified from it would be.
        out.error = Some(format!("virtual flight test: {d}"));
        return Ok(out);
    }
    let coefficients = plan
        .identification
        .equations
        .iter()
        .any(|e| e.output.is_coefficient());
    let mut measured = std::mem::take(&mut out.run.measured);
    let m = match manoeuvre_taking(&case.name, &mut measured, coefficients) {
        Ok(mut m) => {
            // The injected excitation is known exactly: a signal of the manoeuvre (the
            // instrument of `iv`).
            m.signals.insert(Signal::Loaded, loaded);
            m
        }
        Err(e) => {
            out.run.measured = measured;
            out.error = Some(format!("identification: {e}"));
            return Ok(out);
        }
    };
    let ms = [m];
    let estimated = crate::method::estimate(method, &ms, &plan.identification);
    let [m] = ms;
    restore_record(&mut measured, m);
    out.run.measured = measured;
    let est = match estimated {
        Ok(e) => e,
        Err(e) => {
            out.error = Some(format!("identification: {e}"));
            return Ok(out);
        }
    };
    let rc = reference_condition(plan, r);
    let tangents = est.tangent_parameters(&rc);
    for p in &est.parameters {
        let reference = r.derivatives.get(&p.name);
        let tangent = tangents.get(&p.name).copied();
        let value = tangent.unwrap_or(p.estimate);
        let rel = reference
            .filter(|v| *v != 0.0)
            .map(|v| 100.0 * (value - v) / v);
        out.parameters.insert(
            p.name.clone(),
            ParameterReport {
                unit: est.parameter_unit(&p.name),
                estimate: p.estimate,
                std_error: p.std_error,
                std_error_colored: p.std_error_colored,
                relative_std_error_pct: (p.estimate != 0.0
                    && p.estimate.is_finite()
                    && p.std_error_colored.is_finite())
                .then(|| 100.0 * p.std_error_colored / p.estimate.abs()),
                reference,
                tangent,
                relative_error_pct: rel,
            },
        );
    }
    out.warnings.extend(est.warnings.iter().cloned());
    out.warnings.extend(est.tangent_warnings(&rc));
    out.warnings.extend(fed_back_products(plan, &est.structure));
    match est.to_linear_model_with_notes(&rc) {
        Ok((model, notes)) => {
            out.warnings.extend(notes);
            out.model = Some(model);
        }
        Err(e) => out.error = Some(format!("model assembly: {e}")),
    }
    out.estimates = Some(est);
    Ok(out)
}

/// The trim of a campaign's airplane with its open- and closed-loop modes (`aeroid trim`).
#[derive(Debug, Clone)]
pub struct TrimSummary {
    /// Trim, linear model and derivatives.
    pub reference: Reference,
    /// Open-loop modes of the linear model.
    pub modes: aero_model::LongitudinalModes,
    /// The linear closed loop under the campaign's law.
    pub closed_loop: fcs_law::ClosedLoopLinear,
}

/// Trims and linearises the campaign's airplane and computes its modes, open loop and under
/// the campaign's law (the airframe's validation responses are not simulated).
pub fn trim_summary(plan: &Plan) -> Result<TrimSummary> {
    let reference = reference_without_tests(plan)?;
    let modes = aero_model::modes(&reference.linear.a)?;
    let closed_loop = fcs_law::ClosedLoopLinear::new(
        &reference.linear,
        &plan.law,
        plan.aircraft.actuator.time_constant_s,
    );
    Ok(TrimSummary {
        reference,
        modes,
        closed_loop,
    })
}

/// The virtual flight test of one case (`aeroid simulate`): the measured record with the
/// campaign's sensor noise (seed `seed`, default the campaign's), or with `truth` the
/// noise-free record.
pub fn simulate_case(
    plan: &Plan,
    case: &str,
    seed: Option<u64>,
    truth: bool,
) -> Result<FlightRecord> {
    let c = plan.case(case)?;
    let r = reference_without_tests(plan)?;
    let mut loaded = vec![0.0; c.samples];
    c.excitation.sample_into(plan.sample_rate_hz, &mut loaded);
    let noise = if truth {
        NoiseModel::none()
    } else {
        NoiseModel {
            seed: seed.unwrap_or(plan.noise.seed),
            ..plan.noise
        }
    };
    let run = simulate_closed_loop(&r.trim, &plan.law, &loaded, plan.dt_s(), &noise)?;
    Ok(if truth { run.truth } else { run.measured })
}

/// The excitation design of the paper's Section 4 (`aeroid design`) for the campaign's
/// airplane, law and sample rate.
pub fn design(plan: &Plan) -> Result<spectral::Design> {
    let r = reference_without_tests(plan)?;
    let sensor = |c: aero_model::Channel| plan.noise.std[c as usize];
    let defaults = spectral::DesignOptions::default();
    let noise = [
        sensor(aero_model::Channel::Alpha),
        sensor(aero_model::Channel::Q),
    ];
    let opts = spectral::DesignOptions {
        dt_s: plan.dt_s(),
        // The campaign's sensor noise where it has one (a noise-free campaign keeps the
        // default 0.1 deg, 0.1 deg/s, so the bounds exist).
        noise_std_rad: [
            if noise[0] > 0.0 {
                noise[0]
            } else {
                defaults.noise_std_rad[0]
            },
            if noise[1] > 0.0 {
                noise[1]
            } else {
                defaults.noise_std_rad[1]
            },
        ],
        ..defaults
    };
    Ok(spectral::design(&r.trim, &plan.law, &opts)?)
}

/// Warnings for the selected candidate terms that multiply the elevator by another signal
/// while a control law feeds the airplane's motion back into the elevator: in closed loop
/// the elevator follows that motion, so such a product can stand for the law's correlation
/// (an `alpha*elevator` for an `alpha^2`) rather than for aerodynamics.
fn fed_back_products(
    plan: &Plan,
    structure: &[ident_ls::structure::EquationStructure],
) -> Vec<String> {
    if matches!(plan.law, fcs_law::ControlLaw::OpenLoop) {
        return Vec::new();
    }
    let mut out = Vec::new();
    for st in structure {
        let Some(spec) = plan
            .identification
            .structure
            .iter()
            .find(|s| s.equation == st.equation)
        else {
            continue;
        };
        for label in &st.selected {
            let Some(ident_ls::Regressor::Expr(e)) =
                spec.candidates.iter().find(|c| c.short_name() == label)
            else {
                continue;
            };
            let names = e.expr.names();
            let elevator = |n: &&str| matches!(ident_ls::Signal::parse(n), Ok(Signal::Elevator));
            if names.iter().any(elevator) && !names.iter().all(elevator) {
                out.push(format!(
                    "equation `{}`: the selected term `{label}` multiplies the elevator by another signal while the `{}` law moves the elevator with the airplane's motion; in closed loop the elevator follows that motion, so the term may stand for that correlation rather than for aerodynamics (docs/large-amplitude-discussion.md)",
                    st.equation,
                    plan.law.name()
                ));
            }
        }
    }
    out
}

/// One case flown without sensor noise: the loaded excitation and the closed-loop run.
fn fly_noise_free(
    plan: &Plan,
    r: &Reference,
    case: &CasePlan,
) -> Result<(Vec<f64>, ClosedLoopRun)> {
    let mut loaded = vec![0.0; case.samples];
    case.excitation
        .sample_into(plan.sample_rate_hz, &mut loaded);
    let run = simulate_closed_loop(
        &r.trim,
        &plan.law,
        &loaded,
        plan.dt_s(),
        &NoiseModel::none(),
    )?;
    Ok((loaded, run))
}

/// The peak angle-of-attack excursion of one case's noise-free flight, `max |alpha(t) -
/// alpha(0)|`, rad: the disturbance budget inputs are compared at.
///
/// # Errors
/// The flight diverging.
pub fn alpha_excursion_rad(plan: &Plan, r: &Reference, case: &CasePlan) -> Result<f64> {
    let (_, run) = fly_noise_free(plan, r, case)?;
    let a = &run.truth.alpha_rad;
    let a0 = a.first().copied().unwrap_or(0.0);
    Ok(a.iter().fold(0.0f64, |m, v| m.max((v - a0).abs())))
}

/// The identification signal each sensor channel is recorded as (`manoeuvre_of`); `None`
/// for the channels the identification does not read (`nz`, and the loaded excitation,
/// known exactly).
fn channel_signal(c: aero_model::Channel) -> Option<Signal> {
    use aero_model::Channel as C;
    Some(match c {
        C::Airspeed => Signal::Airspeed,
        C::Alpha => Signal::Alpha,
        C::Q => Signal::Q,
        C::Theta => Signal::Theta,
        C::Altitude => Signal::Altitude,
        C::Ax => Signal::Ax,
        C::Az => Signal::Az,
        C::Axk => Signal::Axk,
        C::Elevator => Signal::Elevator,
        C::Nz | C::ElevatorLoaded => return None,
    })
}

/// One parameter's estimate predicted before flight ([`predicted_scatter`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PredictedParameter {
    /// The estimate from the noise-free flight, SI: where the noise scatters it about to
    /// first order; its error is the model's and the method's, not the noise's.
    pub noise_free: f64,
    /// The predicted standard deviation from the sensor noise, SI (first order).
    pub std_error: f64,
    /// The predicted bias from the noise in the regressors, SI (second order, errors in
    /// variables): the estimates' mean is about `noise_free + bias`.
    pub bias: f64,
}

/// The predicted scatter of the campaign's equation-error estimates for one case, before
/// flight: the case is flown without noise (the campaign's airplane, law and input) and
/// `ident_ls::scatter::predict` gives the first-order standard deviations of the estimates
/// that the campaign's sensor noise would cause (the structure, when the campaign searches
/// one, chosen on that noise-free record). Per parameter name.
///
/// # Errors
/// The noise-free flight diverging, or the identification failing on it (a missing signal,
/// collinear regressors).
pub fn predicted_scatter(
    plan: &Plan,
    r: &Reference,
    case: &CasePlan,
) -> Result<BTreeMap<String, PredictedParameter>> {
    let (loaded, run) = fly_noise_free(plan, r, case)?;
    let coefficients = plan
        .identification
        .equations
        .iter()
        .any(|e| e.output.is_coefficient());
    let mut m = manoeuvre_of(&case.name, &run.measured, coefficients)
        .map_err(crate::CampaignError::Ident)?;
    m.signals.insert(Signal::Loaded, loaded);
    let ms = [m];
    let chosen;
    let spec = if plan.identification.structure.is_empty() {
        &plan.identification
    } else {
        chosen = ident_ls::structure::determine(&ms, &plan.identification)
            .map_err(crate::CampaignError::Ident)?
            .0;
        &chosen
    };
    let noise: Vec<(String, f64)> = aero_model::Channel::ALL
        .iter()
        .filter_map(|&c| {
            channel_signal(c).map(|s| (s.name().to_string(), plan.noise.std[c as usize]))
        })
        .collect();
    let eqs = ident_ls::scatter::predict(&ms, spec, &noise).map_err(crate::CampaignError::Ident)?;
    Ok(eqs
        .iter()
        .flat_map(|e| {
            e.names
                .iter()
                .zip(e.noise_free.iter().zip(&e.std_error).zip(&e.bias))
                .map(|(n, ((v, sd), b))| {
                    (
                        n.clone(),
                        PredictedParameter {
                            noise_free: *v,
                            std_error: *sd,
                            bias: *b,
                        },
                    )
                })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_selected_product_with_the_fed_back_elevator_is_a_closed_loop_warning() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs/campaigns/large-amplitude.toml");
        let mut plan = crate::load_campaign(&path).unwrap();
        let chose = |labels: &[&str]| {
            vec![ident_ls::structure::EquationStructure {
                equation: "Z".into(),
                selected: labels.iter().map(|l| l.to_string()).collect(),
                steps: Vec::new(),
            }]
        };
        let w = fed_back_products(&plan, &chose(&["alpha", "alpha*elevator"]));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("`alpha*elevator`") && w[0].contains("`fbw` law"),
            "{w:?}"
        );
        // A term without the elevator, or no law feeding back: nothing to say.
        assert!(fed_back_products(&plan, &chose(&["alpha^2"])).is_empty());
        plan.law = fcs_law::ControlLaw::OpenLoop;
        assert!(fed_back_products(&plan, &chose(&["alpha*elevator"])).is_empty());
    }

    #[test]
    fn the_airframe_tests_of_one_trim_and_plan_are_computed_once_per_process_and_equal_a_fresh_run()
    {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs/campaigns/table1.toml");
        let plan = crate::load_campaign(&path).unwrap();
        let r = reference_without_tests(&plan).unwrap();
        let first = airframe_tests(&plan, &r).unwrap().unwrap();
        let second = airframe_tests(&plan, &r).unwrap().unwrap();
        let fresh = simulate_airframe_tests(&r.trim, &r.test_plan)
            .unwrap()
            .with_phugoid_fit(&r.test_plan)
            .unwrap();
        assert_eq!(first, fresh);
        assert_eq!(second, fresh);
        let entries = airframe_tests_cache()
            .iter()
            .filter(|(t, p, _)| *t == r.trim && *p == r.test_plan)
            .count();
        assert_eq!(entries, 1);
    }
}
