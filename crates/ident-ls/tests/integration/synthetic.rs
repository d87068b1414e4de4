//! Noise-free synthetic data from exact simulations of linear models: exact recovery,
//! the assembled linear model, collinearity errors and warnings.

use aero_model::{linearise, modes, Derivatives, LinearModel, Output};
use faer::Mat;
use ident_ls::{
    estimate, least_squares, EquationSpec, EstimationSpec, IdentError, Manoeuvre, OutputKind,
    ReferenceCondition, Regressor, Signal,
};
use proptest::prelude::*;
use std::collections::BTreeMap;

const DT: f64 = 0.02;

/// A rich elevator input: 3-2-1-1 plus two sines, about `de0`.
fn elevator(n: usize, amp: f64, seed: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 * DT;
            let step = match (t / 1.5) as usize {
                0..=2 => 1.0,
                3..=4 => -1.0,
                5 => 1.0,
                6 => -1.0,
                _ => 0.0,
            };
            amp * (step + 0.5 * (0.9 * t + seed).sin() + 0.3 * (2.7 * t + 2.0 * seed).sin())
        })
        .collect()
}

struct Record {
    manoeuvre: Manoeuvre,
}

/// Simulates `lin` exactly; signals are absolute (`y_ref` + deviations, elevator `de0` + du);
/// `vdot`, `alphadot`, `qdot` are `A x + B u` at the samples (exact).
fn simulate(lin: &LinearModel, de0: f64, du: &[f64]) -> Record {
    let resp = lin.simulate(DT, [0.0; 4], du);
    let n = du.len();
    let t: Vec<f64> = (0..n).map(|i| i as f64 * DT).collect();
    let mut sig: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    let chans = [
        (Signal::Airspeed, Output::Airspeed),
        (Signal::Alpha, Output::Alpha),
        (Signal::Q, Output::Q),
        (Signal::Theta, Output::Theta),
        (Signal::Axk, Output::Axk),
        (Signal::Az, Output::Az),
    ];
    for (s, o) in chans {
        let y0 = lin.y_ref[o.index()];
        sig.insert(s, resp.channel(o).iter().map(|v| y0 + v).collect());
    }
    sig.insert(Signal::Elevator, du.iter().map(|u| de0 + u).collect());
    for (s, row) in [(Signal::Vdot, 0), (Signal::Alphadot, 1), (Signal::Qdot, 2)] {
        let v = resp
            .states
            .iter()
            .zip(du)
            .map(|(x, u)| (0..4).map(|j| lin.a[row][j] * x[j]).sum::<f64>() + lin.b[row] * u)
            .collect();
        sig.insert(s, v);
    }
    Record {
        manoeuvre: Manoeuvre::new("simulated", t, sig).unwrap(),
    }
}

fn eq(name: &str, output: OutputKind, regs: &[Regressor]) -> EquationSpec {
    EquationSpec {
        name: name.into(),
        output,
        regressors: regs.to_vec(),
    }
}

use Regressor::{Airspeed as V, Alpha, Bias, Elevator as De, Theta, Q};

