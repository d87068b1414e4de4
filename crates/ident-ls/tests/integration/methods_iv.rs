//! Instrumental variables on closed-loop data: the elevator feeds back noisy alpha and q, so
//! equation-error least squares is biased; IV with the loaded excitation is not.

use ident_ls::iv::{estimate_iv, IvOptions};
use ident_ls::{estimate, EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;

const TRUE_M: [(&str, f64); 3] = [("M_alpha", -4.0), ("M_q", -1.5), ("M_de", -6.0)];

/// Short period `alphadot = q - 0.8 alpha - 0.1 de`, `qdot = -4 alpha - 1.5 q - 6 de`, under
/// the feedback `de = loaded + 0.6 alpha_m + 0.8 q_m` of the measured (noisy) alpha and q.
/// Records: alpha_m, q_m, de, qdot_m (true + white noise). Returns the manoeuvre and loaded.
fn closed_loop(seed: u64) -> (Manoeuvre, Vec<f64>) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let dt = 0.02;
    let n = 2000;
    let (sa, sq, sqd) = (0.003, 0.004, 0.01);
    let loaded: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            let u = 0.6;
            let ph = t % 12.0;
            let a = 0.03;
            if ph < 1.0 {
                0.0
            } else if ph < 1.0 + 3.0 * u {
                a
            } else if ph < 1.0 + 5.0 * u {
                -a
            } else if ph < 1.0 + 6.0 * u {
                a
            } else if ph < 1.0 + 7.0 * u {
                -a
            } else {
                0.0
            }
        })
        .collect();
    let mut x = [0.0f64, 0.0f64];
    let mut s: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    for i in 0..n {
        let am = x[0] + sa * rng.sample::<f64, _>(StandardNormal);
        let qm = x[1] + sq * rng.sample::<f64, _>(StandardNormal);
        let de = loaded[i] + 0.6 * am + 0.8 * qm;
        let f = |x: [f64; 2]| {
            [
                x[1] - 0.8 * x[0] - 0.1 * de,
                -4.0 * x[0] - 1.5 * x[1] - 6.0 * de,
            ]
        };
        let qd = f(x)[1];
        s.entry(Signal::Alpha).or_default().push(am);
        s.entry(Signal::Q).or_default().push(qm);
        s.entry(Signal::Elevator).or_default().push(de);
        s.entry(Signal::Qdot)
            .or_default()
            .push(qd + sqd * rng.sample::<f64, _>(StandardNormal));
        // RK4 with de held over the sample (the control law's zero-order hold).
        let k1 = f(x);
        let k2 = f([x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]]);
        let k3 = f([x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]]);
        let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1]]);
        for r in 0..2 {
            x[r] += dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
        }
    }
    let t = (0..n).map(|i| i as f64 * dt).collect();
    (Manoeuvre::new(format!("cl{seed}"), t, s).unwrap(), loaded)
}

fn spec() -> EstimationSpec {
    EstimationSpec {
        equations: vec![EquationSpec {
            name: "M".into(),
            output: OutputKind::Qdot,
            regressors: vec![
                Regressor::Alpha,
                Regressor::Q,
                Regressor::Elevator,
                Regressor::Bias,
            ],
        }],
        airspeed_ref_mps: None,
        aircraft: None,
        differentiation: Default::default(),
        ..Default::default()
    }
}

#[test]
fn iv_removes_closed_loop_bias_of_least_squares() {
    let runs = 12;
    let mut err_ls = [0.0; 3];
    let mut err_iv = [0.0; 3];
    let mut cover = [0usize; 3];
    for seed in 0..runs {
        let (m, loaded) = closed_loop(100 + seed);
        let ls = estimate(std::slice::from_ref(&m), &spec()).unwrap();
        let iv = estimate_iv(&[with_loaded(&m, &loaded)], &spec(), &IvOptions::default()).unwrap();
        for (k, (name, truth)) in TRUE_M.iter().enumerate() {
            let a = ls.get(name).unwrap();
            let b = iv.get(name).unwrap();
            err_ls[k] += (a.estimate / truth - 1.0) / runs as f64;
            err_iv[k] += (b.estimate / truth - 1.0) / runs as f64;
            if (b.estimate - truth).abs() <= 1.96 * b.std_error_colored {
                cover[k] += 1;
            }
        }
    }
    for (k, (name, _)) in TRUE_M.iter().enumerate() {
        eprintln!(
            "{name}: mean relative error LS {:+.4}, IV {:+.4}; IV 95 % coverage {}/{runs}",
            err_ls[k], err_iv[k], cover[k]
        );
    }
    // LS is visibly biased on at least one parameter, and IV's bias is a fraction of it.
    let worst = (0..3)
        .max_by(|&a, &b| err_ls[a].abs().total_cmp(&err_ls[b].abs()))
        .unwrap();
    assert!(err_ls[worst].abs() > 0.02, "{err_ls:?}");
    for k in 0..3 {
        assert!(
            err_iv[k].abs() < 0.3 * err_ls[worst].abs() && err_iv[k].abs() < 0.02,
            "{}: IV {} vs LS {}",
            TRUE_M[k].0,
            err_iv[k],
            err_ls[k]
        );
    }
}

/// The manoeuvre with its loaded excitation as the signal [`Signal::Loaded`].
fn with_loaded(m: &Manoeuvre, loaded: &[f64]) -> Manoeuvre {
    let mut m = m.clone();
    m.signals.insert(Signal::Loaded, loaded.to_vec());
    m
}

#[test]
fn iv_errors() {
    let (m, loaded) = closed_loop(1);
    let short = &loaded[..10];
    assert!(
        estimate_iv(&[with_loaded(&m, short)], &spec(), &IvOptions::default())
            .unwrap_err()
            .to_string()
            .contains("loaded")
    );
    let flat = vec![0.0; m.len()];
    assert!(
        estimate_iv(&[with_loaded(&m, &flat)], &spec(), &IvOptions::default())
            .unwrap_err()
            .to_string()
            .contains("constant")
    );
    assert!(estimate_iv(std::slice::from_ref(&m), &spec(), &IvOptions::default()).is_err());
}

#[test]
fn iv_instrument_is_the_signal_named_in_the_options() {
    let (m, loaded) = closed_loop(3);
    let by_default =
        estimate_iv(&[with_loaded(&m, &loaded)], &spec(), &IvOptions::default()).unwrap();
    // The same series under another signal name, chosen in the options: the same estimates.
    let mut other = m.clone();
    other.signals.insert(Signal::Theta, loaded.clone());
    let opts = IvOptions {
        instruments: vec!["theta".into()],
        ..IvOptions::default()
    };
    let named = estimate_iv(&[other], &spec(), &opts).unwrap();
    assert_eq!(by_default.parameters, named.parameters);
    // A manoeuvre without the instrument signal is an error naming it.
    let err = estimate_iv(std::slice::from_ref(&m), &spec(), &opts).unwrap_err();
    assert!(
        err.to_string().contains("loaded") || err.to_string().contains("theta"),
        "{err}"
    );
}
