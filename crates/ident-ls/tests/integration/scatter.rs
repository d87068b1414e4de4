//! The predicted scatter of equation-error estimates (`ident_ls::scatter::predict`) against a
//! Monte Carlo over noise seeds on the same record.

use ident_ls::scatter::predict;
use ident_ls::{estimate, EstimationSpec, Manoeuvre, OutputKind, Signal};
use rand::rngs::Xoshiro256PlusPlus;
use rand::RngExt;
use rand::SeedableRng;
use rand_distr::StandardNormal;
use std::collections::BTreeMap;

const DT: f64 = 0.02;
const N: usize = 1500;

/// A short-period-like linear airplane (alpha, q) driven by a sweep on the elevator, with
/// a quadratic pitching moment in alpha when `nonlinear`; `a_z / V0` follows the Z equation.
fn record(nonlinear: bool) -> Manoeuvre {
    let (za, zq, zde) = (-0.8, 0.02, -0.1);
    let (ma, mq, mde, maa) = (-2.0, -1.1, -3.0, if nonlinear { -40.0 } else { 0.0 });
    let v0 = 70.0;
    let (mut a, mut q) = (0.0f64, 0.0f64);
    let mut s: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    let t: Vec<f64> = (0..N).map(|i| i as f64 * DT).collect();
    let de: Vec<f64> = t
        .iter()
        .map(|t| {
            let w = 4.0 - 3.7 * t / (N as f64 * DT);
            0.02 * (w * t).sin()
        })
        .collect();
    let f = |a: f64, q: f64, d: f64| {
        (
            za * a + (1.0 + zq) * q + zde * d,
            ma * a + maa * a * a + mq * q + mde * d,
        )
    };
    let (mut av, mut qv, mut az) = (Vec::new(), Vec::new(), Vec::new());
    for &d in &de {
        av.push(a);
        qv.push(q);
        az.push(v0 * (za * a + zq * q + zde * d));
        // RK4 with the elevator held.
        let (k1a, k1q) = f(a, q, d);
        let (k2a, k2q) = f(a + 0.5 * DT * k1a, q + 0.5 * DT * k1q, d);
        let (k3a, k3q) = f(a + 0.5 * DT * k2a, q + 0.5 * DT * k2q, d);
        let (k4a, k4q) = f(a + DT * k3a, q + DT * k3q, d);
        a += DT / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a);
        q += DT / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    }
    s.insert(Signal::Alpha, av);
    s.insert(Signal::Q, qv);
    s.insert(Signal::Elevator, de);
    s.insert(Signal::Az, az);
    s.insert(Signal::Airspeed, vec![v0; N]);
    Manoeuvre::new("synthetic", t, s).unwrap()
}

fn spec() -> EstimationSpec {
    EstimationSpec {
        airspeed_ref_mps: Some(70.0),
        ..EstimationSpec::short_period(OutputKind::AzOverV0)
    }
}

const NOISE: [(Signal, f64); 4] = [
    (Signal::Alpha, 0.05 * std::f64::consts::PI / 180.0),
    (Signal::Q, 0.05 * std::f64::consts::PI / 180.0),
    (Signal::Az, 0.05),
    (Signal::Elevator, 0.02 * std::f64::consts::PI / 180.0),
];

/// The standard deviation of every estimate over `runs` noise seeds.
fn monte_carlo(m: &Manoeuvre, spec: &EstimationSpec, runs: usize) -> BTreeMap<String, f64> {
    monte_carlo_with(m, spec, runs, &NOISE)
        .into_iter()
        .map(|(k, (_, sd))| (k, sd))
        .collect()
}

/// The mean and standard deviation of every estimate over `runs` noise seeds.
fn monte_carlo_with(
    m: &Manoeuvre,
    spec: &EstimationSpec,
    runs: usize,
    noise: &[(Signal, f64)],
) -> BTreeMap<String, (f64, f64)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    let mut samples: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for _ in 0..runs {
        let mut noisy = m.clone();
        for &(s, sigma) in noise {
            for v in noisy.signals.get_mut(&s).unwrap() {
                *v += sigma * rng.sample::<f64, _>(StandardNormal);
            }
        }
        for p in estimate(&[noisy], spec).unwrap().parameters {
            samples.entry(p.name.clone()).or_default().push(p.estimate);
        }
    }
    samples
        .into_iter()
        .map(|(k, v)| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            (k, (mean, var.sqrt()))
        })
        .collect()
}

fn noise() -> Vec<(String, f64)> {
    NOISE
        .iter()
        .map(|(s, v)| (s.name().to_string(), *v))
        .collect()
}

