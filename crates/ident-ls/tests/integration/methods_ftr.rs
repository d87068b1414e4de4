//! Fourier-transform regression: exact on periodic noise-free records at harmonic
//! frequencies; close on a simulated, non-periodic record with the default grid.

use ident_ls::ftr::{estimate_ftr, ftr_frequencies, FtrOptions};
use ident_ls::{EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
use std::collections::BTreeMap;
use std::f64::consts::PI;

const T: f64 = 10.0;
const N: usize = 500;

/// sum a sin(2 pi m t / T + phi) and its derivative.
fn trig(t: f64, terms: &[(f64, f64, f64)]) -> (f64, f64) {
    let mut v = 0.0;
    let mut d = 0.0;
    for &(a, m, ph) in terms {
        let w = 2.0 * PI * m / T;
        v += a * (w * t + ph).sin();
        d += a * w * (w * t + ph).cos();
    }
    (v, d)
}

fn spec(name: &str, output: OutputKind) -> EstimationSpec {
    EstimationSpec {
        equations: vec![EquationSpec {
            name: name.into(),
            output,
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

/// A periodic record over one whole period (N + 1 samples, the last equal to the first)
/// whose elevator makes `output = k_a alpha + k_q q + k_de de + k_0` hold exactly.
fn periodic(output: OutputKind, k: [f64; 4]) -> Manoeuvre {
    let dt = T / N as f64;
    let at = [(0.010, 1.0, 0.3), (0.006, 3.0, 1.1), (0.003, 7.0, 2.0)];
    let qt = [(0.020, 2.0, 0.7), (0.008, 5.0, 0.1), (0.004, 11.0, 1.4)];
    let mut s: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    let mut t = Vec::new();
    for i in 0..=N {
        let ti = i as f64 * dt;
        let (a, ad) = trig(ti, &at);
        let (q, qd) = trig(ti, &qt);
        let a = a + 0.04;
        let z = match output {
            OutputKind::Qdot => qd,
            _ => ad - q,
        };
        let de = (z - k[0] * a - k[1] * q - k[3]) / k[2];
        t.push(ti);
        s.entry(Signal::Alpha).or_default().push(a);
        s.entry(Signal::Q).or_default().push(q);
        s.entry(Signal::Elevator).or_default().push(de);
    }
    Manoeuvre::new("periodic", t, s).unwrap()
}

#[test]
fn ftr_exact_on_periodic_noise_free_records() {
    let harmonics: Vec<f64> = (1..=25).map(|m| m as f64 / T).collect();
    let opts = FtrOptions {
        frequencies_hz: Some(harmonics),
        ..Default::default()
    };
    for (name, output, k) in [
        ("M", OutputKind::Qdot, [-4.0, -1.5, -6.0, 0.1]),
        ("Z", OutputKind::Alphadot, [-0.8, 0.05, -0.1, 0.01]),
    ] {
        let m = periodic(output.clone(), k);
        let est = estimate_ftr(&[m], &spec(name, output), &opts).unwrap();
        for (suffix, truth) in ["alpha", "q", "de", "0"].iter().zip(k) {
            let p = est.get(&format!("{name}_{suffix}")).unwrap();
            eprintln!(
                "{} {:.10} (true {truth}) +- {:e}",
                p.name, p.estimate, p.std_error
            );
            assert!(
                (p.estimate - truth).abs() < 1e-6 * truth.abs().max(1.0),
                "{}: {} vs {truth}",
                p.name,
                p.estimate
            );
        }
    }
}

/// Reference: RK4 simulation (20 sub-steps per sample) of qdot = M_a alpha + M_q q + M_de de,
/// alphadot = q + Z_a alpha + Z_de de, with a sampled 3-2-1-1 elevator interpolated linearly
/// between samples (a continuous input, as an actuator's).
fn simulated() -> (Manoeuvre, [f64; 4]) {
    let dt = 0.01;
    let n = 2001;
    let (za, zde) = (-0.8, -0.1);
    let (ma, mq, mde) = (-4.0, -1.5, -6.0);
    let de_step = |t: f64| -> f64 {
        let u = 0.5;
        let a = 0.02;
        let base = -0.03;
        base + if t < 1.0 {
            0.0
        } else if t < 1.0 + 3.0 * u {
            a
        } else if t < 1.0 + 5.0 * u {
            -a
        } else if t < 1.0 + 6.0 * u {
            a
        } else if t < 1.0 + 7.0 * u {
            -a
        } else {
            0.0
        }
    };
    let de_of = |t: f64| -> f64 {
        let k = (t / dt).floor();
        let frac = t / dt - k;
        (1.0 - frac) * de_step(k * dt) + frac * de_step((k + 1.0) * dt)
    };
    let f = |x: [f64; 2], de: f64| -> [f64; 2] {
        [
            x[1] + za * x[0] + zde * de,
            ma * x[0] + mq * x[1] + mde * de,
        ]
    };
    // Start at trim for de = -0.03.
    let de0 = de_of(0.0);
    let det = za * mq - ma;
    let a0 = (-(zde * de0) * mq + mde * de0) / det;
    let q0 = -(za * a0 + zde * de0);
    let mut x = [a0, q0];
    let mut s: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    let mut t = Vec::new();
    for i in 0..n {
        let ti = i as f64 * dt;
        t.push(ti);
        s.entry(Signal::Alpha).or_default().push(x[0]);
        s.entry(Signal::Q).or_default().push(x[1]);
        s.entry(Signal::Elevator).or_default().push(de_of(ti));
        // Sub-stepped RK4 with the true (discontinuous) input: a continuous-time reference.
        let sub = 20;
        let h = dt / sub as f64;
        for j in 0..sub {
            let tt = ti + j as f64 * h;
            let k1 = f(x, de_of(tt));
            let k2 = f(
                [x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]],
                de_of(tt + 0.5 * h),
            );
            let k3 = f(
                [x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]],
                de_of(tt + 0.5 * h),
            );
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]], de_of(tt + h));
            for r in 0..2 {
                x[r] += h / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
            }
        }
    }
    (Manoeuvre::new("sim", t, s).unwrap(), [ma, mq, mde, 0.0])
}

