//! Data and result quality checks on planted faults: a dropout, a spike, a time column in
//! milliseconds are warned of; clean noisy and smooth records are not.

use ident_ls::quality::{outliers, record_warnings};
use ident_ls::{Manoeuvre, Signal};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use std::collections::BTreeMap;

fn record(dt: f64, q: Vec<f64>) -> Manoeuvre {
    let t = (0..q.len()).map(|i| i as f64 * dt).collect();
    Manoeuvre::new("rec", t, BTreeMap::from([(Signal::Q, q)])).unwrap()
}

fn noisy_q(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|i| 0.05 * (i as f64 * 0.02 * 1.7).sin() + 0.002 * (rng.random::<f64>() - 0.5))
        .collect()
}

#[test]
fn a_clean_noisy_or_smooth_record_has_no_warnings() {
    for seed in 0..5 {
        assert!(record_warnings(&[record(0.02, noisy_q(1000, seed))]).is_empty());
    }
    let smooth: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.05).sin()).collect();
    assert!(outliers(&smooth).is_empty());
}

#[test]
fn a_dropout_sample_is_warned_of_naming_signal_sample_and_time() {
    let mut q = noisy_q(1000, 1);
    q[400] = -99999.0;
    let w = record_warnings(&[record(0.02, q)]);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("`q`") && w[0].contains("sample 401") && w[0].contains("t = 8 s"),
        "{}",
        w[0]
    );
}

#[test]
fn a_spike_of_a_fifth_of_the_range_is_found() {
    let mut q = noisy_q(1000, 2);
    q[123] += 0.02;
    assert_eq!(outliers(&q), [123]);
}

#[test]
fn a_time_column_in_milliseconds_is_warned_of() {
    let w = record_warnings(&[record(20.0, noisy_q(100, 3))]);
    assert!(w.iter().any(|w| w.contains("milliseconds")), "{w:?}");
}

#[test]
fn ftr_refuses_a_constant_elevator_and_every_method_two_equations_of_one_name() {
    use ident_ls::{EquationSpec, EstimationSpec, OutputKind, Regressor};
    let n = 500;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.02).collect();
    let alpha: Vec<f64> = t.iter().map(|t| 0.02 * (1.1 * t).sin()).collect();
    let q: Vec<f64> = t.iter().map(|t| 0.02 * (2.3 * t).cos()).collect();
    let qdot: Vec<f64> = (0..n).map(|i| -4.0 * alpha[i] - 1.5 * q[i] + 0.1).collect();
    let m = Manoeuvre::new(
        "flat-elevator",
        t,
        BTreeMap::from([
            (Signal::Alpha, alpha),
            (Signal::Q, q),
            (Signal::Elevator, vec![0.03; n]),
            (Signal::Qdot, qdot),
        ]),
    )
    .unwrap();
    let eq = EquationSpec {
        name: "M".into(),
        output: OutputKind::Qdot,
        regressors: vec![
            Regressor::Alpha,
            Regressor::Q,
            Regressor::Elevator,
            Regressor::Bias,
        ],
    };
    let spec = EstimationSpec {
        equations: vec![eq.clone()],
        ..Default::default()
    };
    let err = ident_ls::ftr::estimate_ftr(std::slice::from_ref(&m), &spec, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("M_de") && err.contains("constant"), "{err}");
    let twice = EstimationSpec {
        equations: vec![eq.clone(), eq],
        ..Default::default()
    };
    let err = ident_ls::ftr::estimate_ftr(std::slice::from_ref(&m), &twice, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("used twice"), "{err}");
}

/// The spike check as first written (3ffb08f): a full stable sort for every median and for the
/// percentiles. The library's O(n) form must give exactly its answer.
fn outliers_by_full_sorts(x: &[f64]) -> Vec<usize> {
    fn median(v: &mut [f64]) -> f64 {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        }
    }
    let n = x.len();
    if n < 5 {
        return Vec::new();
    }
    let mut r = vec![0.0; n];
    let mut w = [0.0; 5];
    for i in 0..n {
        let lo = i.saturating_sub(2).min(n - 5);
        w.copy_from_slice(&x[lo..lo + 5]);
        r[i] = x[i] - median(&mut w);
    }
    let mut abs: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    let s = 1.4826 * median(&mut abs);
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    let p = |q: f64| sorted[((q * (n - 1) as f64).round() as usize).min(n - 1)];
    let range = p(0.99) - p(0.01);
    let limit =
        (ident_ls::quality::SPIKE_SIGMAS * s).max(ident_ls::quality::SPIKE_RANGE_FRACTION * range);
    if limit.is_nan() || limit <= 0.0 {
        return Vec::new();
    }
    let bad: Vec<usize> = (0..n).filter(|&i| r[i].abs() > limit).collect();
    let cap = ident_ls::quality::MAX_OUTLIER_FRACTION_COUNT
        .max((ident_ls::quality::MAX_OUTLIER_FRACTION * n as f64) as usize);
    if bad.len() > cap {
        return Vec::new();
    }
    bad
}