fn rel_close(est: f64, truth: f64, tol: f64) -> bool {
    (est - truth).abs() <= tol * truth.abs()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Random stable 4-state models: every parameter (biases included) to 1e-6 relative.
    #[test]
    fn noise_free_recovery(
        x_v in -0.05f64..-0.01, x_alpha in 2.0f64..8.0, x_theta in -9.8f64..-9.0, x_de in 0.1f64..1.0,
        z_v in -0.005f64..-0.001, z_alpha in -1.5f64..-0.3, z_q in -0.1f64..-0.01, z_de in -0.2f64..-0.02,
        m_v in 0.001f64..0.005, m_alpha in -5.0f64..-0.3, m_q in -3.0f64..-0.5, m_de in -6.0f64..-0.5,
        v0 in 60.0f64..250.0, alpha0 in 0.01f64..0.1, theta0 in 0.0f64..0.1, de0 in -0.1f64..-0.01,
        amp in 0.01f64..0.05, seed in 0.0f64..6.0,
    ) {
        let d = Derivatives {
            x_v, x_alpha, x_q: 0.0, x_theta, x_de,
            z_v, z_alpha, z_q, z_theta: 0.0, z_de,
            m_v, m_alpha, m_q, m_theta: 0.0, m_de,
        };
        let mut lin = LinearModel::from_derivatives(&d, v0);
        let md = modes(&lin.a);
        prop_assume!(md.is_ok());
        let md = md.unwrap();
        let stable = [md.short_period, md.phugoid]
            .iter()
            .all(|m| m.eigenvalues.iter().all(|(re, _)| *re < 0.0));
        prop_assume!(stable);
        lin.y_ref[Output::Alpha.index()] = alpha0;
        lin.y_ref[Output::Theta.index()] = theta0;
        let du = elevator(2000, amp, seed);
        let rec = simulate(&lin, de0, &du);
        let spec = EstimationSpec {
            equations: vec![
                eq("X", OutputKind::Vdot, &[V, Alpha, Theta, De, Bias]),
                eq("Z", OutputKind::Alphadot, &[V, Alpha, Q, De, Bias]),
                eq("M", OutputKind::Qdot, &[V, Alpha, Q, De, Bias]),
            ],
            airspeed_ref_mps: Some(v0),
            aircraft: None,
            differentiation: Default::default(),
            ..Default::default()
        };
        let est = estimate(&[rec.manoeuvre], &spec).unwrap();
        let truth = [
            ("X_V", x_v), ("X_alpha", x_alpha), ("X_theta", x_theta), ("X_de", x_de),
            ("X_0", -(x_alpha * alpha0 + x_theta * theta0 + x_de * de0)),
            ("Z_V", z_v), ("Z_alpha", z_alpha), ("Z_q", z_q), ("Z_de", z_de),
            ("Z_0", -(z_alpha * alpha0 + z_de * de0)),
            ("M_V", m_v), ("M_alpha", m_alpha), ("M_q", m_q), ("M_de", m_de),
            ("M_0", -(m_alpha * alpha0 + m_de * de0)),
        ];
        for (name, t) in truth {
            let e = est.get(name).unwrap().estimate;
            prop_assert!(rel_close(e, t, 1e-6), "{}: {} vs {}", name, e, t);
        }
        for f in &est.equations {
            prop_assert!(f.r_squared > 1.0 - 1e-12);
        }
    }
}

fn airliner() -> (aero_model::Trim, LinearModel) {
    let t = aero_model::research_trim().unwrap();
    let lin = linearise(&t).unwrap();
    (t, lin)
}

fn reference(t: &aero_model::Trim) -> ReferenceCondition {
    ReferenceCondition {
        airspeed_mps: t.state.airspeed_mps,
        flight_path_rad: t.condition.flight_path_rad,
        alpha_rad: t.state.alpha_rad,
        az_mps2: t.evaluation.az_mps2,
        axk_mps2: t.evaluation.axk_mps2,
        mean_chord_m: None,
        qbar_pa: None,
        mass: None,
        elevator_rad: Some(t.elevator_rad),
    }
}

#[test]
fn research_airliner_linear_model_round_trip() {
    let (t, lin) = airliner();
    let du = elevator(3000, 0.02, 0.4);
    let rec = simulate(&lin, t.elevator_rad, &du);
    let all = [V, Alpha, Q, Theta, De, Bias];
    let spec = EstimationSpec {
        equations: vec![
            eq("X", OutputKind::Axk, &all),
            eq("Z", OutputKind::Alphadot, &all),
            eq("M", OutputKind::Qdot, &all),
        ],
        airspeed_ref_mps: Some(68.0),
        aircraft: None,
        differentiation: Default::default(),
        ..Default::default()
    };
    let est = estimate(std::slice::from_ref(&rec.manoeuvre), &spec).unwrap();
    let (model, notes) = est.to_linear_model_with_notes(&reference(&t)).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                (model.a[i][j] - lin.a[i][j]).abs() < 1e-6,
                "A[{i}][{j}] {} vs {}",
                model.a[i][j],
                lin.a[i][j]
            );
        }
        assert!((model.b[i] - lin.b[i]).abs() < 1e-6, "B[{i}]");
    }
    // The axk output row comes straight from the X regression.
    let k = Output::Axk.index();
    for j in 0..4 {
        assert!((model.c[k][j] - lin.c[k][j]).abs() < 1e-6, "C[axk][{j}]");
    }
    assert!((model.d[k] - lin.d[k]).abs() < 1e-6);
    assert!((model.y_ref[k] - lin.y_ref[k]).abs() < 1e-9);
    assert!((model.y_ref[Output::Az.index()] - lin.y_ref[Output::Az.index()]).abs() < 1e-9);
    // The derivatives by name.
    let d_est = model.derivatives();
    let d_true = lin.derivatives();
    for (name, v) in d_true.named() {
        assert!((d_est.get(name).unwrap() - v).abs() < 1e-6, "{name}");
    }
    // Z_q reported by the alphadot equation is A[1][2] - 1.
    assert!((est.get("Z_q").unwrap().estimate - d_true.z_q).abs() < 1e-6);
}

