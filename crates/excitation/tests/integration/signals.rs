//! Unit tests of the excitation generators against their closed forms.

use approx::assert_relative_eq;
use excitation::{energy, rms, Excitation, ExcitationError, Schedule};
use std::f64::consts::PI;

const A: f64 = 0.349_065_850_398_865_9; // 20 deg in rad

fn sweep(w0: f64, w1: f64, t: f64, schedule: Schedule) -> Excitation {
    Excitation::Sweep {
        amplitude: A,
        start_s: 2.0,
        start_rad_s: w0,
        end_rad_s: w1,
        duration_s: t,
        schedule,
    }
}

/// Indices of the samples that are non-zero, as a run-length list of (level / A, count).
fn runs(x: &[f64], a: f64) -> Vec<(f64, usize)> {
    let mut out: Vec<(f64, usize)> = Vec::new();
    for &v in x {
        let level = v / a;
        match out.last_mut() {
            Some((l, c)) if *l == level => *c += 1,
            _ => out.push((level, 1)),
        }
    }
    out
}

#[test]
fn kinds_durations_and_ends() {
    let p = Excitation::Pulse {
        amplitude: A,
        start_s: 1.0,
        width_s: 0.5,
    };
    let d = Excitation::Doublet {
        amplitude: A,
        start_s: 1.0,
        step_s: 0.5,
    };
    let t = Excitation::ThreeTwoOneOne {
        amplitude: A,
        start_s: 1.0,
        step_s: 0.5,
    };
    let s = Excitation::Sine {
        amplitude: A,
        start_s: 1.0,
        omega_rad_s: 2.0,
        duration_s: 4.0,
    };
    let w = sweep(1.5, 0.15, 50.0, Schedule::Linear);
    assert_eq!(
        [p.kind(), d.kind(), t.kind(), s.kind(), w.kind()],
        ["pulse", "doublet", "3211", "sine", "sweep"]
    );
    assert_eq!(p.duration_s(), 0.5);
    assert_eq!(d.duration_s(), 1.0);
    assert_eq!(t.duration_s(), 3.5);
    assert_eq!(s.duration_s(), 4.0);
    assert_eq!(w.duration_s(), 50.0);
    assert_eq!(t.end_s(), 4.5);
    assert_eq!(w.end_s(), 52.0);
    for e in [p, d, t, s, w] {
        assert_eq!(e.amplitude(), A);
        assert!(e.validate().is_ok());
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn three_two_one_one_has_the_expected_step_pattern_on_the_grid() {
    // step 0.3 s at 100 Hz = 30 samples per step; 0.3 and 1.7 are not representable in binary.
    let rate = 100.0;
    let e = Excitation::ThreeTwoOneOne {
        amplitude: A,
        start_s: 1.7,
        step_s: 0.3,
    };
    let x = e.sample(rate, 500);
    assert_eq!(
        runs(&x, A),
        vec![
            (0.0, 170),
            (1.0, 90),
            (-1.0, 60),
            (1.0, 30),
            (-1.0, 30),
            (0.0, 500 - 170 - 210)
        ]
    );
    // Mean over the window is A (3 - 2 + 1 - 1) / 7 = A / 7.
    let window = &x[170..380];
    let mean = window.iter().sum::<f64>() / window.len() as f64;
    assert_relative_eq!(mean, A / 7.0, max_relative = 1e-12);
    // Energy over the window: A^2 * 7 step.
    assert_relative_eq!(
        energy(&x, 1.0 / rate),
        A * A * 7.0 * 0.3,
        max_relative = 1e-12
    );
    assert_eq!(e.samples_to_end(rate), 380);
}

#[test]
fn doublet_and_pulse_land_on_the_grid_and_have_closed_form_energy() {
    let rate = 50.0;
    let d = Excitation::Doublet {
        amplitude: -A,
        start_s: 0.1,
        step_s: 0.7,
    };
    let x = d.sample(rate, 100);
    assert_eq!(
        runs(&x, A),
        vec![(0.0, 5), (-1.0, 35), (1.0, 35), (0.0, 25)]
    );
    // Equal sample counts at +A and -A (above) make the window mean zero up to summation rounding.
    assert!(x[5..75].iter().sum::<f64>().abs() < 1e-14);
    assert_relative_eq!(
        energy(&x, 1.0 / rate),
        2.0 * A * A * 0.7,
        max_relative = 1e-12
    );

    let p = Excitation::Pulse {
        amplitude: A,
        start_s: 0.0,
        width_s: 0.1,
    };
    let x = p.sample(rate, 20);
    assert_eq!(runs(&x, A), vec![(1.0, 5), (0.0, 15)]);
    assert_relative_eq!(energy(&x, 1.0 / rate), A * A * 0.1, max_relative = 1e-12);
    // Sample-point convention: on at start, off at end.
    assert_eq!(p.value_at(0.0), A);
    assert_eq!(p.value_at(0.1), 0.0);
    assert_eq!(p.value_at(0.1 - 1e-3), A);
    assert_eq!(p.value_at(-1e-3), 0.0);
}

#[test]
fn sine_period_quarter_period_and_rms() {
    let omega = 2.0 * PI * 0.8;
    let e = Excitation::Sine {
        amplitude: A,
        start_s: 1.0,
        omega_rad_s: omega,
        duration_s: 10.0, // 8 whole periods
    };
    let period = 2.0 * PI / omega;
    assert_eq!(e.value_at(1.0), 0.0);
    assert_relative_eq!(e.value_at(1.0 + period / 4.0), A, max_relative = 1e-14);
    assert_relative_eq!(
        e.value_at(1.0 + 3.0 * period / 4.0),
        -A,
        max_relative = 1e-14
    );
    for k in 0..40 {
        let t = 1.0 + 0.123 * k as f64;
        if t + period < e.end_s() {
            assert!((e.value_at(t + period) - e.value_at(t)).abs() < 1e-12);
            assert!((e.value_at(t + period / 2.0) + e.value_at(t)).abs() < 1e-12);
        }
        assert_eq!(e.instantaneous_frequency_rad_s(t), Some(omega));
    }
    assert_eq!(e.instantaneous_frequency_rad_s(0.5), None);
    assert_eq!(e.instantaneous_frequency_rad_s(11.0), None);
    // 100 samples per period, whole number of periods: rectangle rule is exact for sin^2.
    let rate = 80.0;
    let x = e.sample(rate, e.samples_to_end(rate));
    let window = &x[80..];
    assert_eq!(window.len(), 800);
    assert_relative_eq!(rms(window), A / 2f64.sqrt(), max_relative = 1e-12);
    assert_relative_eq!(
        energy(&x, 1.0 / rate),
        A * A * 10.0 / 2.0,
        max_relative = 1e-12
    );
    // Zero crossings every half period: 2 per period, 16 in the window minus the start one.
    // (The samples at multiples of pi are tiny but never exactly zero: each gives one sign change.)
    let crossings = window.windows(2).filter(|p| p[0] * p[1] < 0.0).count();
    assert_eq!(crossings, 15);
}

#[test]
fn logarithmic_sweep_with_equal_ends_is_a_sine() {
    let w = 1.3;
    let s = Excitation::Sine {
        amplitude: A,
        start_s: 2.0,
        omega_rad_s: w,
        duration_s: 20.0,
    };
    for schedule in [Schedule::Linear, Schedule::Logarithmic] {
        let e = sweep(w, w, 20.0, schedule);
        for k in 0..300 {
            let t = 0.0731 * k as f64;
            assert!(
                (e.value_at(t) - s.value_at(t)).abs() < 1e-13,
                "{schedule} t={t}"
            );
            assert_eq!(
                e.instantaneous_frequency_rad_s(t).is_some(),
                s.instantaneous_frequency_rad_s(t).is_some()
            );
        }
    }
}

#[test]
fn logarithmic_sweep_is_accurate_for_nearly_equal_ends() {
    // r = w1/w0 = 1 + 1e-12: the naive (r^x - 1)/ln r cancels badly; the phase must stay
    // w0 tau (1 + O(1e-12)).
    let w0 = 0.9;
    let e = sweep(w0, w0 * (1.0 + 1e-12), 30.0, Schedule::Logarithmic);
    for k in 1..30 {
        let t = 2.0 + k as f64;
        let phi = e.phase_rad(t).unwrap();
        assert_relative_eq!(phi, w0 * (t - 2.0), max_relative = 1e-10);
    }
}

#[test]
fn logarithmic_sweep_frequency_is_geometric() {
    // log-frequency linear in time: omega(T/2) = sqrt(w0 w1), omega(T/4)^2 = w0 omega(T/2).
    let e = sweep(0.15, 2.75, 40.0, Schedule::Logarithmic);
    let w = |tau: f64| e.instantaneous_frequency_rad_s(2.0 + tau).unwrap();
    assert_relative_eq!(w(0.0), 0.15, max_relative = 1e-14);
    assert_relative_eq!(w(20.0), (0.15f64 * 2.75).sqrt(), max_relative = 1e-13);
    assert_relative_eq!(w(10.0) * w(10.0), 0.15 * w(20.0), max_relative = 1e-13);
    // Total phase T (w1 - w0) / ln(w1 / w0).
    assert_relative_eq!(
        e.total_phase_rad().unwrap(),
        40.0 * (2.75 - 0.15) / (2.75f64 / 0.15).ln(),
        max_relative = 1e-13
    );
    assert_eq!(e.frequency_band_rad_s(), Some((0.15, 2.75)));
}

#[test]
fn square_waves_have_no_frequency_or_phase() {
    let d = Excitation::Doublet {
        amplitude: A,
        start_s: 0.0,
        step_s: 1.0,
    };
    assert_eq!(d.instantaneous_frequency_rad_s(0.5), None);
    assert_eq!(d.phase_rad(0.5), None);
    assert_eq!(d.total_phase_rad(), None);
    assert_eq!(d.frequency_band_rad_s(), None);
}

fn field_of(e: Excitation) -> &'static str {
    match e.validate() {
        Err(err) => {
            assert!(
                err.to_string().contains(err.field()),
                "message names the field: {err}"
            );
            err.field()
        }
        Ok(()) => panic!("{e} should be rejected"),
    }
}

#[test]
fn validate_names_the_offending_field() {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let sw = |f: &dyn Fn(&mut [f64; 5])| {
        let mut v = [A, 0.0, 1.5, 0.15, 50.0];
        f(&mut v);
        Excitation::Sweep {
            amplitude: v[0],
            start_s: v[1],
            start_rad_s: v[2],
            end_rad_s: v[3],
            duration_s: v[4],
            schedule: Schedule::Linear,
        }
    };
    for b in bad {
        assert_eq!(field_of(sw(&|v| v[0] = b)), "amplitude");
        assert_eq!(field_of(sw(&|v| v[1] = b)), "start_s");
        assert_eq!(field_of(sw(&|v| v[2] = b)), "start_rad_s");
        assert_eq!(field_of(sw(&|v| v[3] = b)), "end_rad_s");
        assert_eq!(field_of(sw(&|v| v[4] = b)), "duration_s");
    }
    for b in [0.0, -1.0] {
        assert_eq!(field_of(sw(&|v| v[2] = b)), "start_rad_s");
        assert_eq!(field_of(sw(&|v| v[3] = b)), "end_rad_s");
        assert_eq!(field_of(sw(&|v| v[4] = b)), "duration_s");
    }
    assert_eq!(field_of(sw(&|v| v[1] = -0.01)), "start_s");
    // Negative and zero amplitudes are legitimate.
    assert!(sw(&|v| v[0] = -A).validate().is_ok());
    assert!(sw(&|v| v[0] = 0.0).validate().is_ok());

    for b in [0.0, -0.5, f64::NAN] {
        assert_eq!(
            field_of(Excitation::Pulse {
                amplitude: A,
                start_s: 0.0,
                width_s: b
            }),
            "width_s"
        );
        assert_eq!(
            field_of(Excitation::Doublet {
                amplitude: A,
                start_s: 0.0,
                step_s: b
            }),
            "step_s"
        );
        assert_eq!(
            field_of(Excitation::ThreeTwoOneOne {
                amplitude: A,
                start_s: 0.0,
                step_s: b
            }),
            "step_s"
        );
        assert_eq!(
            field_of(Excitation::Sine {
                amplitude: A,
                start_s: 0.0,
                omega_rad_s: b,
                duration_s: 1.0
            }),
            "omega_rad_s"
        );
        assert_eq!(
            field_of(Excitation::Sine {
                amplitude: A,
                start_s: 0.0,
                omega_rad_s: 1.0,
                duration_s: b
            }),
            "duration_s"
        );
    }
    // Overflowing end time.
    let err = Excitation::ThreeTwoOneOne {
        amplitude: A,
        start_s: 1.0,
        step_s: f64::MAX / 2.0,
    }
    .validate()
    .unwrap_err();
    assert_eq!(err.field(), "step_s");
    // The error carries the value.
    let err = sw(&|v| v[4] = -3.0).validate().unwrap_err();
    assert!(matches!(
        err,
        ExcitationError::InvalidField { kind: "sweep", field: "duration_s", value, .. } if value == -3.0
    ));
}

#[test]
fn try_sample_rejects_bad_rates_aliasing_and_sub_sample_steps() {
    let e = sweep(1.5, 0.15, 50.0, Schedule::Linear);
    for r in [0.0, -100.0, f64::NAN, f64::INFINITY] {
        let err = e.try_sample(r, 10).unwrap_err();
        assert_eq!(err.field(), "sample_rate_hz");
    }
    // Nyquist: omega_max = 1.5 rad/s needs rate > 1.5 / pi Hz.
    assert!(e.try_sample(1.5 / PI * 0.999, 10).is_err());
    assert!(e.try_sample(1.5 / PI * 1.001, 10).is_ok());
    let d = Excitation::Doublet {
        amplitude: A,
        start_s: 0.0,
        step_s: 0.005,
    };
    assert_eq!(d.try_sample(100.0, 10).unwrap_err().field(), "step_s");
    assert!(d.try_sample(200.0, 10).is_ok());
    // An invalid excitation is reported before the rate.
    let bad = e.with_amplitude(f64::NAN);
    assert_eq!(bad.try_sample(100.0, 10).unwrap_err().field(), "amplitude");
}

#[test]
fn value_at_never_panics_on_invalid_excitations() {
    let es = [
        Excitation::Doublet {
            amplitude: A,
            start_s: 0.0,
            step_s: 0.0,
        },
        Excitation::Sweep {
            amplitude: A,
            start_s: f64::NAN,
            start_rad_s: -1.0,
            end_rad_s: 0.0,
            duration_s: -1.0,
            schedule: Schedule::Logarithmic,
        },
    ];
    for e in es {
        for t in [0.0, 1.0, f64::NAN, f64::INFINITY, -1.0] {
            let _ = e.value_at(t);
            let _ = e.instantaneous_frequency_rad_s(t);
        }
        let _ = e.sample(0.0, 4);
        let _ = e.samples_to_end(f64::NAN);
    }
}

#[test]
fn samples_to_end_covers_the_window() {
    let e = sweep(1.5, 0.15, 50.0, Schedule::Linear).with_start_s(0.0);
    assert_eq!(e.samples_to_end(100.0), 5000);
    assert_eq!(e.samples_to_end(64.0), 3200);
    let e = e.with_start_s(0.005);
    assert_eq!(e.samples_to_end(100.0), 5001);
    assert_eq!(e.samples_to_end(0.0), 0);
}

#[test]
fn schedule_names_round_trip() {
    for s in [Schedule::Linear, Schedule::Logarithmic] {
        assert_eq!(s.name().parse::<Schedule>(), Ok(s));
        assert_eq!(s.to_string(), s.name());
    }
    assert_eq!("LOG".parse::<Schedule>(), Ok(Schedule::Logarithmic));
    assert!("cubic".parse::<Schedule>().is_err());
    assert_eq!(Schedule::default(), Schedule::Linear);
}

#[test]
fn energy_and_rms_of_simple_vectors() {
    assert_eq!(energy(&[1.0, -2.0, 2.0], 0.5), 4.5);
    assert_eq!(rms(&[3.0, -3.0, 3.0, -3.0]), 3.0);
    assert_eq!(rms(&[]), 0.0);
    assert_eq!(energy(&[], 0.01), 0.0);
}
