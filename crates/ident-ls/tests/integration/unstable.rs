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
fn auto_decouples_an_unstable_start_exactly_as_forced_decoupling() {
    let m = unstable_record(2);
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let forced = estimate_output_error(
        std::slice::from_ref(&m),
        &spec,
        &OutputErrorOptions {
            stabilise: Stabilise::Decoupling,
            ..Default::default()
        },
    )
    .unwrap();
    let auto = estimate_output_error(
        std::slice::from_ref(&m),
        &spec,
        &OutputErrorOptions::default(),
    )
    .unwrap();
    // Auto decouples here (the start is unstable): the same as forcing it.
    assert_eq!(forced.parameters, auto.parameters);
}
