//! The kinematic-consistency report (`aeroid compat`) of an identification file's records.

use crate::ReportError;
use campaign::LoadedIdent;
use ident_ls::KinematicCheck;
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

/// The report of [`LoadedIdent::check_kinematics`]: per equation the residual before and
/// after, the estimated lever arm and biases (rates in deg/s) with their coloured standard
/// errors, and the findings; JSON or text.
pub fn render(
    loaded: &LoadedIdent,
    check: &KinematicCheck,
    json: bool,
) -> Result<String, ReportError> {
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    if json {
        return crate::versioned_json(
            "aeroid.compat/1",
            &CompatJson {
                file: loaded.path.display().to_string(),
                manoeuvres: loaded.manoeuvres.len(),
                samples,
                alpha_vane_ahead_m: loaded.alpha_vane_ahead_m,
                check,
            },
        );
    }
    Ok(text(
        &loaded.path,
        loaded.manoeuvres.len(),
        samples,
        loaded.alpha_vane_ahead_m,
        check,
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
    if let Some(t) = &c.time_shift {
        let _ = writeln!(
            s,
            "\nalpha time shift: best {:+.3} s (residual {:.3e} rad/s with a bias only) against the lever arm ({:.3e} rad/s): {}",
            t.alpha_lag_s,
            t.rms_shifted,
            t.rms_lever_arm,
            if t.preferred {
                "the time shift explains the record better"
            } else {
                "no time shift preferred"
            }
        );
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