#[test]
fn az_over_v0_recovers_the_az_output_row() {
    let (t, lin) = airliner();
    let du = elevator(3000, 0.02, 1.1);
    let rec = simulate(&lin, t.elevator_rad, &du);
    let all = [V, Alpha, Q, Theta, De, Bias];
    let spec = EstimationSpec {
        equations: vec![
            eq("X", OutputKind::Axk, &all),
            eq("Z", OutputKind::AzOverV0, &all),
            eq("M", OutputKind::Qdot, &all),
        ],
        airspeed_ref_mps: None, // the mean airspeed
        aircraft: None,
        differentiation: Default::default(),
        ..Default::default()
    };
    let est = estimate(std::slice::from_ref(&rec.manoeuvre), &spec).unwrap();
    let mean_v = rec
        .manoeuvre
        .signal(Signal::Airspeed)
        .unwrap()
        .iter()
        .sum::<f64>()
        / rec.manoeuvre.len() as f64;
    assert!((est.airspeed_ref_mps - mean_v).abs() < 1e-12);
    // Z_de (az/V0 per rad) times V0 is the D entry of az.
    let v0 = est.airspeed_ref_mps;
    let z_de = est.get("Z_de").unwrap().estimate;
    assert!(rel_close(z_de * v0, lin.d[Output::Az.index()], 1e-6));
    let mut r = reference(&t);
    r.airspeed_mps = v0;
    let model = est.to_linear_model(&r).unwrap();
    let k = Output::Az.index();
    for j in 0..4 {
        let tol = 1e-6 * lin.c[k].iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(
            (model.c[k][j] - lin.c[k][j]).abs() < tol,
            "C[az][{j}]: {} vs {}",
            model.c[k][j],
            lin.c[k][j]
        );
    }
    assert!(rel_close(model.d[k], lin.d[k], 1e-6));
    let nz = Output::Nz.index();
    assert!(rel_close(model.c[nz][1], lin.c[nz][1], 1e-6));
    // The alpha row from body az is close to (not exactly) the wind-axis truth.
    assert!(
        rel_close(model.a[1][1], lin.a[1][1], 0.05),
        "{} vs {}",
        model.a[1][1],
        lin.a[1][1]
    );
    assert!(
        rel_close(model.b[1], lin.b[1], 0.1),
        "{} vs {}",
        model.b[1],
        lin.b[1]
    );
}

