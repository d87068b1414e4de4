//! Filter error (process noise, turbulence) on a simulated short period: better than output
//! error in turbulence, the same without it, and its refusals.

use ident_ls::output_error::filter_error::{filter_error, FilterErrorOptions};
use ident_ls::{output_error, EstimationSpec, Manoeuvre, OutputKind, Signal};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;

/// (name, true value): alphadot = q + Z_alpha a + Z_q q + Z_de de + Z_0, qdot = ...
const TRUTH: [(&str, f64); 8] = [
    ("Z_alpha", -0.8),
    ("Z_q", 0.0),
    ("Z_de", -0.1),
    ("Z_0", 0.0),
    ("M_alpha", -4.0),
    ("M_q", -1.5),
    ("M_de", -6.0),
    ("M_0", 0.0),
];

/// The derivatives compared between the methods (the non-zero ones).
const DERIVATIVES: [&str; 5] = ["Z_alpha", "Z_de", "M_alpha", "M_q", "M_de"];

/// The seeds, chosen up front.
const SEEDS: [u64; 3] = [11, 23, 37];

fn spec() -> EstimationSpec {
    EstimationSpec::short_period(OutputKind::Alphadot)
}

/// A 3-2-1-1 multistep and a later sine sweep piece on a trim elevator.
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

/// The short period simulated by RK4 (input u_k, mid-step average, u_k+1) with white
/// turbulence `(gw_alpha, gw_q)` (standard deviations of the derivative disturbance, held
/// over each step) and white measurement noise `(sa, sq)`.
fn record(seed: u64, gw: [f64; 2], sa: f64, sq: f64) -> Manoeuvre {
    let th: BTreeMap<&str, f64> = TRUTH.into_iter().collect();
    let f = |x: [f64; 2], de: f64, w: [f64; 2]| {
        [
            x[1] + th["Z_alpha"] * x[0] + th["Z_q"] * x[1] + th["Z_de"] * de + th["Z_0"] + w[0],
            th["M_alpha"] * x[0] + th["M_q"] * x[1] + th["M_de"] * de + th["M_0"] + w[1],
        ]
    };
    let dt = 0.02;
    let n = 1000;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut x = [-0.8 * 0.01 / 4.0, 0.0];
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
        let w = [
            gw[0] * rng.sample::<f64, _>(StandardNormal),
            gw[1] * rng.sample::<f64, _>(StandardNormal),
        ];
        let (u0, u1) = (elevator(t), elevator(t + dt));
        let um = 0.5 * (u0 + u1);
        let k1 = f(x, u0, w);
        let k2 = f([x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]], um, w);
        let k3 = f([x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]], um, w);
        let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1]], u1, w);
        for r in 0..2 {
            x[r] += dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
        }
    }
    let t = (0..n).map(|i| i as f64 * dt).collect();
    Manoeuvre::new(format!("sp{seed}"), t, s).unwrap()
}

fn truth(name: &str) -> f64 {
    TRUTH.iter().find(|(n, _)| *n == name).unwrap().1
}

/// Sum over [`DERIVATIVES`] of the squared relative errors.
fn relative_error(est: &ident_ls::Estimates) -> f64 {
    DERIVATIVES
        .iter()
        .map(|n| ((est.get(n).unwrap().estimate - truth(n)) / truth(n)).powi(2))
        .sum()
}