fn check_against_monte_carlo(nonlinear: bool) {
    let m = record(nonlinear);
    let spec = spec();
    let predicted = predict(std::slice::from_ref(&m), &spec, &noise()).unwrap();
    let mc = monte_carlo(&m, &spec, 300);
    for eq in &predicted {
        for (name, sd) in eq.names.iter().zip(&eq.std_error) {
            let ratio = sd / mc[name];
            eprintln!(
                "nonlinear {nonlinear}: {name} predicted {sd:.4e} Monte Carlo {:.4e} ratio {ratio:.3}",
                mc[name]
            );
            // 300 runs: the Monte Carlo standard deviation is within about 4 % (one sigma).
            assert!(
                (0.85..=1.15).contains(&ratio),
                "{name}: predicted {sd:e}, Monte Carlo {:e}",
                mc[name]
            );
        }
    }
}

#[test]
fn predicted_scatter_matches_the_monte_carlo_over_noise_seeds() {
    check_against_monte_carlo(false);
}

#[test]
fn predicted_scatter_matches_the_monte_carlo_when_the_model_misses_a_nonlinear_term() {
    check_against_monte_carlo(true);
}

#[test]
fn the_noise_free_estimates_are_those_of_estimate_and_the_shares_sum_to_one() {
    let m = record(false);
    let spec = spec();
    let predicted = predict(std::slice::from_ref(&m), &spec, &noise()).unwrap();
    let est = estimate(std::slice::from_ref(&m), &spec).unwrap();
    for eq in &predicted {
        for (i, name) in eq.names.iter().enumerate() {
            let e = est.get(name).unwrap().estimate;
            assert!(
                (eq.noise_free[i] - e).abs() <= 1e-9 * e.abs().max(1e-6),
                "{name}"
            );
            let total: f64 = eq.variance_share[i].iter().map(|(_, f)| f).sum();
            assert!((total - 1.0).abs() < 1e-12, "{name}: shares sum to {total}");
        }
    }
    // q's noise reaches M through the differentiated qdot: it dominates M_q's variance.
    let m_eq = predicted.iter().find(|e| e.equation == "M").unwrap();
    let i = m_eq.names.iter().position(|n| n == "M_q").unwrap();
    let q_share = m_eq.variance_share[i]
        .iter()
        .find(|(n, _)| n == "q")
        .map(|(_, f)| *f)
        .unwrap();
    assert!(q_share > 0.5, "q's share of M_q's variance: {q_share}");
}

#[test]
fn a_noise_that_is_not_a_number_is_an_input_error_naming_the_channel() {
    let m = record(false);
    let err = predict(&[m], &spec(), &[("alpha".to_string(), f64::NAN)]).unwrap_err();
    assert!(err.to_string().contains("`alpha`"), "{err}");
}

#[test]
fn a_noise_on_an_unknown_channel_is_an_input_error_naming_it_and_a_known_absent_one_is_skipped() {
    let m = record(false);
    let typo = vec![("alhpa".to_string(), 0.01)];
    let e = predict(std::slice::from_ref(&m), &spec(), &typo)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`alhpa`") && e.contains("alpha"), "{e}");
    // theta is a known signal this record lacks: no error, the same prediction as without it
    let mut with_theta = noise();
    with_theta.push(("theta".to_string(), 0.5));
    assert!(m.column("theta").is_none());
    let a = predict(std::slice::from_ref(&m), &spec(), &noise()).unwrap();
    let b = predict(&[m], &spec(), &with_theta).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.std_error, y.std_error);
    }
}

#[test]
fn predicted_bias_from_a_noisy_regressor_matches_the_monte_carlo_mean_shift() {
    // Alpha measured with 0.1 deg of noise: errors in variables pull Z_alpha towards zero by
    // a few per cent (the formula is the leading term in the noise-to-signal variance ratio,
    // so a larger noise would need the higher terms too).
    let m = record(false);
    let spec = spec();
    let noise = [(Signal::Alpha, 0.1f64.to_radians()), (Signal::Az, 0.05)];
    let named: Vec<(String, f64)> = noise
        .iter()
        .map(|(s, v)| (s.name().to_string(), *v))
        .collect();
    let predicted = predict(std::slice::from_ref(&m), &spec, &named).unwrap();
    let runs = 400;
    let mc = monte_carlo_with(&m, &spec, runs, &noise);
    let mut clear = 0;
    for eq in &predicted {
        for (i, name) in eq.names.iter().enumerate() {
            let (mean, sd) = mc[name];
            let shift = mean - eq.noise_free[i];
            let bias = eq.bias[i];
            let se_mean = sd / (runs as f64).sqrt();
            eprintln!("{name}: predicted bias {bias:.3e}, Monte Carlo shift {shift:.3e} (+- {se_mean:.1e})");
            assert!(
                (shift - bias).abs() <= 4.0 * se_mean + 0.15 * bias.abs(),
                "{name}: predicted bias {bias:e}, Monte Carlo shift {shift:e} +- {se_mean:e}"
            );
            if bias.abs() > 8.0 * se_mean {
                clear += 1;
            }
        }
    }
    assert!(
        clear >= 2,
        "the test needs biases well above the Monte Carlo's resolution"
    );
}
