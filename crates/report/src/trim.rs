//! The trim report (`aeroid trim`): the trimmed state, the derivatives of the linear model,
//! its open-loop modes and the short period under the campaign's law.

use crate::ReportError;
use aero_model::Mode;
use campaign::{Plan, TrimSummary};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;

#[derive(Serialize)]
struct TrimJson {
    alpha_deg: f64,
    elevator_deg: f64,
    thrust_n: f64,
    airspeed_mps: f64,
    altitude_m: f64,
    theta_deg: f64,
    nz_g: f64,
}

#[derive(Serialize)]
struct ModeJson {
    omega_rad_s: f64,
    damping: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    period_s: Option<f64>,
    /// The pair of eigenvalues `[re, im]`.
    eigenvalues: [[f64; 2]; 2],
    /// True when an eigenvalue of the pair has a positive real part.
    unstable: bool,
}

impl From<&Mode> for ModeJson {
    fn from(m: &Mode) -> Self {
        ModeJson {
            omega_rad_s: m.omega_rad_s,
            damping: m.damping,
            period_s: m.period_s(),
            eigenvalues: m.eigenvalues.map(|(re, im)| [re, im]),
            unstable: m.eigenvalues.iter().any(|e| e.0 > 0.0),
        }
    }
}

/// The time to double amplitude of a divergence with real part `re > 0`, s.
fn time_to_double_s(re: f64) -> f64 {
    std::f64::consts::LN_2 / re
}

/// What a reader must know about the modes: an unstable pair, a divergence/convergence split
/// that has no frequency or damping, an unstable closed loop.
fn mode_warnings(
    m: &aero_model::LongitudinalModes,
    closed: &[(f64, f64)],
    law: &str,
) -> Vec<String> {
    let mut w = Vec::new();
    for (name, md) in [("short period", &m.short_period), ("phugoid", &m.phugoid)] {
        let worst = md
            .eigenvalues
            .iter()
            .map(|e| e.0)
            .fold(f64::NEG_INFINITY, f64::max);
        if !md.regular {
            w.push(format!(
                "open loop: the {name} pair is real with opposite signs ({:+.4} and {:+.4} 1/s): a divergence, not an oscillation; the bare airframe is statically unstable (time to double {:.2} s), and its omega and damping are not a mode's",
                md.eigenvalues[0].0,
                md.eigenvalues[1].0,
                time_to_double_s(worst)
            ));
        } else if worst > 0.0 {
            w.push(format!(
                "open loop: the {name} is unstable (real part {worst:+.4} 1/s, time to double {:.2} s)",
                time_to_double_s(worst)
            ));
        }
    }
    if let Some(re) = closed
        .iter()
        .map(|e| e.0)
        .filter(|re| *re > 0.0)
        .reduce(f64::max)
    {
        w.push(format!(
            "closed loop ({law}): unstable, eigenvalue real part {re:+.4} 1/s (time to double {:.1} s); a slow divergence the law does not hold, so long records drift",
            time_to_double_s(re)
        ));
    }
    w
}

#[derive(Serialize)]
struct ModesJson {
    short_period: ModeJson,
    phugoid: ModeJson,
}

#[derive(Serialize)]
struct TrimReport {
    campaign: String,
    aircraft: String,
    trim: TrimJson,
    derivatives: BTreeMap<String, f64>,
    modes: ModesJson,
    closed_loop: ClosedLoopJson,
    warnings: Vec<String>,
}

#[derive(Serialize)]
struct ClosedLoopJson {
    law: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    short_period: Option<ModeJson>,
    eigenvalues: Vec<[f64; 2]>,
}

/// The trim report (`aeroid trim`): trim, derivatives, modes open loop and under the law;
/// JSON or text.
pub fn render(plan: &Plan, summary: &TrimSummary, json: bool) -> Result<String, ReportError> {
    let r = &summary.reference;
    let m = &summary.modes;
    let cl = &summary.closed_loop;
    let t = &r.trim;
    let report = TrimReport {
        campaign: plan.name.clone(),
        aircraft: plan.aircraft.name.clone(),
        trim: TrimJson {
            alpha_deg: t.state.alpha_rad.to_degrees(),
            elevator_deg: t.elevator_rad.to_degrees(),
            thrust_n: t.thrust_n,
            airspeed_mps: t.state.airspeed_mps,
            altitude_m: t.state.altitude_m,
            theta_deg: t.state.theta_rad.to_degrees(),
            nz_g: t.nz_g(),
        },
        derivatives: r
            .derivatives
            .named()
            .iter()
            .map(|(n, v)| (n.to_string(), *v))
            .collect(),
        modes: ModesJson {
            short_period: (&m.short_period).into(),
            phugoid: (&m.phugoid).into(),
        },
        closed_loop: ClosedLoopJson {
            law: plan.law.name().into(),
            short_period: cl.short_period().as_ref().map(ModeJson::from),
            eigenvalues: cl.eigenvalues().iter().map(|z| [z.0, z.1]).collect(),
        },
        warnings: mode_warnings(m, &cl.eigenvalues(), plan.law.name()),
    };
    if json {
        return crate::versioned_json("aeroid.trim/1", &report);
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "campaign  {}   aircraft  {}",
        plan.name, plan.aircraft.name
    );
    let _ = writeln!(
        s,
        "trim      V = {:.2} m/s, h = {:.0} m, gamma = {:.2} deg: alpha = {:.3} deg, elevator = {:.3} deg, thrust = {:.0} N",
        t.state.airspeed_mps,
        t.state.altitude_m,
        t.condition.flight_path_rad.to_degrees(),
        report.trim.alpha_deg,
        report.trim.elevator_deg,
        t.thrust_n
    );
    let _ = writeln!(s, "\nderivatives (SI, per rad)");
    let d = r.derivatives.named();
    for row in d.chunks(5) {
        let cells: Vec<String> = row
            .iter()
            .map(|(n, v)| format!("{n:>8} {v:>10.5}"))
            .collect();
        let _ = writeln!(s, "  {}", cells.join("  "));
    }
    let _ = writeln!(s, "\nmodes (open loop)");
    for (name, md) in [("short period", &m.short_period), ("phugoid", &m.phugoid)] {
        let _ = writeln!(
            s,
            "  {name:<13} omega = {:.4} rad/s  damping = {:.4}{}",
            md.omega_rad_s,
            md.damping,
            md.period_s()
                .map(|p| format!("  period = {p:.2} s"))
                .unwrap_or_default()
        );
    }
    if let Some(sp) = cl.short_period() {
        let _ = writeln!(
            s,
            "closed loop ({})\n  short period  omega = {:.4} rad/s  damping = {:.4}",
            plan.law.name(),
            sp.omega_rad_s,
            sp.damping
        );
    }
    if !report.warnings.is_empty() {
        let _ = writeln!(s, "\nwarnings");
        for w in &report.warnings {
            let _ = writeln!(s, "  - {w}");
        }
    }
    Ok(s)
}
