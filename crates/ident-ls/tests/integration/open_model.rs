//! The open model structure in the library: a model written with expressions and the user's
//! own signal names gives bit-identical estimates to the same model written with the fixed
//! canonical regressors; derived signals and fixed parameters behave as documented.

use ident_ls::expr::Expr;
use ident_ls::{
    estimate, EquationSpec, EstimationSpec, Manoeuvre, NamedExpr, OutputKind, Regressor, Signal,
};
use proptest::prelude::*;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use std::collections::BTreeMap;

/// A noisy pitch equation `qdot = c0 alpha + c1 q + c2 de + c3`, 300 samples at 50 Hz.
fn record(c: [f64; 4], seed: u64) -> Manoeuvre {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let n = 300;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.02).collect();
    let alpha: Vec<f64> = t
        .iter()
        .map(|t| 0.05 + 0.02 * (1.3 * t).sin() + 0.001 * rng.random::<f64>())
        .collect();
    let q: Vec<f64> = t.iter().map(|t| 0.03 * (2.1 * t + 0.4).cos()).collect();
    let de: Vec<f64> = t
        .iter()
        .map(|t| -0.02 + 0.03 * (0.7 * t).sin() + 0.01 * (3.1 * t).cos())
        .collect();
    let qdot: Vec<f64> = (0..n)
        .map(|i| {
            c[0] * alpha[i] + c[1] * q[i] + c[2] * de[i] + c[3] + 0.01 * (rng.random::<f64>() - 0.5)
        })
        .collect();
    let signals = BTreeMap::from([
        (Signal::Alpha, alpha.clone()),
        (Signal::Q, q),
        (Signal::Elevator, de),
        (Signal::Qdot, qdot),
    ]);
    let mut m = Manoeuvre::new("synthetic", t, signals).unwrap();
    // The same alpha under the user's own name.
    m.insert("aoa", alpha).unwrap();
    m
}

fn spec(output: OutputKind, regressors: Vec<Regressor>) -> EstimationSpec {
    EstimationSpec {
        equations: vec![EquationSpec {
            name: "M".into(),
            output,
            regressors,
        }],
        ..Default::default()
    }
}

fn expr(text: &str) -> Regressor {
    Regressor::expression(Expr::parse(text).unwrap(), None)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn an_expression_model_gives_bit_identical_estimates_to_the_canonical_one(
        c0 in -8.0..-1.0f64, c1 in -3.0..-0.5f64, c2 in -9.0..-2.0f64, c3 in -0.5..0.5f64,
        seed in 0u64..1000,
    ) {
        let m = record([c0, c1, c2, c3], seed);
        let canonical = estimate(
            std::slice::from_ref(&m),
            &spec(
                OutputKind::Qdot,
                vec![Regressor::Alpha, Regressor::Q, Regressor::Elevator, Regressor::Bias],
            ),
        )
        .unwrap();
        // The same columns written as expressions of signals under other names: a user's
        // signal (`aoa`), `x*1`, `x + 0`, the constant `1`; the output as an expression.
        let written = estimate(
            std::slice::from_ref(&m),
            &spec(
                OutputKind::Expr(Expr::parse("qdot*1").unwrap()),
                vec![expr("aoa"), expr("q*1"), expr("elevator + 0"), expr("1")],
            ),
        )
        .unwrap();
        prop_assert_eq!(canonical.parameters.len(), written.parameters.len());
        for (a, b) in canonical.parameters.iter().zip(&written.parameters) {
            prop_assert_eq!(a.estimate.to_bits(), b.estimate.to_bits(), "{} vs {}", a.name, b.name);
            prop_assert_eq!(a.std_error.to_bits(), b.std_error.to_bits());
            prop_assert_eq!(a.std_error_colored.to_bits(), b.std_error_colored.to_bits());
        }
        prop_assert_eq!(
            canonical.equations[0].r_squared.to_bits(),
            written.equations[0].r_squared.to_bits()
        );
    }
}

#[test]
fn parameter_names_are_the_canonical_labels_the_signal_names_or_the_expression_text() {
    let m = record([-4.0, -1.5, -6.0, 0.1], 1);
    let est = estimate(
        std::slice::from_ref(&m),
        &spec(
            OutputKind::Qdot,
            vec![
                Regressor::Alpha,
                expr("aoa^2"),
                Regressor::expression(Expr::parse("aoa*elevator").unwrap(), Some("ade".into())),
                Regressor::Elevator,
                Regressor::Bias,
            ],
        ),
    )
    .unwrap();
    let names: Vec<&str> = est.parameters.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["M_alpha", "M_aoa^2", "M_ade", "M_de", "M_0"]);
}

#[test]
fn a_fixed_parameter_is_held_and_the_others_fit_the_rest() {
    let truth = [-4.0, -1.5, -6.0, 0.1];
    let m = record(truth, 2);
    let mut s = spec(
        OutputKind::Qdot,
        vec![
            Regressor::Alpha,
            Regressor::Q,
            Regressor::Elevator,
            Regressor::Bias,
        ],
    );
    s.parameters.fixed.insert("M_q".into(), -1.5);
    let est = estimate(std::slice::from_ref(&m), &s).unwrap();
    let p = est.get("M_q").unwrap();
    assert!(p.fixed && p.estimate == -1.5 && p.std_error.is_nan());
    for (name, want) in [("M_alpha", -4.0), ("M_de", -6.0)] {
        let e = est.get(name).unwrap();
        assert!(!e.fixed);
        assert!(
            (e.estimate - want).abs() < 0.05 * want.abs(),
            "{name} {}",
            e.estimate
        );
    }
    // Fixing a parameter that is not in the model is an error naming it.
    s.parameters.fixed.insert("M_theta".into(), 1.0);
    let err = estimate(std::slice::from_ref(&m), &s)
        .unwrap_err()
        .to_string();
    assert!(err.contains("M_theta"), "{err}");
}

#[test]
fn derived_signals_are_computed_in_order_and_unknown_names_are_errors() {
    let m = record([-4.0, -1.5, -6.0, 0.1], 3);
    let mut s = spec(
        OutputKind::Qdot,
        vec![
            expr("a2"),
            Regressor::Q,
            Regressor::Elevator,
            Regressor::Bias,
        ],
    );
    s.derived = vec![
        NamedExpr {
            name: "a1".into(),
            expr: Expr::parse("aoa * 2").unwrap(),
        },
        NamedExpr {
            name: "a2".into(),
            expr: Expr::parse("a1 / 2").unwrap(),
        },
    ];
    let est = estimate(std::slice::from_ref(&m), &s).unwrap();
    let canonical = estimate(
        std::slice::from_ref(&m),
        &spec(
            OutputKind::Qdot,
            vec![
                Regressor::Alpha,
                Regressor::Q,
                Regressor::Elevator,
                Regressor::Bias,
            ],
        ),
    )
    .unwrap();
    // (x * 2) / 2 == x exactly in binary floating point.
    assert_eq!(
        est.parameters[0].estimate.to_bits(),
        canonical.parameters[0].estimate.to_bits()
    );
    s.derived[0].expr = Expr::parse("vz * 2").unwrap();
    let err = estimate(std::slice::from_ref(&m), &s)
        .unwrap_err()
        .to_string();
    assert!(err.contains("a1") && err.contains("`vz`"), "{err}");
}
