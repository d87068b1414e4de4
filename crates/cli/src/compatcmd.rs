//! `aeroid compat IDENT.toml [--json]`: the kinematic consistency of the records an
//! identification file names (`ident_ls::check_kinematics`), before any derivative is
//! estimated from them.

use crate::error::input_error;
use crate::identfile::load;
use ident_ls::{check_kinematics, KinematicCheck};
use serde::Serialize;
use std::fmt::Write;
use std::path::Path;

#[derive(Serialize)]
struct CompatJson<'a> {
    file: String,
    manoeuvres: usize,
    samples: usize,
    /// `data.alpha_vane_ahead_m` when the file refers alpha already.
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha_vane_ahead_m: Option<f64>,
    #[serde(flatten)]
    check: &'a KinematicCheck,
}

/// Runs the check on the identification file's records; the text or JSON report.
pub fn run_compat(path: &Path, json: bool) -> anyhow::Result<String> {
    let loaded = load(path)?;
    let check =
        check_kinematics(&loaded.manoeuvres, &loaded.spec.differentiation).map_err(|e| {
            // a missing signal is the [data.signals] table's; the differentiator and the
            // regression name what they found
            let key = if matches!(e, ident_ls::IdentError::Spec(_)) {
                " [data.signals]:"
            } else {
                ""
            };
            input_error(format!("{}:{key} {e}", path.display()))
        })?;
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    if json {
        let doc = CompatJson {
            file: path.display().to_string(),
            manoeuvres: loaded.manoeuvres.len(),
            samples,
            alpha_vane_ahead_m: loaded.alpha_vane_ahead_m,
            check: &check,
        };
        return Ok(serde_json::to_string_pretty(&doc)? + "\n");
    }
    Ok(text(
        path,
        loaded.manoeuvres.len(),
        samples,
        loaded.alpha_vane_ahead_m,
        &check,
    ))
}

/// A parameter in the unit an engineer reads it in (deg/s for rate biases).
fn shown(name: &str, v: f64) -> (f64, &'static str) {
    match name {
        "x_alpha_m" => (v, "m"),
        "b_v_mps2" => (v, "m/s^2"),
        _ => (v.to_degrees(), "deg/s"),
    }
}

fn text(
    path: &Path,
    manoeuvres: usize,
    samples: usize,
    vane_ahead_m: Option<f64>,
    c: &KinematicCheck,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Kinematic consistency: {}", path.display());
    let _ = writeln!(
        s,
        "{manoeuvres} manoeuvre(s), {samples} samples; wings level, flat earth, body-axis specific forces"
    );
    if let Some(x) = vane_ahead_m {
        let _ = writeln!(
            s,
            "alpha already referred from a vane {x} m ahead (data.alpha_vane_ahead_m): x_alpha below is what remains"
        );
    }
    for e in &c.equations {
        let _ = writeln!(s, "\n{}: {}", e.name, e.equation);
        let _ = writeln!(
            s,
            "  residual rms {:.3e} -> {:.3e} {}",
            e.rms_before, e.rms_after, e.unit
        );
        for p in &e.parameters {
            let (v, unit) = shown(&p.name, p.estimate);
            let (sd, _) = shown(&p.name, p.std_error_colored);
            let _ = writeln!(
                s,
                "  {:<14} {:>+11.4} {unit:<6} +- {:.4} (coloured)",
                p.name, v, sd
            );
        }
    }
    if c.warnings.is_empty() {
        s.push_str("\nNo inconsistency above the reporting floors.\n");
    } else {
        s.push_str("\nFindings:\n");
        for w in &c.warnings {
            let _ = writeln!(s, "- {w}");
        }
    }
    s
}
