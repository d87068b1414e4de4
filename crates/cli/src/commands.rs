//! The `trim` and `simulate` commands.

use crate::campaign::load_campaign;
use crate::error::input_error;
use crate::fsio::write_atomic;
use crate::pipeline::reference;
use aero_model::{modes, Mode, NoiseModel};
use fcs_law::{simulate_closed_loop, ClosedLoopLinear};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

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
}

impl From<&Mode> for ModeJson {
    fn from(m: &Mode) -> Self {
        ModeJson {
            omega_rad_s: m.omega_rad_s,
            damping: m.damping,
            period_s: m.period_s(),
        }
    }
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
}

#[derive(Serialize)]
struct ClosedLoopJson {
    law: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    short_period: Option<ModeJson>,
    eigenvalues: Vec<[f64; 2]>,
}

/// `aeroid trim CAMPAIGN [--json]`: trim, derivatives, modes (open loop and closed loop).
pub fn run_trim(path: &Path, json: bool) -> anyhow::Result<String> {
    let plan = load_campaign(path)?;
    let r = reference(&plan)?;
    let m = modes(&r.linear.a)?;
    let cl = ClosedLoopLinear::new(&r.linear, &plan.law, plan.aircraft.actuator.time_constant_s);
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
    };
    if json {
        return Ok(serde_json::to_string_pretty(&report)? + "\n");
    }
    let mut s = String::new();
    use std::fmt::Write;
    writeln!(
        s,
        "campaign  {}   aircraft  {}",
        plan.name, plan.aircraft.name
    )?;
    writeln!(
        s,
        "trim      V = {:.2} m/s, h = {:.0} m, gamma = {:.2} deg: alpha = {:.3} deg, elevator = {:.3} deg, thrust = {:.0} N",
        t.state.airspeed_mps,
        t.state.altitude_m,
        t.condition.flight_path_rad.to_degrees(),
        report.trim.alpha_deg,
        report.trim.elevator_deg,
        t.thrust_n
    )?;
    writeln!(s, "\nderivatives (SI, per rad)")?;
    let d = r.derivatives.named();
    for row in d.chunks(5) {
        let cells: Vec<String> = row
            .iter()
            .map(|(n, v)| format!("{n:>8} {v:>10.5}"))
            .collect();
        writeln!(s, "  {}", cells.join("  "))?;
    }
    writeln!(s, "\nmodes (open loop)")?;
    for (name, md) in [("short period", &m.short_period), ("phugoid", &m.phugoid)] {
        writeln!(
            s,
            "  {name:<13} omega = {:.4} rad/s  damping = {:.4}{}",
            md.omega_rad_s,
            md.damping,
            md.period_s()
                .map(|p| format!("  period = {p:.2} s"))
                .unwrap_or_default()
        )?;
    }
    if let Some(sp) = cl.short_period() {
        writeln!(
            s,
            "closed loop ({})\n  short period  omega = {:.4} rad/s  damping = {:.4}",
            plan.law.name(),
            sp.omega_rad_s,
            sp.damping
        )?;
    }
    Ok(s)
}

/// `aeroid simulate CAMPAIGN --case NAME --out FILE.csv [--truth] [--seed N]`.
pub fn run_simulate(
    path: &Path,
    case: &str,
    out: &Path,
    truth: bool,
    seed: Option<u64>,
) -> anyhow::Result<String> {
    let plan = load_campaign(path)?;
    let c = plan.case(case)?;
    if out.is_dir() {
        return Err(input_error(format!(
            "{}: is a directory; give a CSV file name",
            out.display()
        )));
    }
    let r = reference(&plan)?;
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
    let rec = if truth { &run.truth } else { &run.measured };
    write_atomic(out, crate::recordcsv::to_csv(rec, truth).as_bytes())?;
    Ok(format!(
        "wrote {} ({} samples, case `{}`{})\n",
        out.display(),
        rec.len(),
        c.name,
        if truth { ", truth" } else { "" }
    ))
}