#[test]
fn ftr_default_grid_on_non_periodic_record() {
    let (m, k) = simulated();
    let freqs = ftr_frequencies(std::slice::from_ref(&m), &FtrOptions::default()).unwrap();
    eprintln!("band {:.3} .. {:.3} Hz", freqs[0], freqs[freqs.len() - 1]);
    assert!(freqs[0] >= 0.1 && freqs[freqs.len() - 1] < 10.0);
    let est = estimate_ftr(&[m], &spec("M", OutputKind::Qdot), &FtrOptions::default()).unwrap();
    for (suffix, truth) in ["alpha", "q", "de"].iter().zip(k) {
        let p = est.get(&format!("M_{suffix}")).unwrap();
        eprintln!("{} {:.6} (true {truth})", p.name, p.estimate);
        assert!(
            (p.estimate / truth - 1.0).abs() < 1e-3,
            "{}: {}",
            p.name,
            p.estimate
        );
    }
    // The bias is the trim balance: near zero for this model.
    assert!(est.get("M_0").unwrap().estimate.abs() < 1e-3);
}

#[test]
fn ftr_errors() {
    let (m, _) = simulated();
    let bad = FtrOptions {
        frequencies_hz: Some(vec![60.0]),
        ..Default::default()
    };
    let e = estimate_ftr(std::slice::from_ref(&m), &spec("M", OutputKind::Qdot), &bad).unwrap_err();
    assert!(e.to_string().contains("Nyquist"), "{e}");
    let mut only_bias = spec("M", OutputKind::Qdot);
    only_bias.equations[0].regressors = vec![Regressor::Bias];
    assert!(estimate_ftr(&[m], &only_bias, &FtrOptions::default()).is_err());
}
