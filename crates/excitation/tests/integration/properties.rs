//! Property tests: bounds, windows, zero means, sweep schedules and phase continuity.
//!
//! The sweep schedules are re-derived here independently of the crate (the frequency
//! formulas below, and the phase by numerical quadrature of the frequency).

use excitation::{Excitation, Schedule};
use proptest::prelude::*;
use std::f64::consts::PI;

/// Sample rates engineers actually use (Hz).
const RATES: [f64; 6] = [20.0, 32.0, 50.0, 64.0, 100.0, 200.0];

fn schedule() -> impl Strategy<Value = Schedule> {
    prop_oneof![Just(Schedule::Linear), Just(Schedule::Logarithmic)]
}

fn amplitude() -> impl Strategy<Value = f64> {
    prop_oneof![-1.0..-1e-3, 1e-3..1.0f64]
}

/// Any valid excitation, with times on whatever values (not necessarily on the grid).
fn any_excitation() -> impl Strategy<Value = Excitation> {
    prop_oneof![
        (amplitude(), 0.0..5.0f64, 0.05..3.0f64).prop_map(|(a, s, w)| Excitation::Pulse {
            amplitude: a,
            start_s: s,
            width_s: w
        }),
        (amplitude(), 0.0..5.0f64, 0.05..3.0f64).prop_map(|(a, s, w)| Excitation::Doublet {
            amplitude: a,
            start_s: s,
            step_s: w
        }),
        (amplitude(), 0.0..5.0f64, 0.05..3.0f64).prop_map(|(a, s, w)| {
            Excitation::ThreeTwoOneOne {
                amplitude: a,
                start_s: s,
                step_s: w,
            }
        }),
        (amplitude(), 0.0..5.0f64, 0.1..5.0f64, 0.5..20.0f64).prop_map(|(a, s, w, d)| {
            Excitation::Sine {
                amplitude: a,
                start_s: s,
                omega_rad_s: w,
                duration_s: d,
            }
        }),
        (
            amplitude(),
            0.0..5.0f64,
            0.1..5.0f64,
            0.1..5.0f64,
            0.5..40.0f64,
            schedule()
        )
            .prop_map(|(a, s, w0, w1, d, sch)| Excitation::Sweep {
                amplitude: a,
                start_s: s,
                start_rad_s: w0,
                end_rad_s: w1,
                duration_s: d,
                schedule: sch,
            }),
    ]
}

/// Reference schedule, written independently of the crate.
fn omega_ref(w0: f64, w1: f64, t_len: f64, schedule: Schedule, tau: f64) -> f64 {
    match schedule {
        Schedule::Linear => w0 + (w1 - w0) * tau / t_len,
        Schedule::Logarithmic => w0 * (w1 / w0).powf(tau / t_len),
    }
}

/// Phase by composite Simpson quadrature of the reference schedule.
fn phase_by_quadrature(w0: f64, w1: f64, t_len: f64, schedule: Schedule, tau: f64) -> f64 {
    let n = 2000; // even
    let h = tau / n as f64;
    let mut s = omega_ref(w0, w1, t_len, schedule, 0.0) + omega_ref(w0, w1, t_len, schedule, tau);
    for i in 1..n {
        let c = if i % 2 == 1 { 4.0 } else { 2.0 };
        s += c * omega_ref(w0, w1, t_len, schedule, i as f64 * h);
    }
    s * h / 3.0
}

fn sweep_parts(e: &Excitation) -> (f64, f64, f64, f64, f64, Schedule) {
    match *e {
        Excitation::Sweep {
            amplitude,
            start_s,
            start_rad_s,
            end_rad_s,
            duration_s,
            schedule,
        } => (
            amplitude,
            start_s,
            start_rad_s,
            end_rad_s,
            duration_s,
            schedule,
        ),
        _ => unreachable!(),
    }
}

