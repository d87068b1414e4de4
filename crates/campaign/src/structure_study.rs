//! Structure determination at large amplitude: a campaign whose equations have candidates
//! (`candidates`, `select`) is run twice over the same flights, once with the structure search
//! and once with only the always-in regressors (the linear model), and compared case by case:
//! which candidate terms were selected (in how many seeds), the RMS relative error over the
//! seeds of the five Table 1 derivatives (for the structure model its tangent at trim,
//! `ident_ls::Estimates::tangent_parameters`), and the CCAR-60 checks passed.
//!
//! `cargo xtask structure` runs `configs/campaigns/large-amplitude.toml` with it and writes
//! docs/large-amplitude.md. Both runs fly the same seeded records (the flight does not depend
//! on the identification), so the comparison is paired.

use crate::error::Result;
use crate::paper::TABLE1_PARAMS;
use crate::plan::Plan;
use crate::run::{run_plan, CaseSummary, RunOptions, Silent};
use crate::table1::{group, param_stats, worst, Stats};
use serde::Serialize;
use std::collections::BTreeMap;

/// How one identified model of a case scored over the seeds.
#[derive(Debug, Clone, Serialize)]
pub struct ModelScore {
    /// Relative error statistics of the Table 1 derivatives over the seeds, %.
    pub error_pct: BTreeMap<String, Stats>,
    /// The largest RMS of them, % (NaN when none was estimated).
    pub worst_rms_pct: f64,
    /// The derivative it belongs to.
    pub worst_parameter: String,
    /// CCAR-60 checks passed, summed over the seeds.
    pub checks_passed: usize,
    /// CCAR-60 checks made, summed over the seeds.
    pub checks: usize,
    /// Seeds whose validation passed as a whole.
    pub validations_passed: usize,
    /// Equation -> residual RMS of the fit, mean over the seeds (the output's unit).
    pub residual_rms: BTreeMap<String, f64>,
}

/// One case of the study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyRow {
    /// The case name.
    pub name: String,
    /// Mean over the seeds of the largest true angle-of-attack excursion from trim, deg.
    pub alpha_excursion_deg: f64,
    /// Equation -> selected candidate term -> number of seeds that selected it.
    pub selected: BTreeMap<String, BTreeMap<String, usize>>,
    /// The linear model (always-in regressors only).
    pub linear: ModelScore,
    /// The model chosen by structure determination.
    pub structure: ModelScore,
    /// Warnings of the structure runs, each once, with the number of seeds that gave it.
    pub warnings: Vec<(String, usize)>,
}

/// The whole study (the JSON of `cargo xtask structure --json`).
#[derive(Debug, Clone, Serialize)]
pub struct StructureStudy {
    /// Campaign name.
    pub campaign: String,
    /// Noise seeds per case.
    pub seeds: u64,
    /// The cases, in campaign order.
    pub rows: Vec<StudyRow>,
}

fn score(cases: &[&CaseSummary]) -> ModelScore {
    let mut error_pct = BTreeMap::new();
    for p in TABLE1_PARAMS {
        if let Some(s) = param_stats(cases, p) {
            error_pct.insert(p.to_string(), s);
        }
    }
    let (w, wp) = worst(&error_pct);
    let (mut passed, mut total, mut whole) = (0, 0, 0);
    for c in cases {
        if let Some(v) = &c.validation {
            passed += v.checks.iter().filter(|k| k.passed).count();
            total += v.checks.len();
            whole += usize::from(v.passed);
        }
    }
    let mut residual_rms: BTreeMap<String, f64> = BTreeMap::new();
    for c in cases {
        for (eq, e) in &c.equations {
            *residual_rms.entry(eq.clone()).or_default() += e.residual_rms / cases.len() as f64;
        }
    }
    ModelScore {
        residual_rms,
        error_pct,
        worst_rms_pct: if w.is_finite() { w } else { f64::NAN },
        worst_parameter: wp,
        checks_passed: passed,
        checks: total,
        validations_passed: whole,
    }
}

/// Runs `plan` (whose equations have candidates) with and without its structure search over
/// `seeds` seeds and compares the two per case (see the module documentation).
///
/// # Errors
/// An input error for a plan without candidates (nothing to compare); the errors of
/// [`run_plan`].
pub fn structure_study(plan: &Plan, seeds: u64) -> Result<StructureStudy> {
    if plan.identification.structure.is_empty() {
        return Err(crate::error::input(format!(
            "campaign `{}`: no equation has candidates (`candidates`, `select`): nothing to compare with the linear model",
            plan.name
        )));
    }
    let mut linear_plan = plan.clone();
    linear_plan.identification.structure.clear();
    let opts = RunOptions {
        seeds,
        ..RunOptions::default()
    };
    let (with, _) = run_plan(plan, &opts, &Silent)?;
    let (without, _) = run_plan(&linear_plan, &opts, &Silent)?;
    let lin_groups = group(&without);
    let mut rows = Vec::new();
    for (name, cases) in group(&with) {
        let lin = lin_groups
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| c.clone())
            .unwrap_or_default();
        let mut selected: BTreeMap<String, BTreeMap<String, usize>> = BTreeMap::new();
        for c in &cases {
            for (eq, s) in &c.equations {
                let always = plan
                    .identification
                    .equations
                    .iter()
                    .find(|e| &e.name == eq)
                    .map(|e| e.regressors.len())
                    .unwrap_or(0);
                let entry = selected.entry(eq.clone()).or_default();
                for term in s.selected.iter().skip(always) {
                    *entry.entry(term.clone()).or_default() += 1;
                }
            }
        }
        let mut warnings: Vec<(String, usize)> = Vec::new();
        for c in &cases {
            for w in &c.warnings {
                match warnings.iter_mut().find(|(x, _)| x == w) {
                    Some((_, k)) => *k += 1,
                    None => warnings.push((w.clone(), 1)),
                }
            }
        }
        rows.push(StudyRow {
            name: name.to_string(),
            alpha_excursion_deg: cases.iter().map(|c| c.alpha_excursion_deg).sum::<f64>()
                / cases.len().max(1) as f64,
            selected,
            linear: score(&lin),
            structure: score(&cases),
            warnings,
        });
    }
    Ok(StructureStudy {
        campaign: plan.name.clone(),
        seeds,
        rows,
    })
}
