//! Identification method names (`ls`, `output-error`, `ftr`, `iv`) and their dispatch.
//!
//! * `ls`: equation-error least squares ([`ident_ls::estimate`]).
//! * `output-error`: output-error maximum likelihood ([`ident_ls::output_error`]) with the
//!   FVSysID conventions (diagonal noise covariance, RK4 with the step-averaged input at
//!   mid-step, analytic sensitivities, initial state from the first measured sample).
//!   Manoeuvres that are contiguous in time (each starting one sample after the previous
//!   one ends, as a record split into files) are joined into one record started once;
//!   otherwise each is its own record.
//! * `ftr`: Fourier-transform regression ([`ident_ls::ftr::estimate_ftr`], default band).
//! * `iv`: instrumental variables with the loaded excitation ([`ident_ls::iv::estimate_iv`]);
//!   needs the loaded signal, so one manoeuvre with its `loaded` series (signal
//!   [`ident_ls::Signal::Loaded`]).

use ident_ls::{Estimates, EstimationSpec, Manoeuvre};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The method names aeroid knows.
pub const METHODS: [&str; 4] = ["ls", "output-error", "ftr", "iv"];

/// Checks a method name; the error text lists the known ones.
pub fn check_method_name(name: &str) -> Result<(), String> {
    if METHODS.contains(&name) {
        Ok(())
    } else {
        Err(format!(
            "unknown identification method `{name}` (methods: {})",
            METHODS.join(", ")
        ))
    }
}

/// A one-line description of a method (for report headers).
pub fn describe(method: &str) -> &'static str {
    match method {
        "ls" => "equation-error least squares",
        "output-error" => "output-error maximum likelihood",
        "ftr" => "Fourier-transform regression",
        "iv" => "instrumental variables with the loaded excitation",
        _ => "unknown method",
    }
}

/// The output-error options `estimate` uses for `manoeuvres`.
pub fn output_error_options(manoeuvres: &[Manoeuvre]) -> ident_ls::OutputErrorOptions {
    ident_ls::OutputErrorOptions {
        join_manoeuvres: ident_ls::output_error::contiguous(manoeuvres),
        ..Default::default()
    }
}

/// Runs the named identification method on `manoeuvres`. `iv` needs the known loaded
/// excitation of the (single) manoeuvre as its signal [`ident_ls::Signal::Loaded`] (rad);
/// the others ignore it.
pub fn estimate(
    method: &str,
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> Result<Estimates, String> {
    let e = |e: ident_ls::IdentError| e.to_string();
    match method {
        "ls" => ident_ls::estimate(manoeuvres, spec).map_err(e),
        "output-error" => {
            let (state_spec, notes) = ident_ls::output_error::state_form(spec);
            let mut est = ident_ls::estimate_output_error(
                manoeuvres,
                &state_spec,
                &output_error_options(manoeuvres),
            )
            .map_err(e)?;
            est.warnings.extend(notes);
            Ok(est)
        }
        "ftr" => ident_ls::ftr::estimate_ftr(manoeuvres, spec, &Default::default()).map_err(e),
        "iv" => {
            if !manoeuvres
                .iter()
                .all(|m| m.signal(ident_ls::Signal::Loaded).is_some())
            {
                return Err(
                    "method `iv` needs the loaded excitation (the injected signal), which this input does not give; run it from a campaign".into(),
                );
            }
            if manoeuvres.len() != 1 {
                return Err(format!(
                    "method `iv` takes one manoeuvre with its loaded excitation, got {} manoeuvres",
                    manoeuvres.len()
                ));
            }
            ident_ls::iv::estimate_iv(manoeuvres, spec, &Default::default()).map_err(e)
        }
        other => Err(check_method_name(other)
            .err()
            .unwrap_or_else(|| format!("method `{other}` is not available"))),
    }
}

#[derive(Serialize)]
struct JsonParameter {
    estimate: f64,
    std_error: f64,
    std_error_colored: f64,
}

#[derive(Serialize)]
struct JsonEquation {
    samples: usize,
    r_squared: f64,
    residual_rms: f64,
    condition_number: f64,
    max_vif: f64,
}

#[derive(Serialize)]
struct JsonReport<'a> {
    method: &'a str,
    parameters: BTreeMap<&'a str, JsonParameter>,
    equations: BTreeMap<&'a str, JsonEquation>,
    warnings: &'a [String],
}

/// The JSON report of any method, in the shape of `aeroid identify --json`:
/// `{"method", "parameters": {name: {estimate, std_error, std_error_colored}}, "equations":
/// {name: {samples, r_squared, residual_rms, condition_number, max_vif}}, "warnings"}`.
pub fn json_report(method: &str, est: &Estimates) -> anyhow::Result<String> {
    let report = JsonReport {
        method,
        parameters: est
            .parameters
            .iter()
            .map(|p| {
                (
                    p.name.as_str(),
                    JsonParameter {
                        estimate: p.estimate,
                        std_error: p.std_error,
                        std_error_colored: p.std_error_colored,
                    },
                )
            })
            .collect(),
        equations: est
            .equations
            .iter()
            .map(|e| {
                (
                    e.name.as_str(),
                    JsonEquation {
                        samples: e.samples,
                        r_squared: e.r_squared,
                        residual_rms: e.residual_rms,
                        condition_number: e.condition_number,
                        max_vif: e.max_vif,
                    },
                )
            })
            .collect(),
        warnings: &est.warnings,
    };
    let mut s = serde_json::to_string_pretty(&report)?;
    s.push('\n');
    Ok(s)
}

/// The body of `aeroid identify IDENT.toml --method METHOD [--json]`: loads the
/// identification file, runs `method` (overriding the file's `method` key) and returns the
/// JSON or the human tables. `iv` is refused (an identification file has no loaded signal).
pub fn run_identify_with_method(path: &Path, json: bool, method: &str) -> anyhow::Result<String> {
    check_method_name(method).map_err(crate::error::input_error)?;
    let loaded = crate::identfile::load(path)?;
    let file = path.display().to_string();
    let est = estimate(method, &loaded.manoeuvres, &loaded.spec)
        .map_err(|e| crate::error::input_error(format!("{file}: {e}")))?;
    if json {
        json_report(method, &est)
    } else {
        let text = crate::identfile::text_report(&loaded, &est);
        let mut lines = text.splitn(2, '\n');
        let _old_header = lines.next();
        let rest = lines.next().unwrap_or("");
        let mut s = format!(
            "Identification: {} (method {method}: {})\n",
            path.display(),
            describe(method)
        );
        if method == "output-error" {
            s.push_str(&format!(
                "Output error: {} (std error: Cramer-Rao bound)\n",
                if ident_ls::output_error::contiguous(&loaded.manoeuvres) {
                    "manoeuvres contiguous in time, joined into one record started once from the first sample"
                } else {
                    "each manoeuvre its own record, started from its first sample"
                }
            ));
        }
        s.push_str(rest);
        Ok(s)
    }
}