#[test]
fn filter_error_beats_output_error_in_turbulence_and_covers_the_truth() {
    let mut fe_sum = 0.0;
    let mut oe_sum = 0.0;
    for seed in SEEDS {
        let m = record(seed, [0.02, 0.3], 5e-4, 1e-3);
        let oe = output_error(std::slice::from_ref(&m), &spec(), &Default::default()).unwrap();
        let fe = filter_error(&[m], &spec(), &FilterErrorOptions::default()).unwrap();
        let (e_oe, e_fe) = (relative_error(&oe.estimates), relative_error(&fe.estimates));
        println!(
            "seed {seed}: sum of squared relative errors filter error {e_fe:.3e}, output error {e_oe:.3e}; F {:?}, R {:?}, iterations {}, converged {}",
            fe.process_noise, fe.measurement_noise, fe.iterations, fe.converged
        );
        for p in &fe.estimates.parameters {
            let z = (p.estimate - truth(&p.name)) / p.std_error;
            println!(
                "  {:8} fe {:+.4} +- {:.4} (z {z:+.2})   oe {:+.4} +- {:.4}",
                p.name,
                p.estimate,
                p.std_error,
                oe.estimates.get(&p.name).unwrap().estimate,
                oe.estimates.get(&p.name).unwrap().std_error
            );
            assert_eq!(p.std_error, p.std_error_colored);
            assert!(
                z.abs() < 4.0,
                "seed {seed}: {} = {} is {z:.2} standard errors ({}) from {}",
                p.name,
                p.estimate,
                p.std_error,
                truth(&p.name)
            );
        }
        println!("  warnings {:?}", fe.estimates.warnings);
        assert!(fe.converged, "seed {seed}: not converged");
        // The process noise per sample: the derivative disturbance times dt.
        for (i, f_true) in [0.02 * 0.02, 0.3 * 0.02].into_iter().enumerate() {
            let f = fe.process_noise[i];
            assert!(
                (f / f_true - 1.0).abs() < 0.2,
                "seed {seed}: F[{i}] = {f}, true {f_true}"
            );
        }
        fe_sum += e_fe;
        oe_sum += e_oe;
    }
    println!(
        "mean: filter error {:.3e}, output error {:.3e}",
        fe_sum / 3.0,
        oe_sum / 3.0
    );
    assert!(fe_sum < oe_sum);
}

#[test]
fn filter_error_without_process_noise_agrees_with_output_error() {
    let m = record(5, [0.0, 0.0], 5e-4, 1e-3);
    let oe = output_error(std::slice::from_ref(&m), &spec(), &Default::default()).unwrap();
    let fe = filter_error(&[m], &spec(), &FilterErrorOptions::default()).unwrap();
    println!(
        "F {:?} +- {:?}, R {:?}, iterations {}, converged {}, warnings {:?}",
        fe.process_noise,
        fe.process_noise_std_errors,
        fe.measurement_noise,
        fe.iterations,
        fe.converged,
        fe.estimates.warnings
    );
    for p in &fe.estimates.parameters {
        let o = oe.estimates.get(&p.name).unwrap();
        let z = (p.estimate - o.estimate) / p.std_error;
        println!(
            "  {:8} fe {:+.5} +- {:.5}   oe {:+.5} +- {:.5} (z {z:+.2})",
            p.name, p.estimate, p.std_error, o.estimate, o.std_error
        );
        assert!(
            z.abs() < 2.0,
            "{}: filter error {} and output error {} differ by {z:.2} standard errors",
            p.name,
            p.estimate,
            o.estimate
        );
    }
    // F near zero: the state disturbance per sample well below the sensor noise, and the
    // measurement noise recovered.
    for (i, (f, s)) in fe.process_noise.iter().zip([5e-4, 1e-3]).enumerate() {
        assert!(*f < 0.1 * s, "state {i}: F = {f} with sensor noise {s}");
        let r = fe.measurement_noise[i].sqrt();
        assert!(
            (r / s - 1.0).abs() < 0.1,
            "state {i}: sqrt(R) = {r}, true {s}"
        );
    }
}

#[test]
fn filter_error_refuses_what_output_error_refuses_and_fixed_parameters() {
    let m = record(1, [0.02, 0.3], 5e-4, 1e-3);
    let mut not_a_state = spec();
    not_a_state.equations[0].output = OutputKind::AzOverV0;
    let err = filter_error(
        std::slice::from_ref(&m),
        &not_a_state,
        &FilterErrorOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("state derivatives"), "{err}");
    let mut fixed = spec();
    fixed.parameters.fixed.insert("Z_q".into(), 0.0);
    let err = filter_error(
        std::slice::from_ref(&m),
        &fixed,
        &FilterErrorOptions::default(),
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("filter error holds no parameter fixed")
            && err.to_string().contains("Z_q"),
        "{err}"
    );
    let bad = FilterErrorOptions {
        process_noise_start: Some(vec![0.1]),
        ..Default::default()
    };
    let err = filter_error(&[m], &spec(), &bad).unwrap_err();
    assert!(err.to_string().contains("process_noise_start"), "{err}");
}