fn any_sweep() -> impl Strategy<Value = Excitation> {
    (
        amplitude(),
        0.0..5.0f64,
        0.1..3.0f64,
        0.1..3.0f64,
        5.0..60.0f64,
        schedule(),
    )
        .prop_map(|(a, s, w0, w1, d, sch)| Excitation::Sweep {
            amplitude: a,
            start_s: s,
            start_rad_s: w0,
            end_rad_s: w1,
            duration_s: d,
            schedule: sch,
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn bounded_by_amplitude_and_zero_outside_the_window(
        e in any_excitation(),
        rate_i in 0usize..RATES.len(),
        t_out in prop_oneof![0.0..1.0f64, 1.0..30.0f64],
    ) {
        prop_assert!(e.validate().is_ok());
        let rate = RATES[rate_i];
        let n = e.samples_to_end(rate) + 50;
        let x = e.sample(rate, n);
        let a = e.amplitude().abs();
        for (k, v) in x.iter().enumerate() {
            prop_assert!(v.abs() <= a, "k={} v={} A={}", k, v, a);
            let t = k as f64 / rate;
            if t < e.start_s() - 1e-6 || t >= e.end_s() + 1e-6 {
                prop_assert_eq!(*v, 0.0, "k={} t={}", k, t);
            }
        }
        // Off-grid times outside the window.
        let before = e.start_s() * (1.0 - t_out.fract()) - 1e-5;
        prop_assert_eq!(e.value_at(before), 0.0);
        prop_assert_eq!(e.value_at(-1e-3), 0.0);
        prop_assert_eq!(e.value_at(e.end_s() + t_out), 0.0);
        prop_assert_eq!(e.value_at(e.end_s()), 0.0);
        prop_assert!(!e.is_active(e.end_s()));
        prop_assert!(e.is_active(e.start_s()));
        // All samples after samples_to_end are zero, the last one before it is active.
        let m = e.samples_to_end(rate);
        prop_assert!(x[m..].iter().all(|v| *v == 0.0));
        prop_assert!(e.is_active((m - 1) as f64 / rate));
    }

    #[test]
    fn sample_into_matches_sample_and_value_at(
        e in any_excitation(),
        rate_i in 0usize..RATES.len(),
        n in 0usize..3000,
    ) {
        let rate = RATES[rate_i];
        let x = e.sample(rate, n);
        let mut y = vec![f64::NAN; n];
        e.sample_into(rate, &mut y);
        prop_assert_eq!(x.len(), n);
        for k in 0..n {
            prop_assert_eq!(x[k].to_bits(), y[k].to_bits());
            prop_assert_eq!(x[k].to_bits(), e.value_at(k as f64 / rate).to_bits());
        }
    }

    #[test]
    fn with_amplitude_scales_without_changing_the_shape(
        e in any_excitation(),
        b in amplitude(),
        t in 0.0..50.0f64,
    ) {
        let f = e.with_amplitude(b);
        prop_assert_eq!(f.amplitude(), b);
        prop_assert_eq!(f.kind(), e.kind());
        prop_assert_eq!(f.start_s(), e.start_s());
        prop_assert_eq!(f.end_s(), e.end_s());
        let expect = e.value_at(t) / e.amplitude() * b;
        prop_assert!((f.value_at(t) - expect).abs() <= 1e-14 * b.abs());
        prop_assert_eq!(f.instantaneous_frequency_rad_s(t), e.instantaneous_frequency_rad_s(t));
    }

    /// Steps whose length is a whole number of samples, starting on a sample, put exactly
    /// that many samples on each level; the doublet then sums to zero and the 3211 to
    /// A m (3 - 2 + 1 - 1) = A m, i.e. its window mean is A / 7.
    #[test]
    fn square_waves_on_the_grid(
        a in amplitude(),
        rate_i in 0usize..RATES.len(),
        m in 1usize..200,
        j in 0usize..500,
    ) {
        let rate = RATES[rate_i];
        let step = m as f64 / rate;
        let start = j as f64 / rate;
        let d = Excitation::Doublet { amplitude: a, start_s: start, step_s: step };
        let x = d.sample(rate, j + 2 * m + 10);
        prop_assert!(x[..j].iter().all(|v| *v == 0.0));
        prop_assert!(x[j..j + m].iter().all(|v| *v == a));
        prop_assert!(x[j + m..j + 2 * m].iter().all(|v| *v == -a));
        prop_assert!(x[j + 2 * m..].iter().all(|v| *v == 0.0));
        let mean: f64 = x[j..j + 2 * m].iter().sum::<f64>() / (2 * m) as f64;
        prop_assert!(mean.abs() <= 1e-12 * a.abs());
        prop_assert_eq!(d.samples_to_end(rate), j + 2 * m);

        let e = Excitation::ThreeTwoOneOne { amplitude: a, start_s: start, step_s: step };
        let x = e.sample(rate, j + 7 * m + 10);
        let pattern = [1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0];
        prop_assert!(x[..j].iter().all(|v| *v == 0.0));
        for (i, level) in pattern.iter().enumerate() {
            let s = &x[j + i * m..j + (i + 1) * m];
            prop_assert!(s.iter().all(|v| *v == a * level), "step {}", i);
        }
        prop_assert!(x[j + 7 * m..].iter().all(|v| *v == 0.0));
        let window = &x[j..j + 7 * m];
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        prop_assert!((mean - a / 7.0).abs() <= 1e-12 * a.abs(), "mean {} A/7 {}", mean, a / 7.0);
        prop_assert_eq!(e.samples_to_end(rate), j + 7 * m);

        let p = Excitation::Pulse { amplitude: a, start_s: start, width_s: step };
        let x = p.sample(rate, j + m + 10);
        prop_assert_eq!(x.iter().filter(|v| **v == a).count(), m);
        prop_assert!(x[j..j + m].iter().all(|v| *v == a));
    }

    #[test]
    fn sweep_frequency_follows_the_schedule(e in any_sweep(), u in 0.0..0.999f64) {
        let (_, s, w0, w1, d, sch) = sweep_parts(&e);
        let tau = u * d;
        let t = s + tau;
        let w = e.instantaneous_frequency_rad_s(t).unwrap();
        let w_ref = omega_ref(w0, w1, d, sch, tau);
        prop_assert!((w - w_ref).abs() <= 1e-12 * w_ref, "w {} ref {}", w, w_ref);
        // d phi / dt by central differences of the analytic phase.
        let h = 1e-4 * d;
        if tau > h && tau + h < d {
            let dphi = (e.phase_rad(t + h).unwrap() - e.phase_rad(t - h).unwrap()) / (2.0 * h);
            prop_assert!((dphi - w_ref).abs() <= 1e-6 * w_ref, "dphi {} ref {}", dphi, w_ref);
        }
        // Phase = integral of the frequency (independent quadrature).
        let phi_q = phase_by_quadrature(w0, w1, d, sch, tau);
        prop_assert!((e.phase_rad(t).unwrap() - phi_q).abs() <= 1e-9 * (1.0 + phi_q));
        // The band contains every instantaneous frequency.
        let (lo, hi) = e.frequency_band_rad_s().unwrap();
        prop_assert!(w >= lo * (1.0 - 1e-12) && w <= hi * (1.0 + 1e-12));
        prop_assert_eq!(e.instantaneous_frequency_rad_s(s - 0.01), None);
        prop_assert_eq!(e.instantaneous_frequency_rad_s(s + d), None);
    }

    /// The zero crossings of the *sampled* signal sit where the integral of the schedule
    /// reaches a multiple of pi, and their spacing gives back the local frequency.
    #[test]
    fn sampled_sweep_zero_crossings_follow_the_schedule(e in any_sweep()) {
        let (_, s, w0, w1, d, sch) = sweep_parts(&e);
        let rate = 200.0;
        let x = e.sample(rate, e.samples_to_end(rate));
        let dt = 1.0 / rate;
        let k0 = (s * rate).ceil() as usize + 1;
        let mut crossings = Vec::new();
        for k in k0..x.len() - 1 {
            if x[k] * x[k + 1] < 0.0 {
                // Linear interpolation between the two samples.
                let f = x[k] / (x[k] - x[k + 1]);
                crossings.push((k as f64 + f) * dt - s);
            }
        }
        let total = e.total_phase_rad().unwrap();
        let expected = (total / PI).floor() as usize;
        prop_assert!(crossings.len().abs_diff(expected) <= 1, "{} vs {}", crossings.len(), expected);
        let w_max = w0.max(w1);
        // Interpolation error in time ~ (w dt)^2 / w: phase error ~ w_max^2 dt^2 / 8 per crossing.
        let phase_tol = 1e-3 + w_max * w_max * dt * dt;
        for (i, tau) in crossings.iter().enumerate() {
            let phi_q = phase_by_quadrature(w0, w1, d, sch, *tau);
            prop_assert!((phi_q - (i + 1) as f64 * PI).abs() <= phase_tol,
                "crossing {} at tau {}: integral {} vs {}", i, tau, phi_q, (i + 1) as f64 * PI);
        }
        // pi / (spacing) is the mean of the frequency between two crossings (their phases
        // differ by exactly pi). For a linear schedule that is the frequency at the midpoint; for
        // a logarithmic one, omega(mid) sinh(x) / x with x = ln(w1/w0) spacing / (2 T).
        let c = match sch {
            Schedule::Linear => 0.0,
            Schedule::Logarithmic => (w1 / w0).ln() / d,
        };
        let spacing_tol = 3.0 * phase_tol / PI;
        for p in crossings.windows(2) {
            let mid = 0.5 * (p[0] + p[1]);
            let w_est = PI / (p[1] - p[0]);
            let w_ref = omega_ref(w0, w1, d, sch, mid);
            let x = 0.5 * c * (p[1] - p[0]);
            let mean_over_mid = if x.abs() < 1e-8 { 1.0 } else { x.sinh() / x };
            prop_assert!((w_est / w_ref - mean_over_mid).abs() <= spacing_tol,
                "w_est {} ref {} ratio {} expected {}", w_est, w_ref, w_est / w_ref, mean_over_mid);
        }
    }

    #[test]
    fn sweep_is_phase_continuous(e in any_sweep(), rate_i in 0usize..RATES.len()) {
        let rate = RATES[rate_i];
        let (a, _, w0, w1, _, _) = sweep_parts(&e);
        let dt = 1.0 / rate;
        let x = e.sample(rate, e.samples_to_end(rate));
        // From before the start through the last active sample (the cut at end_s is excluded).
        let bound = a.abs() * w0.max(w1) * dt * 1.01;
        for (k, p) in x.windows(2).enumerate() {
            prop_assert!((p[1] - p[0]).abs() <= bound, "k={} jump {} bound {}", k, (p[1] - p[0]).abs(), bound);
        }
    }

    #[test]
    fn high_to_low_mirrors_low_to_high(e in any_sweep(), u in 0.0..1.0f64) {
        let (a, s, w0, w1, d, sch) = sweep_parts(&e);
        let down = Excitation::Sweep {
            amplitude: a, start_s: s, start_rad_s: w1, end_rad_s: w0, duration_s: d, schedule: sch,
        };
        let tau = u * d * 0.999;
        let up_w = e.instantaneous_frequency_rad_s(s + tau).unwrap();
        let down_w = down.instantaneous_frequency_rad_s(s + d - tau);
        // s + d - tau is inside the window unless tau ~ 0.
        if let Some(down_w) = down_w {
            prop_assert!((up_w - down_w).abs() <= 1e-9 * up_w, "{} vs {}", up_w, down_w);
        }
        prop_assert!((e.total_phase_rad().unwrap() - down.total_phase_rad().unwrap()).abs()
            <= 1e-12 * e.total_phase_rad().unwrap());
        prop_assert_eq!(e.frequency_band_rad_s(), down.frequency_band_rad_s());
    }

    #[test]
    fn sine_is_periodic(
        a in amplitude(),
        s in 0.0..5.0f64,
        w in 0.2..10.0f64,
        u in 0.0..1.0f64,
    ) {
        let period = 2.0 * PI / w;
        let e = Excitation::Sine { amplitude: a, start_s: s, omega_rad_s: w, duration_s: 5.0 * period };
        let t = s + u * 3.9 * period;
        prop_assert!((e.value_at(t + period) - e.value_at(t)).abs() <= 1e-12);
        prop_assert!((e.value_at(t + period / 2.0) + e.value_at(t)).abs() <= 1e-12);
        prop_assert!((e.value_at(s + period / 4.0) - a).abs() <= 1e-12);
        prop_assert!((e.total_phase_rad().unwrap() - 10.0 * PI).abs() <= 1e-12);
    }
}
