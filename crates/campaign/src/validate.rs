//! Validation entry points: the CCAR-60 objective tests of an identified model, for one
//! campaign case (against the research airplane, law cut off) or for an identification
//! file's model against a measured flight record (proof of match).
//!
//! The model assembly and the checks are the library crates' (`ident_ls`,
//! `ccar60_validate`); this module only chooses the reference condition from the record.

use crate::error::{failed, input, Result};
use crate::ident::LoadedIdent;
use crate::pipeline::{reference, run_case};
use crate::plan::Plan;
use ccar60_validate::{ToleranceSet, Validation};
use ident_ls::{Manoeuvre, ReferenceCondition, Signal};
use std::path::Path;

/// The validation of one campaign case.
#[derive(Debug, Clone)]
pub struct CaseValidation {
    /// The case's id.
    pub id: String,
    /// The case's name.
    pub case: String,
    /// The noise seed it flew with.
    pub seed: u64,
    /// The objective tests.
    pub validation: Validation,
}

/// Identifies one case of the campaign (its base seed, the campaign's method) and validates
/// the identified model against the research airplane.
pub fn validate_campaign_case(plan: &Plan, case: &str) -> Result<CaseValidation> {
    if plan.validation.is_none() {
        return Err(input(format!(
            "{}: [validation] is disabled in this campaign",
            plan.path.display()
        )));
    }
    let c = plan.case(case)?.clone();
    let r = reference(plan).map_err(|e| match crate::pipeline::airframe_divergence(plan, &e) {
        Some(note) => failed(note),
        None => e,
    })?;
    let o = run_case(plan, &r, &c, plan.noise.seed, plan.method, true)?;
    if let Some(e) = &o.error {
        return Err(failed(format!("case `{}` ({}): {e}", c.id, c.name)));
    }
    let validation = o.validation.ok_or_else(|| {
        failed(format!(
            "case `{}` ({}): no validation result",
            c.id, c.name
        ))
    })?;
    Ok(CaseValidation {
        id: c.id,
        case: c.name,
        seed: o.seed,
        validation,
    })
}

/// Identifies from the identification file (its own method), then drives the identified
/// model with the recorded deflection of `flight` (read with the file's column map) from
/// its recorded initial state, and checks the match with the tolerance set read from
/// `tolerances` (default: CCAR-60's values).
pub fn validate_against_record(
    loaded: &LoadedIdent,
    flight: &Path,
    tolerances: Option<&Path>,
) -> Result<Validation> {
    let est = loaded.estimate(None)?;
    let rec_m = loaded.read_record(flight)?;
    let rec = rec_m.to_flight_record().map_err(input)?;
    let v0 = loaded.spec.airspeed_ref_mps.unwrap_or(est.airspeed_ref_mps);
    let rc = reference_condition_of(&rec_m, v0, loaded);
    let model = est.to_linear_model(&rc)?;
    let tol = match tolerances {
        Some(p) => crate::plan::load_tolerances(p)?,
        None => ToleranceSet::ccar60(),
    };
    let mut v = ccar60_validate::validate_against_record(&model, &rec, &tol)?;
    v.notes.extend(est.tangent_warnings(&rc));
    Ok(v)
}

/// The reference condition of a record: its first sample (alpha, theta, az, axk, elevator), the
/// reference airspeed `v0`, and the identification file's geometry.
fn reference_condition_of(m: &Manoeuvre, v0: f64, loaded: &LoadedIdent) -> ReferenceCondition {
    let first = |s: Signal, d: f64| m.signal(s).and_then(|x| x.first().copied()).unwrap_or(d);
    let alpha0 = first(Signal::Alpha, 0.0);
    let theta0 = first(Signal::Theta, alpha0);
    ReferenceCondition {
        airspeed_mps: v0,
        flight_path_rad: theta0 - alpha0,
        alpha_rad: alpha0,
        az_mps2: first(Signal::Az, -aero_model::G0_MPS2),
        axk_mps2: first(Signal::Axk, 0.0),
        mean_chord_m: loaded.spec.aircraft.map(|a| a.mean_chord_m),
        qbar_pa: None,
        mass: loaded.spec.aircraft,
        elevator_rad: m.signal(Signal::Elevator).and_then(|x| x.first().copied()),
    }
}