#[test]
fn missing_equation_gives_zero_row_and_note() {
    let (t, lin) = airliner();
    let du = elevator(1500, 0.02, 0.2);
    let rec = simulate(&lin, t.elevator_rad, &du);
    let spec = EstimationSpec {
        equations: vec![eq("M", OutputKind::Qdot, &[Alpha, Q, De, Bias])],
        airspeed_ref_mps: None,
        aircraft: None,
        differentiation: Default::default(),
        ..Default::default()
    };
    let est = estimate(&[rec.manoeuvre], &spec).unwrap();
    let (m, notes) = est.to_linear_model_with_notes(&reference(&t)).unwrap();
    assert_eq!(m.a[0], [0.0; 4]);
    assert_eq!(m.a[1], [0.0, 0.0, 1.0, 0.0]);
    assert_eq!(m.a[3], [0.0, 0.0, 1.0, 0.0]);
    assert!(notes.iter().any(|n| n.contains("no X equation")));
    assert!(notes.iter().any(|n| n.contains("no Z equation")));
    assert!(notes.iter().any(|n| n.contains("M_V")));
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn exactly_collinear_is_an_error_naming_the_regressors() {
    let n = 200;
    let alpha: Vec<f64> = (0..n).map(|i| (i as f64 * 0.05).sin()).collect();
    let q: Vec<f64> = (0..n).map(|i| (i as f64 * 0.13).cos()).collect();
    let h = Mat::<f64>::from_fn(n, 4, |i, j| match j {
        0 => alpha[i],
        1 => q[i],
        2 => 2.0 * alpha[i] - 0.5 * q[i],
        _ => 1.0,
    });
    let z: Vec<f64> = (0..n).map(|i| alpha[i] + q[i]).collect();
    let err =
        least_squares(h.as_ref(), &z, &names(&["M_alpha", "M_q", "M_de", "M_0"])).unwrap_err();
    match &err {
        IdentError::Collinear { regressors, .. } => {
            assert_eq!(regressors, &names(&["M_alpha", "M_q", "M_de"]));
        }
        e => panic!("{e}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("M_alpha, M_q, M_de") && msg.contains("collinear"),
        "{msg}"
    );
    // A zero column, and a constant column next to the bias.
    let h0 = Mat::<f64>::from_fn(n, 2, |i, j| if j == 0 { alpha[i] } else { 0.0 });
    let e0 = least_squares(h0.as_ref(), &z, &names(&["a", "b"])).unwrap_err();
    assert!(
        e0.to_string().contains("regressors b are collinear"),
        "{e0}"
    );
    let hc = Mat::<f64>::from_fn(n, 3, |i, j| [alpha[i], 0.3, 1.0][j]);
    let ec = least_squares(hc.as_ref(), &z, &names(&["a", "de", "0"])).unwrap_err();
    assert!(ec.to_string().contains("de, 0"), "{ec}");
}

#[test]
fn too_few_samples_is_an_error_naming_the_regressors() {
    let h = Mat::<f64>::from_fn(3, 3, |i, j| {
        ((i + 1) * (j + 2)) as f64 + (i * i) as f64 * j as f64
    });
    let e = least_squares(
        h.as_ref(),
        &[1.0, 2.0, 3.0],
        &names(&["Z_alpha", "Z_de", "Z_0"]),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, IdentError::TooFewSamples { samples: 3, .. }));
    assert!(msg.contains("Z_alpha, Z_de, Z_0"), "{msg}");
}

#[test]
fn near_collinear_gives_a_warning_with_numbers() {
    let (t, lin) = airliner();
    let du = elevator(2000, 0.02, 0.7);
    let mut rec = simulate(&lin, t.elevator_rad, &du);
    // Make the elevator almost a feedback of alpha and q (a closed loop), plus a little
    // independent excitation.
    let m = &mut rec.manoeuvre;
    let alpha = m.signal(Signal::Alpha).unwrap().to_vec();
    let q = m.signal(Signal::Q).unwrap().to_vec();
    let de: Vec<f64> = (0..alpha.len())
        .map(|i| 3.0 * alpha[i] + 1.5 * q[i] + 1e-4 * (i as f64 * 0.37).sin())
        .collect();
    let qdot: Vec<f64> = (0..alpha.len())
        .map(|i| -2.0 * alpha[i] - q[i] - 1.0 * de[i])
        .collect();
    m.signals.insert(Signal::Elevator, de);
    m.signals.insert(Signal::Qdot, qdot);
    let spec = EstimationSpec {
        equations: vec![eq("M", OutputKind::Qdot, &[Alpha, Q, De, Bias])],
        airspeed_ref_mps: None,
        aircraft: None,
        differentiation: Default::default(),
        ..Default::default()
    };
    let est = estimate(&[rec.manoeuvre], &spec).unwrap();
    let fit = est.equation("M").unwrap();
    assert!(fit.condition_number > 100.0);
    assert!(fit.max_vif > 10.0);
    let w = est
        .warnings
        .iter()
        .find(|w| w.contains("nearly collinear"))
        .expect("a warning");
    assert!(w.contains("M_de") && w.contains("VIF"), "{w}");
    assert!(w.contains(&format!("{:.1}", fit.condition_number)), "{w}");
    // Still noise-free, so the answer is still right.
    assert!((est.get("M_de").unwrap().estimate + 1.0).abs() < 1e-6);
}

#[test]
fn stacked_manoeuvres_and_missing_signal_errors() {
    let (t, lin) = airliner();
    let a = simulate(&lin, t.elevator_rad, &elevator(800, 0.02, 0.1)).manoeuvre;
    let mut b = simulate(&lin, t.elevator_rad, &elevator(900, 0.015, 2.0)).manoeuvre;
    let spec = EstimationSpec {
        equations: vec![eq("M", OutputKind::Qdot, &[V, Alpha, Q, Theta, De, Bias])],
        airspeed_ref_mps: Some(68.0),
        aircraft: None,
        differentiation: Default::default(),
        ..Default::default()
    };
    let est = estimate(&[a.clone(), b.clone()], &spec).unwrap();
    assert_eq!(est.equation("M").unwrap().samples, 1700);
    assert!((est.get("M_alpha").unwrap().estimate - lin.a[2][1]).abs() < 1e-6);
    b.name = "second".into();
    b.signals.remove(&Signal::Elevator);
    let e = estimate(&[a, b], &spec).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("`second`") && msg.contains("elevator") && msg.contains("`M`"),
        "{msg}"
    );
}