#[test]
fn outliers_by_selection_are_those_of_full_sorts_on_noisy_quantised_spiked_nan_and_short_records() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(19);
    let mut found = 0;
    for case in 0..600 {
        // Odd and even lengths from the shortest checked record up.
        let n = 5 + (case * 7) % 1500;
        let mut x = noisy_q(n, case as u64);
        match case % 7 {
            1 => x.iter_mut().for_each(|v| *v = (*v * 200.0).round() / 200.0),
            2 => {
                let k = rng.random_range(0..3usize);
                for _ in 0..=k {
                    let i = rng.random_range(0..n);
                    x[i] += 0.3 * (rng.random::<f64>() - 0.5);
                }
            }
            3 => {
                let i = rng.random_range(0..n);
                x[i] = -99999.0;
            }
            4 => x.iter_mut().for_each(|v| *v = 0.0),
            5 => {
                let i = rng.random_range(0..n);
                x[i] = -0.0;
                x[(i + 1) % n] = 0.0;
            }
            6 => {
                let i = rng.random_range(0..n);
                x[i] = if case % 2 == 0 { f64::NAN } else { -f64::NAN };
            }
            _ => {}
        }
        let got = outliers(&x);
        assert_eq!(got, outliers_by_full_sorts(&x), "case {case}, n = {n}");
        found += usize::from(!got.is_empty());
    }
    // The comparison covers records with findings, not only clean ones.
    assert!(found > 100, "{found}");
}

#[test]
fn outliers_of_smooth_channels_are_those_of_full_sorts_with_or_without_spikes_steps_and_infinities()
{
    // Noise-free channels (a sweep, a doublet command, a slow ramp, a one-sided pulse train,
    // a small swing on a large offset) and some with a little noise
    // settle without the selections when their local-median residuals are small against
    // their range; planted spikes, infinities and signals mostly at one level take the
    // selections. Either way the answer is that of the full sorts.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
    let mut found = 0;
    for case in 0..1200 {
        // a third of the records short, where the 1 % point is the smallest sample
        let n = if rng.random_range(0..3) == 0 {
            rng.random_range(5..51)
        } else {
            rng.random_range(5..2500)
        };
        let t = |i: usize| i as f64 / n as f64;
        let mut x: Vec<f64> = match case % 8 {
            0 => (0..n)
                .map(|i| 0.1 * (40.0 * t(i) * t(i) + 3.0 * t(i)).sin())
                .collect(),
            1 => (0..n)
                .map(|i| match t(i) {
                    u if u < 0.3 => 0.0,
                    u if u < 0.5 => 0.05,
                    u if u < 0.7 => -0.05,
                    _ => 0.0,
                })
                .collect(),
            2 => (0..n).map(|i| -3.0 + 7.0 * t(i)).collect(),
            3 => (0..n)
                .map(|i| if (i / 37) % 9 == 0 { 1.0 } else { 0.0 })
                .collect(),
            4 => (0..n).map(|i| 1e-3 * (7.0 * t(i)).cos() + 2.0e5).collect(),
            // a ramp, a doublet and a swing with a little noise: a robust scale far below
            // the range
            5 => (0..n)
                .map(|i| -3.0 + 7.0 * t(i) + 1e-3 * (rng.random::<f64>() - 0.5))
                .collect(),
            6 => (0..n)
                .map(|i| {
                    let u = t(i);
                    let level = if (0.3..0.5).contains(&u) {
                        0.05
                    } else if (0.5..0.7).contains(&u) {
                        -0.05
                    } else {
                        0.0
                    };
                    level + 1e-4 * (rng.random::<f64>() - 0.5)
                })
                .collect(),
            _ => (0..n)
                .map(|i| 0.05 * (3.0 * t(i)).sin() + 2e-4 * (rng.random::<f64>() - 0.5))
                .collect(),
        };
        match rng.random_range(0..6) {
            1 => {
                let i = rng.random_range(0..n);
                x[i] += 0.03 * (rng.random::<f64>() - 0.5);
            }
            2 => {
                let i = rng.random_range(0..n);
                x[i] = -99999.0;
            }
            3 => {
                let i = rng.random_range(0..n);
                x[i] = if case % 2 == 0 {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                };
            }
            4 => {
                // a NaN (sorted first or last by its sign), with a spike of up to a
                // twentieth of the span elsewhere in every other record
                let span = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let i = rng.random_range(0..n);
                x[i] = if rng.random::<bool>() {
                    f64::NAN
                } else {
                    -f64::NAN
                };
                if rng.random::<bool>() {
                    x[(i + n / 2) % n] += 0.05 * rng.random::<f64>() * span;
                }
            }
            5 => x.iter_mut().for_each(|v| *v = -*v * 0.0),
            _ => {}
        }
        let got = outliers(&x);
        assert_eq!(got, outliers_by_full_sorts(&x), "case {case}, n = {n}");
        found += usize::from(!got.is_empty());
    }
    assert!(found > 50, "{found}");
}
