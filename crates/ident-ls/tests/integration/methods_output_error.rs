//! Output error on synthetic data from a known linear model with white output noise: the
//! estimates recover the model and the Cramer-Rao bounds cover the truth (Monte Carlo).

use ident_ls::{
    output_error, EstimationSpec, InitialState, Manoeuvre, OutputErrorOptions, OutputKind, Signal,
};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;

/// (name, true value): alphadot = q + Z_alpha a + Z_q q + Z_de de + Z_0, qdot = ...
const TRUTH: [(&str, f64); 8] = [
    ("Z_alpha", -0.8),
    ("Z_q", 0.05),
    ("Z_de", -0.1),
    ("Z_0", -0.002),
    ("M_alpha", -4.0),
    ("M_q", -1.5),
    ("M_de", -6.0),
    ("M_0", 0.05),
];

fn spec() -> EstimationSpec {
    EstimationSpec::short_period(OutputKind::Alphadot)
}

fn elevator(t: f64) -> f64 {
    let u = 0.5;
    let a = 0.02;
    let s = if t < 1.0 {
        0.0
    } else if t < 1.0 + 3.0 * u {
        a
    } else if t < 1.0 + 5.0 * u {
        -a
    } else if t < 1.0 + 6.0 * u {
        a
    } else if t < 1.0 + 7.0 * u {
        -a
    } else if t < 9.0 {
        0.0
    } else {
        0.01 * (2.5 * (t - 9.0)).sin()
    };
    0.01 + s
}

/// The model simulated by RK4 (input u_k, mid-step average, u_k+1), plus white noise on the
/// outputs alpha and q. The initial state is off trim.
fn record(seed: u64, sa: f64, sq: f64) -> Manoeuvre {
    let th: BTreeMap<&str, f64> = TRUTH.into_iter().collect();
    let f = |x: [f64; 2], de: f64| {
        [
            x[1] + th["Z_alpha"] * x[0] + th["Z_q"] * x[1] + th["Z_de"] * de + th["Z_0"],
            th["M_alpha"] * x[0] + th["M_q"] * x[1] + th["M_de"] * de + th["M_0"],
        ]
    };
    let dt = 0.02;
    let n = 1000;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut x = [0.01, 0.0];
    let mut s: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    for i in 0..n {
        let t = i as f64 * dt;
        s.entry(Signal::Alpha)
            .or_default()
            .push(x[0] + sa * rng.sample::<f64, _>(StandardNormal));
        s.entry(Signal::Q)
            .or_default()
            .push(x[1] + sq * rng.sample::<f64, _>(StandardNormal));
        s.entry(Signal::Elevator).or_default().push(elevator(t));
        let (u0, u1) = (elevator(t), elevator(t + dt));
        let um = 0.5 * (u0 + u1);
        let k1 = f(x, u0);
        let k2 = f([x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]], um);
        let k3 = f([x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]], um);
        let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1]], u1);
        for r in 0..2 {
            x[r] += dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
        }
    }
    Manoeuvre::new(
        format!("synthetic{seed}"),
        (0..n).map(|i| i as f64 * dt).collect(),
        s,
    )
    .unwrap()
}

#[test]
fn noise_free_record_is_recovered_to_rounding() {
    let m = record(0, 0.0, 0.0);
    let fit = output_error(&[m], &spec(), &OutputErrorOptions::default());
    // A noise-free record has R = 0: the ML cost is degenerate; with a tiny noise it works.
    assert!(fit.is_err() || fit.unwrap().converged);
    let m = record(0, 1e-9, 1e-9);
    let fit = output_error(&[m], &spec(), &OutputErrorOptions::default()).unwrap();
    for (name, truth) in TRUTH {
        let v = fit.estimates.get(name).unwrap().estimate;
        assert!(
            (v - truth).abs() < 1e-5 * truth.abs().max(0.01),
            "{name}: {v} vs {truth}"
        );
    }
}

#[test]
fn cramer_rao_bounds_cover_the_truth() {
    let runs = 30;
    let opts = OutputErrorOptions {
        initial_state: InitialState::Estimated,
        ..Default::default()
    };
    let mut cover = [0usize; 8];
    let mut mean_err = [0.0; 8];
    let mut mean_se = [0.0; 8];
    for seed in 0..runs {
        let m = record(1000 + seed, 0.002, 0.004);
        let fit = output_error(&[m], &spec(), &opts).unwrap();
        assert!(fit.converged);
        for (k, (name, truth)) in TRUTH.iter().enumerate() {
            let p = fit.estimates.get(name).unwrap();
            if (p.estimate - truth).abs() <= 1.96 * p.std_error {
                cover[k] += 1;
            }
            mean_err[k] += (p.estimate - truth) / runs as f64;
            mean_se[k] += p.std_error / runs as f64;
        }
    }
    let total: usize = cover.iter().sum();
    for (k, (name, _)) in TRUTH.iter().enumerate() {
        eprintln!(
            "{name:8} 95 % coverage {}/{runs}, mean error {:+.2e}, mean CR bound {:.2e}",
            cover[k], mean_err[k], mean_se[k]
        );
        assert!(cover[k] >= 24, "{name}: coverage {}/{runs}", cover[k]);
        // Unbiased: the mean error is within 4 standard errors of the mean.
        assert!(
            mean_err[k].abs() < 4.0 * mean_se[k] / (runs as f64).sqrt(),
            "{name}: mean error {}",
            mean_err[k]
        );
    }
    eprintln!(
        "overall coverage {total}/{} = {:.1} %",
        8 * runs,
        100.0 * total as f64 / (8 * runs) as f64
    );
    assert!(total as f64 >= 0.88 * (8 * runs) as f64);
}

#[test]
fn output_error_rejects_non_state_outputs() {
    let m = record(1, 0.002, 0.004);
    let mut s = spec();
    s.equations[0].output = OutputKind::AzOverV0;
    let e = output_error(std::slice::from_ref(&m), &s, &OutputErrorOptions::default()).unwrap_err();
    assert!(e.to_string().contains("state derivatives"), "{e}");
    let mut s = spec();
    s.equations[1].output = OutputKind::Alphadot;
    assert!(output_error(&[m], &s, &OutputErrorOptions::default()).is_err());
}

#[test]
fn accelerometer_equations_are_restated_in_state_form() {
    use ident_ls::output_error::state_form;
    use ident_ls::{EquationSpec, Regressor};
    let spec = EstimationSpec {
        equations: vec![
            EquationSpec {
                name: "X".into(),
                output: OutputKind::Axk,
                regressors: vec![Regressor::Airspeed, Regressor::Alpha, Regressor::Bias],
            },
            EquationSpec {
                name: "Z".into(),
                output: OutputKind::AzOverV0,
                regressors: vec![Regressor::Alpha, Regressor::Bias],
            },
            EquationSpec {
                name: "M".into(),
                output: OutputKind::Qdot,
                regressors: vec![Regressor::Alpha, Regressor::Bias],
            },
        ],
        ..EstimationSpec::short_period(OutputKind::Alphadot)
    };
    let (s, notes) = state_form(&spec);
    assert_eq!(s.equations[0].output, OutputKind::Vdot);
    assert_eq!(
        s.equations[0].regressors,
        vec![
            Regressor::Airspeed,
            Regressor::Alpha,
            Regressor::Theta,
            Regressor::Bias
        ]
    );
    assert_eq!(s.equations[1].output, OutputKind::Alphadot);
    assert_eq!(s.equations[2], spec.equations[2]);
    assert_eq!(notes.len(), 2);
}