#[test]
fn expression_terms_enter_the_linear_model_as_their_tangent_at_the_reference() {
    // qdot = m_a alpha + m_a2 alpha^2 + m_ade alpha*de + m_h max(alpha - k, 0) + m_q q
    //        + m_de de + m_0, exactly, over the states of a simulated record; the assembled
    // model's M row is the tangent at (alpha0, de0).
    let (t, lin) = airliner();
    let du = elevator(3000, 0.02, 0.7);
    let mut rec = simulate(&lin, t.elevator_rad, &du);
    let (m_a, m_a2, m_ade, m_h, m_q, m_de, m_0) = (-1.1, -0.6, 2.5, -0.4, -0.9, -1.7, 0.03);
    let (alpha0, de0) = (t.state.alpha_rad, t.elevator_rad);
    let knot = alpha0 - 0.01;
    let m = &rec.manoeuvre;
    let (a, q, de) = (
        m.signal(Signal::Alpha).unwrap().to_vec(),
        m.signal(Signal::Q).unwrap().to_vec(),
        m.signal(Signal::Elevator).unwrap().to_vec(),
    );
    let qdot: Vec<f64> = (0..a.len())
        .map(|i| {
            m_a * a[i]
                + m_a2 * a[i] * a[i]
                + m_ade * a[i] * de[i]
                + m_h * (a[i] - knot).max(0.0)
                + m_q * q[i]
                + m_de * de[i]
                + m_0
        })
        .collect();
    rec.manoeuvre.insert("qdot", qdot).unwrap();
    let hinge = format!("max(alpha - {knot}, 0)");
    let regs: Vec<Regressor> = [
        "alpha",
        "alpha^2",
        "alpha*elevator",
        &hinge,
        "q",
        "elevator",
        "bias",
    ]
    .iter()
    .map(|s| Regressor::parse(s).unwrap())
    .collect();
    let spec = EstimationSpec {
        equations: vec![eq("M", OutputKind::Qdot, &regs)],
        airspeed_ref_mps: Some(68.0),
        ..Default::default()
    };
    let est = estimate(std::slice::from_ref(&rec.manoeuvre), &spec).unwrap();
    let (model, notes) = est.to_linear_model_with_notes(&reference(&t)).unwrap();
    assert!(
        notes
            .iter()
            .all(|n| !n.starts_with("M_") || n.contains("not estimated")),
        "{notes:?}"
    );
    // The slopes the expression terms bend (M_alpha, M_de) are warned about, the others not.
    let warned = est.tangent_warnings(&reference(&t));
    for name in ["M_alpha", "M_de"] {
        assert!(
            warned.iter().any(|w| w.starts_with(&format!("{name}: "))),
            "{name}: {warned:?}"
        );
    }
    assert!(!warned.iter().any(|w| w.starts_with("M_q")), "{warned:?}");
    let want_a = m_a + 2.0 * m_a2 * alpha0 + m_ade * de0 + m_h;
    let want_b = m_de + m_ade * alpha0;
    assert!(
        rel_close(model.a[2][1], want_a, 1e-7),
        "{} vs {want_a}",
        model.a[2][1]
    );
    assert!(
        rel_close(model.b[2], want_b, 1e-7),
        "{} vs {want_b}",
        model.b[2]
    );
    assert!(rel_close(model.a[2][2], m_q, 1e-7));

    // Without the reference elevator the elevator terms cannot be linearised: left out, with
    // a note naming the parameter.
    let mut r = reference(&t);
    r.elevator_rad = None;
    let (model, notes) = est.to_linear_model_with_notes(&r).unwrap();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("M_alpha*elevator") && n.contains("reference value of `elevator`")),
        "{notes:?}"
    );
    assert!(rel_close(
        model.a[2][1],
        m_a + 2.0 * m_a2 * alpha0 + m_h,
        1e-7
    ));
}

