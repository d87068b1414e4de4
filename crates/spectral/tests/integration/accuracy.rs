//! Predicted accuracy (Cramér-Rao bounds) of candidate inputs from the linear closed loop:
//! bounds scale as 1/amplitude, more noise gives proportionally larger bounds, and at the
//! same alpha excursion a sweep over the band beats a single doublet.

use aero_model::{linearise, research_trim};
use excitation::multisine::{Multisine, Spectrum};
use excitation::{Excitation, Schedule};
use fcs_law::ControlLaw;
use spectral::accuracy::predict;

fn setup() -> (aero_model::LinearModel, ControlLaw) {
    let lin = linearise(&research_trim().unwrap()).unwrap();
    (lin, ControlLaw::Fbw(fcs_law::FbwGains::default()))
}

fn sampled(e: &Excitation, rate: f64, n: usize) -> Vec<f64> {
    e.sample(rate, n)
}

#[test]
fn bounds_scale_inversely_with_the_amplitude_and_linearly_with_the_noise() {
    let (lin, law) = setup();
    let sweep = |a: f64| Excitation::Sweep {
        amplitude: a,
        start_s: 1.0,
        start_rad_s: 1.5,
        end_rad_s: 0.15,
        duration_s: 50.0,
        schedule: Schedule::Linear,
    };
    let (rate, n) = (20.0, 1020);
    let noise = [0.1f64.to_radians(), 0.1f64.to_radians()];
    let p1 = predict(
        &lin,
        &law,
        0.05,
        &sampled(&sweep(0.01), rate, n),
        1.0 / rate,
        noise,
    )
    .unwrap();
    let p2 = predict(
        &lin,
        &law,
        0.05,
        &sampled(&sweep(0.02), rate, n),
        1.0 / rate,
        noise,
    )
    .unwrap();
    let p3 = predict(
        &lin,
        &law,
        0.05,
        &sampled(&sweep(0.01), rate, n),
        1.0 / rate,
        [2.0 * noise[0], 2.0 * noise[1]],
    )
    .unwrap();
    for k in 0..5 {
        let (a, b, c) = (p1.std_error[k].1, p2.std_error[k].1, p3.std_error[k].1);
        assert!((a / b - 2.0).abs() < 1e-3, "{}: {a} {b}", p1.std_error[k].0);
        assert!((c / a - 2.0).abs() < 1e-3, "{}: {a} {c}", p1.std_error[k].0);
    }
    assert!((p2.alpha_excursion_deg / p1.alpha_excursion_deg - 2.0).abs() < 1e-9);
}

#[test]
fn at_equal_alpha_excursion_a_sweep_or_a_multisine_beats_a_doublet() {
    let (lin, law) = setup();
    let (rate, n) = (20.0, 1020);
    let dt = 1.0 / rate;
    let noise = [0.1f64.to_radians(), 0.1f64.to_radians()];
    let inputs: Vec<(&str, Vec<f64>)> = vec![
        (
            "sweep",
            sampled(
                &Excitation::Sweep {
                    amplitude: 0.01,
                    start_s: 1.0,
                    start_rad_s: 1.5,
                    end_rad_s: 0.15,
                    duration_s: 50.0,
                    schedule: Schedule::Linear,
                },
                rate,
                n,
            ),
        ),
        (
            "multisine",
            Multisine::design(0.15, 2.5, 50.0, 0.01, 1, &Spectrum::Flat)
                .unwrap()
                .remove(0)
                .sample(rate, n),
        ),
        (
            "doublet",
            sampled(
                &Excitation::Doublet {
                    amplitude: 0.01,
                    start_s: 1.0,
                    step_s: 2.0,
                },
                rate,
                n,
            ),
        ),
    ];
    // Worst relative bound, scaled to 1 deg of alpha excursion (the bounds are linear in it).
    let mut worst = Vec::new();
    for (name, u) in &inputs {
        let p = predict(&lin, &law, 0.05, u, dt, noise).unwrap();
        let w = p
            .relative_std_error_pct
            .iter()
            .map(|(_, r)| r * p.alpha_excursion_deg)
            .fold(0.0f64, f64::max);
        eprintln!("{name}: worst relative bound at 1 deg alpha {w:.3} %");
        worst.push(w);
    }
    assert!(worst[0] < worst[2] && worst[1] < worst[2], "{worst:?}");
}
