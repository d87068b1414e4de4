//! The bundled multisine campaign (`configs/campaigns/multisine.toml`): the designed sweep of
//! Table 1 row 2 beside optimised multisines at the same amplitude. Its multisine cases are
//! identified, their loaded elevator is flat over the band and nil outside it, the relative
//! peak factor reaches the JSON report, and two runs agree exactly.

use crate::support;

use campaign::load_campaign;
use campaign::pipeline::{reference, run_case};
use campaign::Method;
use std::f64::consts::TAU;
use std::process::Command;
use support::{assert_success, repo, BIN};

const CAMPAIGN: &str = "configs/campaigns/multisine.toml";

/// `|X(w)|` of `x` sampled at `dt` (a finite Fourier transform at one frequency).
fn magnitude(x: &[f64], dt: f64, w_rad_s: f64) -> f64 {
    let (re, im) = x.iter().enumerate().fold((0.0, 0.0), |(re, im), (i, v)| {
        let th = w_rad_s * i as f64 * dt;
        (re + v * th.cos(), im - v * th.sin())
    });
    (re * re + im * im).sqrt() * dt
}

#[test]
fn multisine_cases_are_identified_with_a_flat_band_limited_elevator_and_repeat_exactly() {
    let plan = load_campaign(&repo().join(CAMPAIGN)).unwrap();
    let r = reference(&plan).unwrap();
    let multisines: Vec<_> = plan
        .cases
        .iter()
        .filter(|c| c.excitation.kind() == "multisine")
        .collect();
    assert_eq!(multisines.len(), 2);
    let dt = plan.dt_s();
    for c in multisines {
        let (low, high) = c.excitation.frequency_band_rad_s().unwrap();
        let o = run_case(&plan, &r, c, plan.noise.seed, Method::Ls, true).unwrap();
        assert!(o.error.is_none(), "{}: {:?}", c.name, o.error);
        for p in ["Z_alpha", "M_alpha", "M_q", "M_de"] {
            let rel = o.parameters[p].relative_error_pct.unwrap();
            assert!(rel.abs() < 10.0, "{}: {p}: {rel:+.2} %", c.name);
        }

        // The loaded elevator over one period: equal lines at the harmonics of 1/T in the
        // band (within 1 %), below 1e-3 of them at the harmonics outside it.
        let x = &o.run.measured.de_loaded_rad;
        let t = c.excitation.duration_s();
        let w0 = TAU / t;
        let mut inside = Vec::new();
        let mut outside = Vec::new();
        for k in 1..=60 {
            let w = k as f64 * w0;
            let m = magnitude(x, dt, w);
            if w >= low && w <= high {
                inside.push(m);
            } else {
                outside.push(m);
            }
        }
        let lo = inside.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = inside.iter().copied().fold(0.0, f64::max);
        assert!(inside.len() >= 5, "{}: {} lines", c.name, inside.len());
        assert!(
            hi / lo < 1.01,
            "{}: in-band lines {lo:.3e} .. {hi:.3e}",
            c.name
        );
        let out = outside.iter().copied().fold(0.0, f64::max);
        assert!(out < 1e-3 * lo, "{}: out-of-band line {out:.3e}", c.name);

        let again = run_case(&plan, &r, c, plan.noise.seed, Method::Ls, true).unwrap();
        assert_eq!(again.run.measured.de_rad, o.run.measured.de_rad);
        for (p, v) in &o.parameters {
            assert_eq!(
                again.parameters[p].estimate.to_bits(),
                v.estimate.to_bits(),
                "{p}"
            );
        }
    }
}

#[test]
fn run_json_reports_the_multisine_band_and_peak_factor_and_repeats_byte_for_byte() {
    let run = || {
        let out = Command::new(BIN)
            .args(["run", "--json", "--quiet"])
            .arg(repo().join(CAMPAIGN))
            .output()
            .unwrap();
        assert_success(&out);
        out.stdout
    };
    let first = run();
    assert_eq!(first, run(), "two runs differ");
    let v: serde_json::Value = serde_json::from_slice(&first).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    assert!(cases[0]["excitation"].get("peak_factor").is_none());
    for c in &cases[1..] {
        let e = &c["excitation"];
        assert_eq!(e["kind"], "multisine");
        assert_eq!(e["band_rad_s"][0].as_f64(), Some(0.15));
        let rpf = e["peak_factor"].as_f64().unwrap();
        assert!((1.0..1.6).contains(&rpf), "peak factor {rpf}");
    }
}
