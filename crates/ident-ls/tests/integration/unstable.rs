//! Output error on an unstable airframe flown under a stabilising feedback: the start model
//! is unstable, so the equations are decoupled (Jategaonkar 2015, sec. 9.3); the estimates are
//! near the truth and the warnings say that the identified model is unstable, with its
//! eigenvalues in the estimates.

use ident_ls::output_error::Stabilise;
use ident_ls::{
    estimate_output_error, EstimationSpec, Manoeuvre, OutputErrorOptions, OutputKind, Signal,
};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use std::collections::BTreeMap;

/// `alphadot = q - 0.8 alpha - 0.1 de`, `qdot = 2.0 alpha - 1.5 q - 6 de` (M_alpha > 0:
/// statically unstable, eigenvalues +0.307 and -2.607), flown with
/// `de = pilot + 1.0 alpha_meas + 0.3 q_meas` (closed loop stable).
fn unstable_record(seed: u64) -> Manoeuvre {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (dt, n) = (0.02, 1000);
    let pilot = |t: f64| {
        let a = 0.02;
        let s = |t0: f64, t1: f64| if (t0..t1).contains(&t) { 1.0 } else { 0.0 };
        a * (s(1.0, 4.0) - s(4.0, 6.0) + s(6.0, 7.0) - s(7.0, 8.0) + s(11.0, 12.5) - s(12.5, 14.0))
    };
    let f = |x: [f64; 2], de: f64| {
        [
            x[1] - 0.8 * x[0] - 0.1 * de,
            2.0 * x[0] - 1.5 * x[1] - 6.0 * de,
        ]
    };
    let mut x = [0.0f64; 2];
    let mut sig: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    for i in 0..n {
        let t = i as f64 * dt;
        let am = x[0] + 2e-4 * (rng.random::<f64>() - 0.5);
        let qm = x[1] + 2e-4 * (rng.random::<f64>() - 0.5);
        let de = pilot(t) + 1.0 * am + 0.3 * qm;
        sig.entry(Signal::Alpha).or_default().push(am);
        sig.entry(Signal::Q).or_default().push(qm);
        sig.entry(Signal::Elevator).or_default().push(de);
        // Ten RK4 sub-steps per sample, the elevator held: a near-continuous truth.
        let h = dt / 10.0;
        for _ in 0..10 {
            let k1 = f(x, de);
            let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]], de);
            let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]], de);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]], de);
            for r in 0..2 {
                x[r] += h / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
            }
        }
    }
    Manoeuvre::new("unstable", (0..n).map(|i| i as f64 * dt).collect(), sig).unwrap()
}

#[test]
fn an_unstable_airframe_is_fitted_with_decoupled_equations_and_reported_unstable() {
    let m = unstable_record(1);
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let est = estimate_output_error(
        std::slice::from_ref(&m),
        &spec,
        &OutputErrorOptions::default(),
    )
    .unwrap();
    for (name, truth) in [
        ("Z_alpha", -0.8),
        ("M_alpha", 2.0),
        ("M_q", -1.5),
        ("M_de", -6.0),
    ] {
        let e = est.get(name).unwrap().estimate;
        assert!(
            (e - truth).abs() < 0.1 * truth.abs(),
            "{name} = {e}, truth {truth}"
        );
    }
    let w = est.warnings.join("\n");
    assert!(
        w.contains("start model is unstable") && w.contains("decoupled"),
        "{w}"
    );
    assert!(w.contains("identified model is unstable"), "{w}");
    // One eigenvalue in the right half plane, about +0.3 (truth: 0.307).
    let positive: Vec<_> = est.eigenvalues.iter().filter(|e| e[0] > 0.0).collect();
    assert_eq!(positive.len(), 1, "{:?}", est.eigenvalues);
    assert!(
        (positive[0][0] - 0.307).abs() < 0.03,
        "{:?}",
        est.eigenvalues
    );
}

#[test]
fn auto_refines_the_decoupled_estimates_with_the_coupled_model_and_lands_closer_to_the_truth() {
    let m = unstable_record(2);
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let hold = ident_ls::output_error::InputInterpolation::Hold;
    let forced = estimate_output_error(
        std::slice::from_ref(&m),
        &spec,
        &OutputErrorOptions {
            stabilise: Stabilise::Decoupling,
            input_interpolation: hold,
            ..Default::default()
        },
    )
    .unwrap();
    let auto = estimate_output_error(
        std::slice::from_ref(&m),
        &spec,
        &OutputErrorOptions {
            input_interpolation: hold,
            ..Default::default()
        },
    )
    .unwrap();
    let w = auto.warnings.join("\n");
    assert!(
        w.contains("decoupled") && w.contains("refined with the coupled model"),
        "{w}"
    );
    // Decoupling feeds the measured states' noise in as inputs (an errors-in-variables
    // bias); the coupled refinement removes it.
    let (e_forced, _) = worst_error(&forced);
    let (e_auto, name) = worst_error(&auto);
    assert!(
        e_auto < e_forced && e_auto < 0.02,
        "auto: {name} off by {:.2} %, forced decoupling {:.2} %",
        100.0 * e_auto,
        100.0 * e_forced
    );
}

const TRUTH: [(&str, f64); 4] = [
    ("Z_alpha", -0.8),
    ("M_alpha", 2.0),
    ("M_q", -1.5),
    ("M_de", -6.0),
];