/// A record of the default airliner's linear model with deterministic, coloured "noise" on
/// the derivative outputs (so that the coloured-residual sums take their FFT path).
fn noisy_airliner_record(n: usize) -> (Manoeuvre, f64) {
    let lin = linearise(&aero_model::research_trim().unwrap()).unwrap();
    let v0 = lin.y_ref[Output::Airspeed.index()];
    let du = elevator(n, 0.02, 1.3);
    let mut rec = simulate(&lin, -0.03, &du).manoeuvre;
    for (k, s) in [Signal::Vdot, Signal::Alphadot, Signal::Qdot]
        .into_iter()
        .enumerate()
    {
        let v = rec.signals.get_mut(&s).unwrap();
        let mut e = 0.0;
        for (i, x) in v.iter_mut().enumerate() {
            let white = ((i as f64 * 12.9898 + k as f64 * 78.233).sin() * 43_758.545).fract();
            e = 0.95 * e + 1e-3 * (white - 0.5);
            *x += e;
        }
    }
    (rec, v0)
}

#[test]
fn equations_on_one_regressor_matrix_get_the_solutions_they_get_alone() {
    shared_equations_match_alone(3000);
}

#[test]
fn equations_on_one_long_regressor_matrix_factorised_in_blocks_get_the_solutions_they_get_alone() {
    // past the one-sweep limit of the QR (2^16 rows) and the one-transform limit of the lag
    // sums: both in blocks
    shared_equations_match_alone(70_000);
}

fn shared_equations_match_alone(n: usize) {
    let (rec, v0) = noisy_airliner_record(n);
    let equations = vec![
        eq("X", OutputKind::Vdot, &[V, Alpha, Theta, De, Bias]),
        eq("Z", OutputKind::Alphadot, &[V, Alpha, Q, De, Bias]),
        eq("M", OutputKind::Qdot, &[V, Alpha, Q, De, Bias]),
        eq("Mq", OutputKind::Qdot, &[Alpha, Q, De, Bias]),
        eq("Z2", OutputKind::Vdot, &[V, Alpha, Q, De, Bias]),
    ];
    let spec = |eqs: Vec<EquationSpec>| EstimationSpec {
        equations: eqs,
        airspeed_ref_mps: Some(v0),
        ..Default::default()
    };
    let together = estimate(std::slice::from_ref(&rec), &spec(equations.clone())).unwrap();
    for (i, e) in equations.iter().enumerate() {
        let alone = estimate(std::slice::from_ref(&rec), &spec(vec![e.clone()])).unwrap();
        // every field, every bit (Debug prints the shortest round-trip form of each f64)
        assert_eq!(
            format!("{:?}", together.solutions[i]),
            format!("{:?}", alone.solutions[0]),
            "equation {}",
            e.name
        );
        assert!(
            together.solutions[i].max_lag > 12,
            "the FFT path of the lag sums"
        );
    }
}

