//! The damped-sinusoid estimator against closed forms.

use aero_model::{modes, LinearModel, NX};
use ccar60_validate::{fit_damped_sinusoid, AmplitudeChange, ValidationError};
use proptest::prelude::*;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::f64::consts::{LN_2, PI};

/// Samples `A e^{sigma t} cos(omega t + phi) + c0 + c1 t + noise` with `sigma` from the damping
/// ratio: `sigma = -zeta omega / sqrt(1 - zeta^2)` (so that `-sigma / |lambda| = zeta`).
#[allow(clippy::too_many_arguments)]
fn series(
    period_s: f64,
    zeta: f64,
    amp: f64,
    phase: f64,
    c0: f64,
    c1: f64,
    noise: f64,
    dt: f64,
    len_s: f64,
    seed: u64,
) -> (Vec<f64>, Vec<f64>) {
    let omega = 2.0 * PI / period_s;
    let sigma = -zeta * omega / (1.0 - zeta * zeta).sqrt();
    let n = (len_s / dt).round() as usize + 1;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let t: Vec<f64> = (0..n).map(|k| 3.0 + k as f64 * dt).collect();
    let y = t
        .iter()
        .map(|&tk| {
            let tau = tk - 3.0;
            let e: f64 = rng.sample(StandardNormal);
            amp * (sigma * tau).exp() * (omega * tau + phase).cos() + c0 + c1 * tau + noise * e
        })
        .collect();
    (t, y)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn noise_free_recovery_is_exact() {
    let (t, y) = series(41.0, 0.041, 3.0, 0.7, 0.4, -0.01, 0.0, 0.1, 135.0, 1);
    let f = fit_damped_sinusoid(&t, &y).unwrap();
    let omega = 2.0 * PI / 41.0;
    let sigma = -0.041 * omega / (1.0f64 - 0.041 * 0.041).sqrt();
    assert!(rel(f.period_s, 41.0) < 1e-7, "{}", f.period_s);
    assert!(
        (f.damping_ratio - 0.041).abs() < 1e-8,
        "{}",
        f.damping_ratio
    );
    assert_eq!(f.amplitude_change, AmplitudeChange::Halving);
    assert!(rel(f.amplitude_time_s, LN_2 / -sigma) < 1e-6);
    assert!(f.residual_rms < 1e-8);
    assert!((f.offset - 0.4).abs() < 1e-7 && (f.slope_per_s + 0.01).abs() < 1e-9);
    // The fitted curve reproduces the samples.
    for k in (0..t.len()).step_by(97) {
        assert!((f.value_at(t[k]) - y[k]).abs() < 1e-7);
    }
}

/// Heavily damped oscillations (zeta 0.25-0.5, 2-5.75 cycles) are fitted exactly: on some
/// of them the Levenberg-Marquardt path dips below a tenth of a cycle per record for a step
/// before climbing back, which an early stop at the first dip mistook for no oscillation
/// (4 cycles at zeta 0.5 was the first such record).
#[test]
fn heavily_damped_oscillations_are_fitted_exactly() {
    let mut checked = 0;
    for ci in 0..16 {
        let cycles = 2.0 + 0.25 * ci as f64;
        for zi in 0..6 {
            let zeta = 0.25 + 0.05 * zi as f64;
            for trend in [0.0, 0.3, -0.5] {
                let (m, dt) = (300usize, 0.1);
                let span = (m - 1) as f64 * dt;
                let period = span / cycles;
                let w = 2.0 * PI / period;
                let sigma = -zeta * w / (1.0f64 - zeta * zeta).sqrt();
                let t: Vec<f64> = (0..m).map(|i| i as f64 * dt).collect();
                let y: Vec<f64> = t
                    .iter()
                    .map(|&x| {
                        (sigma * x).exp() * (0.7 * (w * x).cos() + 0.3 * (w * x).sin())
                            + 0.2
                            + trend * x / span
                    })
                    .collect();
                let f = fit_damped_sinusoid(&t, &y)
                    .unwrap_or_else(|e| panic!("{cycles} cycles, zeta {zeta}, trend {trend}: {e}"));
                assert!(
                    rel(f.period_s, period) < 1e-6,
                    "{cycles} {zeta}: {}",
                    f.period_s
                );
                assert!((f.damping_ratio - zeta).abs() < 1e-6, "{cycles} {zeta}");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 288);
}

#[test]
fn noisy_phugoid_with_trend_within_one_percent() {
    // Airspeed-like: 3 m/s amplitude, 0.03 m/s noise, a drift of 0.5 m/s over the record.
    let (t, y) = series(41.0, 0.041, 3.0, -1.1, 0.2, 0.004, 0.03, 0.05, 135.0, 7);
    let f = fit_damped_sinusoid(&t, &y).unwrap();
    let omega = 2.0 * PI / 41.0;
    let sigma = -0.041 * omega / (1.0f64 - 0.041 * 0.041).sqrt();
    assert!(rel(f.period_s, 41.0) < 0.01, "period {}", f.period_s);
    assert!(
        rel(f.damping_ratio, 0.041) < 0.01,
        "zeta {}",
        f.damping_ratio
    );
    assert!(
        rel(f.amplitude_time_s, LN_2 / -sigma) < 0.01,
        "t_half {}",
        f.amplitude_time_s
    );
    // The residual is the noise.
    assert!(rel(f.residual_rms, 0.03) < 0.1, "rms {}", f.residual_rms);
    // The reported standard errors cover the actual errors.
    assert!((f.period_s - 41.0).abs() < 4.0 * f.period_std_s.unwrap());
    assert!((f.damping_ratio - 0.041).abs() < 4.0 * f.damping_std.unwrap());
}

#[test]
fn unstable_case_gives_time_to_double() {
    let (t, y) = series(30.0, -0.03, 1.0, 0.3, -0.5, 0.002, 0.01, 0.1, 100.0, 3);
    let f = fit_damped_sinusoid(&t, &y).unwrap();
    let omega = 2.0 * PI / 30.0;
    let sigma = 0.03 * omega / (1.0f64 - 0.03 * 0.03).sqrt();
    assert_eq!(f.amplitude_change, AmplitudeChange::Doubling);
    assert_eq!(f.amplitude_change.quantity(), "time to double amplitude");
    assert!(f.sigma_per_s > 0.0);
    assert!(
        rel(f.amplitude_time_s, LN_2 / sigma) < 0.01,
        "t2 {}",
        f.amplitude_time_s
    );
    assert!(rel(f.period_s, 30.0) < 0.01);
    assert!(rel(f.damping_ratio, -0.03) < 0.01);
    assert!(f.signed_amplitude_time_s() < 0.0);
}

#[test]
fn matches_the_eigenvalues_of_a_second_order_system() {
    // Free response of x'' + 2 zeta w x' + w^2 x = 0 embedded in a 4-state model; the fit of
    // the exact (ZOH) simulation must return the eigenvalue pair.
    let (w, z) = (0.54, 0.35);
    let mut m = LinearModel::from_derivatives(&Default::default(), 68.0);
    m.a = [[0.0; NX]; NX];
    m.a[0][1] = 1.0;
    m.a[1][0] = -w * w;
    m.a[1][1] = -2.0 * z * w;
    m.a[2][2] = -5.0;
    m.a[3][3] = -6.0;
    let mode = modes(&m.a).unwrap();
    let sp = if mode.short_period.oscillatory {
        mode.short_period
    } else {
        mode.phugoid
    };
    let r = m.simulate(0.02, [1.0, 0.0, 0.0, 0.0], &vec![0.0; 2001]);
    let t: Vec<f64> = (0..2001).map(|k| k as f64 * 0.02).collect();
    let f = fit_damped_sinusoid(&t, &r.channel(aero_model::Output::Airspeed)).unwrap();
    assert!(rel(f.period_s, sp.period_s().unwrap()) < 1e-7);
    assert!((f.damping_ratio - sp.damping).abs() < 1e-7);
    assert!((f.sigma_per_s - sp.eigenvalues[0].0).abs() < 1e-8);
}

#[test]
fn refuses_what_it_cannot_fit() {
    let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.1).collect();
    let is_no_osc = |r: Result<_, ValidationError>, what: &str| match r {
        Err(ValidationError::NoOscillation { reason, .. }) => {
            assert!(reason.contains(what), "reason `{reason}` lacks `{what}`")
        }
        other => panic!("expected NoOscillation ({what}), got {other:?}"),
    };
    // Too short.
    is_no_osc(fit_damped_sinusoid(&t[..10], &[1.0; 10]), "too short");
    // Flat: a constant, and a straight line.
    is_no_osc(fit_damped_sinusoid(&t, &vec![2.5; 200]), "flat");
    let ramp: Vec<f64> = t.iter().map(|x| 1.0 - 0.3 * x).collect();
    is_no_osc(fit_damped_sinusoid(&t, &ramp), "flat");
    // No cycle: a pure exponential decay, and half a sine wave.
    let decay: Vec<f64> = t.iter().map(|x| (-x / 4.0).exp()).collect();
    assert!(matches!(
        fit_damped_sinusoid(&t, &decay),
        Err(ValidationError::NoOscillation { .. })
    ));
    let half: Vec<f64> = t.iter().map(|x| (PI * x / 20.0).sin()).collect();
    assert!(matches!(
        fit_damped_sinusoid(&t, &half),
        Err(ValidationError::NoOscillation { .. })
    ));
    // White noise only.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let noise: Vec<f64> = (0..200)
        .map(|_| rng.sample::<f64, _>(StandardNormal))
        .collect();
    assert!(matches!(
        fit_damped_sinusoid(&t, &noise),
        Err(ValidationError::NoOscillation { .. })
    ));
    // Bad data.
    let mut y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
    assert!(matches!(
        fit_damped_sinusoid(&t, &y[..150]),
        Err(ValidationError::BadData { .. })
    ));
    y[17] = f64::NAN;
    match fit_damped_sinusoid(&t, &y) {
        Err(ValidationError::BadData { reason, .. }) => assert!(reason.contains("row 17")),
        other => panic!("{other:?}"),
    }
    let mut t2 = t.clone();
    t2[50] = t2[49];
    let y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
    match fit_damped_sinusoid(&t2, &y) {
        Err(ValidationError::BadData { reason, .. }) => assert!(reason.contains("row 50")),
        other => panic!("{other:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Noisy damped sinusoids with trend, stable and unstable: period, damping ratio and time to
    /// half (or double) amplitude within 1 %.
    #[test]
    fn recovers_within_one_percent(
        period in 5.0f64..50.0,
        zeta_abs in 0.03f64..0.3,
        unstable in any::<bool>(),
        phase in -3.0f64..3.0,
        c0 in -1.0f64..1.0,
        c1 in -0.01f64..0.01,
        seed in 0u64..1000,
    ) {
        let zeta = if unstable { -zeta_abs.min(0.1) } else { zeta_abs };
        // Three and a half cycles, 200 samples per cycle, noise 0.2 % of the amplitude.
        let len = 3.5 * period;
        let (t, y) = series(period, zeta, 1.0, phase, c0, c1, 0.002, period / 200.0, len, seed);
        let f = fit_damped_sinusoid(&t, &y).unwrap();
        let omega = 2.0 * PI / period;
        let sigma = -zeta * omega / (1.0 - zeta * zeta).sqrt();
        prop_assert!(rel(f.period_s, period) < 0.01, "period {} vs {}", f.period_s, period);
        prop_assert!(rel(f.damping_ratio, zeta) < 0.01, "zeta {} vs {}", f.damping_ratio, zeta);
        prop_assert!(rel(f.amplitude_time_s, LN_2 / sigma.abs()) < 0.01);
        prop_assert_eq!(f.amplitude_change == AmplitudeChange::Doubling, unstable);
    }
}