/// The largest relative error of the four derivatives against [`TRUTH`], and its name.
fn worst_error(est: &ident_ls::Estimates) -> (f64, &'static str) {
    TRUTH
        .iter()
        .map(|(n, t)| ((est.get(n).unwrap().estimate - t).abs() / t.abs(), *n))
        .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a })
}

/// The largest error of the four derivatives in coloured-residual standard errors.
fn worst_in_std_errors(est: &ident_ls::Estimates) -> (f64, &'static str) {
    TRUTH
        .iter()
        .map(|(n, t)| {
            let p = est.get(n).unwrap();
            ((p.estimate - t).abs() / p.std_error_colored, *n)
        })
        .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a })
}

#[test]
fn feedback_stabilised_output_error_fits_an_unstable_airframe_and_names_its_gain() {
    let m = unstable_record(3);
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let est = estimate_output_error(
        std::slice::from_ref(&m),
        &spec,
        &OutputErrorOptions {
            stabilise: Stabilise::Feedback,
            feedback_gain_per_s: Some(2.0),
            ..Default::default()
        },
    )
    .unwrap();
    let (worst, name) = worst_error(&est);
    assert!(worst < 0.1, "{name} off by {:.1} %", 100.0 * worst);
    let w = est.warnings.join("\n");
    assert!(
        w.contains("identified model is unstable") && w.contains("gain 2.0000 1/s"),
        "{w}"
    );
}

#[test]
fn feedback_gain_outside_its_range_is_an_error() {
    let m = unstable_record(3);
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let err = estimate_output_error(
        std::slice::from_ref(&m),
        &spec,
        &OutputErrorOptions {
            stabilise: Stabilise::Feedback,
            feedback_gain_per_s: Some(-1.0),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("feedback_gain_per_s"), "{err}");
}

/// Planted poor starts (a stable start with M_alpha of the wrong sign, the damping and
/// control power far off): whatever each returns, it is either the truth (within 5 % or 4
/// coloured standard errors) or the warnings say why it may not be.
#[test]
fn a_poor_start_on_an_unstable_airframe_never_gives_a_silent_wrong_model() {
    let m = unstable_record(4);
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let starts: [&[(&str, f64)]; 3] = [
        &[
            ("M_alpha", -4.0),
            ("M_q", -0.5),
            ("Z_alpha", -2.0),
            ("M_de", -2.0),
        ],
        &[
            ("M_alpha", 0.5),
            ("M_q", -4.0),
            ("Z_alpha", -0.1),
            ("M_de", -12.0),
        ],
        &[
            ("M_alpha", -20.0),
            ("M_q", -10.0),
            ("Z_alpha", -5.0),
            ("M_de", -1.0),
        ],
    ];
    for (i, start) in starts.iter().enumerate() {
        for stabilise in [Stabilise::Auto, Stabilise::Off, Stabilise::Decoupling] {
            let opts = OutputErrorOptions {
                start: start.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
                // The record holds the elevator over each sample.
                input_interpolation: ident_ls::output_error::InputInterpolation::Hold,
                stabilise,
                ..Default::default()
            };
            match estimate_output_error(std::slice::from_ref(&m), &spec, &opts) {
                Err(e) => println!("start {i} {stabilise:?}: error {e}"),
                Ok(est) => {
                    let (worst, name) = worst_error(&est);
                    let (sigmas, sname) = worst_in_std_errors(&est);
                    println!(
                        "start {i} {stabilise:?}: worst {name} {:.2} %, {sname} {sigmas:.1} sigma, warnings {:?}",
                        100.0 * worst,
                        est.warnings
                    );
                    if worst > 0.05 && sigmas > 4.0 {
                        let w = est.warnings.join("\n");
                        assert!(
                            w.contains("different models") || w.contains("wrong local minimum"),
                            "start {i} {stabilise:?}: {name} off by {:.1} % with warnings: {w}",
                            100.0 * worst
                        );
                    }
                }
            }
        }
    }
}

/// The record holds the elevator over each sample (it jumps at every sample under the
/// feedback): sample-aligned equation error sees a half-sample input delay, mid-sample
/// equation error (`held_inputs`) does not.
#[test]
fn equation_error_at_mid_samples_removes_the_bias_of_a_held_elevator() {
    let m = unstable_record(5);
    let mut spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let aligned = ident_ls::estimate(std::slice::from_ref(&m), &spec).unwrap();
    spec.settings.held_inputs = vec!["elevator".into()];
    let mid = ident_ls::estimate(std::slice::from_ref(&m), &spec).unwrap();
    let (e_aligned, n_aligned) = worst_error(&aligned);
    let (e_mid, n_mid) = worst_error(&mid);
    println!(
        "sample-aligned: {n_aligned} {:.2} %, mid-sample: {n_mid} {:.3} %",
        100.0 * e_aligned,
        100.0 * e_mid
    );
    assert!(
        e_mid < 0.01,
        "mid-sample: {n_mid} off by {:.2} %",
        100.0 * e_mid
    );
    assert!(e_mid < 0.25 * e_aligned, "{e_mid} vs {e_aligned}");
    // One sample fewer: the regression is made between samples.
    assert_eq!(mid.equations[0].samples + 1, aligned.equations[0].samples);
    // A held name that is no signal is an error naming it.
    spec.settings.held_inputs = vec!["stick".into()];
    let err = ident_ls::estimate(std::slice::from_ref(&m), &spec).unwrap_err();
    assert!(err.to_string().contains("`stick`"), "{err}");
}