#[test]
fn a_failure_on_shared_regressors_names_the_first_equation_and_an_outputs_own_failure_its_own() {
    let (mut rec, v0) = noisy_airliner_record(600);
    let spec = EstimationSpec {
        equations: vec![
            eq("Z", OutputKind::Alphadot, &[V, Alpha, Q, De, Bias]),
            eq("M", OutputKind::Qdot, &[V, Alpha, Q, De, Bias]),
        ],
        airspeed_ref_mps: Some(v0),
        ..Default::default()
    };
    // the shared regressor q is all zero: the first equation's error, as when solved alone
    let mut flat = rec.clone();
    flat.signals.insert(Signal::Q, vec![0.0; 600]);
    let e = estimate(&[flat], &spec).unwrap_err().to_string();
    assert!(e.contains("`Z`") && !e.contains("`M`"), "{e}");
    // only M's output is unusable: M's error
    rec.signals.get_mut(&Signal::Qdot).unwrap()[100] = f64::NAN;
    let e = estimate(&[rec], &spec).unwrap_err();
    let alone = estimate(
        &[noisy_airliner_record(600).0].map(|mut m| {
            m.signals.get_mut(&Signal::Qdot).unwrap()[100] = f64::NAN;
            m
        }),
        &EstimationSpec {
            equations: vec![spec.equations[1].clone()],
            ..spec.clone()
        },
    )
    .unwrap_err();
    assert_eq!(e.to_string(), alone.to_string());
}

#[test]
fn a_long_regression_factorised_in_row_blocks_solves_as_one_householder_sweep_of_the_whole() {
    use ident_ls::faer::linalg::solvers::SolveLstsq;
    use ident_ls::faer::Mat;
    use ident_ls::least_squares;
    // 100 000 rows (past the one-sweep limit of 2^16), columns of very different scales, a
    // bias, noisy output
    let n = 100_000;
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut noise = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let h = Mat::<f64>::from_fn(n, 4, |i, j| {
        let t = i as f64 * 0.01;
        match j {
            0 => 1e3 * (0.37 * t).sin(),
            1 => 1e-3 * (1.3 * t).cos() + 1e-4 * (0.05 * t).sin(),
            2 => (0.11 * t).sin() * (2.9 * t).cos(),
            _ => 1.0,
        }
    });
    let theta = [2e-3, -7e2, 3.5, 0.25];
    let z: Vec<f64> = (0..n)
        .map(|i| (0..4).map(|j| h[(i, j)] * theta[j]).sum::<f64>() + 0.1 * noise())
        .collect();
    let names: Vec<String> = ["a", "b", "c", "bias"].map(String::from).to_vec();
    let sol = least_squares(h.as_ref(), &z, &names).unwrap();
    // reference: faer's own (blocked) Householder QR of the whole matrix
    let zm = Mat::<f64>::from_fn(n, 1, |i, _| z[i]);
    let reference = h.qr().solve_lstsq(&zm);
    for j in 0..4 {
        let (got, want) = (sol.theta[j], reference[(j, 0)]);
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "theta[{j}] {got} vs {want}"
        );
        // the estimate is within a few standard errors of the truth: the covariance is right
        assert!(
            (got - theta[j]).abs() < 5.0 * sol.std_error[j],
            "theta[{j}] {got} vs {} +- {}",
            theta[j],
            sol.std_error[j]
        );
    }
    let r: Vec<f64> = (0..n)
        .map(|i| z[i] - (0..4).map(|j| h[(i, j)] * reference[(j, 0)]).sum::<f64>())
        .collect();
    let rss: f64 = r.iter().map(|v| v * v).sum();
    let rss_got: f64 = sol.residuals.iter().map(|v| v * v).sum();
    assert!((rss_got - rss).abs() <= 1e-9 * rss, "{rss_got} vs {rss}");
}
