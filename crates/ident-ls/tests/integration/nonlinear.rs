//! The nonlinear output-error engine over expression models
//! (`ident_ls::output_error::nonlinear`): a simulated nonlinear short period in w-form is
//! recovered, the ATTAS short period agrees with the linear engine, fixed parameters, bounds
//! and observations behave, and bad models are refused naming the offending name.

use ident_ls::expr::Expr;
use ident_ls::output_error::nonlinear::{
    output_error_nonlinear, NlEquation, NlFit, NlInitialStates, NlModel, NlOptions, NlRecord,
    NlTerm,
};
use ident_ls::{
    output_error, EstimationSpec, IdentError, InitialState, OutputErrorOptions, OutputKind, Signal,
};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;

use crate::support::attas_manoeuvres;

/// Airspeed of the w-form short period, m/s.
const U0: f64 = 100.0;

/// (name, true value) of `Z = Z_w w + Z_de de + Z_0`, `M = M_w w + M_q q + M_de de + M_ww w^2
/// + M_0`; trim near w = 4 m/s, q = 0 at de = 0.
const TRUTH: [(&str, f64); 8] = [
    ("Z_w", -1.2),
    ("Z_de", -10.0),
    ("Z_0", 4.8),
    ("M_w", -0.05),
    ("M_q", -2.0),
    ("M_de", -7.0),
    ("M_ww", -0.004),
    ("M_0", 0.264),
];

fn truth(name: &str) -> f64 {
    TRUTH.iter().find(|(n, _)| *n == name).unwrap().1
}

fn e(text: &str) -> Expr {
    Expr::parse(text).unwrap()
}

/// A 3-2-1-1 of 3 degrees, then a doublet of 2 degrees, rad.
fn elevator(t: f64) -> f64 {
    let (a, dt) = (3f64.to_radians(), 0.7);
    let t0 = 1.0;
    let s = |k: f64| t >= t0 + k * dt;
    if !s(0.0) {
        0.0
    } else if !s(3.0) {
        a
    } else if !s(5.0) {
        -a
    } else if !s(6.0) {
        a
    } else if !s(7.0) {
        -a
    } else if t < 10.0 {
        0.0
    } else if t < 11.0 {
        -(2f64).to_radians()
    } else if t < 12.0 {
        (2f64).to_radians()
    } else {
        0.0
    }
}

/// `[wdot, qdot]` and the specific force Z of the true model (independent of the engine).
fn true_model(x: [f64; 2], de: f64) -> ([f64; 2], f64) {
    let (w, q) = (x[0], x[1]);
    let z = truth("Z_w") * w + truth("Z_de") * de + truth("Z_0");
    let m = truth("M_w") * w
        + truth("M_q") * q
        + truth("M_de") * de
        + truth("M_ww") * w * w
        + truth("M_0");
    ([z + U0 * q, m], z)
}

/// The true model simulated by RK4 (de_k at the start, the mean at mid-step, de_k+1 at the
/// end), 20 s at 50 Hz, with seeded white noise on w, q and nz = -Z / 9.81.
fn record(seed: u64, noise: [f64; 3]) -> NlRecord {
    let (dt, n) = (0.02, 1000);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut x = [4.0, 0.0];
    let mut cols: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let de: Vec<f64> = (0..=n).map(|k| elevator(k as f64 * dt)).collect();
    for k in 0..n {
        let (de0, de1) = (de[k], de[k + 1]);
        let (_, z) = true_model(x, de0);
        let mut push = |name: &str, v: f64, s: f64| {
            let v = v + s * rng.sample::<f64, _>(StandardNormal);
            cols.entry(name.to_string()).or_default().push(v);
        };
        push("w", x[0], noise[0]);
        push("q", x[1], noise[1]);
        push("nz", -z / 9.81, noise[2]);
        push("de", de0, 0.0);
        let dem = 0.5 * (de0 + de1);
        let add = |x: [f64; 2], k: [f64; 2], h: f64| [x[0] + h * k[0], x[1] + h * k[1]];
        let k1 = true_model(x, de0).0;
        let k2 = true_model(add(x, k1, 0.5 * dt), dem).0;
        let k3 = true_model(add(x, k2, 0.5 * dt), dem).0;
        let k4 = true_model(add(x, k3, dt), de1).0;
        for r in 0..2 {
            x[r] += dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
        }
    }
    NlRecord {
        name: format!("wform{seed}"),
        dt_s: dt,
        columns: cols,
    }
}

fn noisy_record() -> NlRecord {
    record(7, [0.1, 0.002, 0.005])
}

fn term(parameter: &str, regressor: &str, start: f64) -> NlTerm {
    NlTerm {
        parameter: parameter.into(),
        regressor: e(regressor),
        fixed: None,
        start,
        bounds: None,
    }
}

/// The w-form model, every parameter started 30 % off the truth.
fn wform_model() -> NlModel {
    let t = |p: &str, r: &str| term(p, r, 1.3 * truth(p));
    NlModel {
        states: vec![
            ("w".into(), e(&format!("Z + {U0}*q"))),
            ("q".into(), e("M")),
        ],
        auxiliaries: vec![],
        equations: vec![
            NlEquation {
                name: "Z".into(),
                terms: vec![t("Z_w", "w"), t("Z_de", "de"), t("Z_0", "1")],
            },
            NlEquation {
                name: "M".into(),
                terms: vec![
                    t("M_w", "w"),
                    t("M_q", "q"),
                    t("M_de", "de"),
                    t("M_ww", "w^2"),
                    t("M_0", "1"),
                ],
            },
        ],
        observations: vec![("nz".into(), e("-Z / 9.81"))],
    }
}

fn set_term(model: &mut NlModel, name: &str, f: impl FnOnce(&mut NlTerm)) {
    let t = model
        .equations
        .iter_mut()
        .flat_map(|eq| eq.terms.iter_mut())
        .find(|t| t.parameter == name)
        .unwrap();
    f(t);
}

/// Every free estimate within `k` Cramer-Rao standard errors of the truth.
fn assert_covers(fit: &NlFit, k: f64) {
    for p in &fit.parameters {
        let tv = truth(&p.name);
        eprintln!(
            "{:6} {:>12.6} +- {:.6} (coloured {:.6})  truth {tv:>9.4}  {:+.2} sigma",
            p.name,
            p.estimate,
            p.std_error,
            p.std_error_colored,
            (p.estimate - tv) / p.std_error
        );
        if p.fixed {
            continue;
        }
        assert!(p.std_error > 0.0 && p.std_error.is_finite(), "{}", p.name);
        assert!(
            (p.estimate - tv).abs() < k * p.std_error,
            "{}: {} vs truth {tv} (std error {})",
            p.name,
            p.estimate,
            p.std_error
        );
    }
}

#[test]
fn nonlinear_recovers_a_simulated_w_form_short_period_within_three_sigma() {
    let rec = noisy_record();
    let fit = output_error_nonlinear(
        std::slice::from_ref(&rec),
        &wform_model(),
        &NlOptions::default(),
    )
    .unwrap();
    eprintln!(
        "{} iterations, det R {:e}, cond {:.3e}, warnings {:?}",
        fit.iterations, fit.det_r, fit.condition_number, fit.warnings
    );
    assert!(fit.converged);
    assert!(fit.warnings.is_empty(), "{:?}", fit.warnings);
    assert_covers(&fit, 3.0);
    assert_eq!(fit.outputs, ["w", "q"]);
    assert_eq!(fit.parameters.len(), 8);
    assert_eq!(fit.simulated.len(), 1);
    assert_eq!(fit.simulated[0].len(), 1000);
    assert_eq!(
        fit.initial_states,
        [vec![rec.columns["w"][0], rec.columns["q"][0]]]
    );
    // The noise variances are found.
    assert!((fit.noise_covariance[0].sqrt() / 0.1 - 1.0).abs() < 0.1);
    assert!((fit.noise_covariance[1].sqrt() / 0.002 - 1.0).abs() < 0.1);
    assert!(fit.r_squared.iter().all(|r| *r > 0.99));
    // Deterministic: a second run gives the same bits.
    let again = output_error_nonlinear(&[rec], &wform_model(), &NlOptions::default()).unwrap();
    assert_eq!(fit, again);
}

#[test]
fn nonlinear_recovers_a_noise_free_record_to_a_tight_tolerance() {
    let rec = record(1, [0.0; 3]);
    let fit = output_error_nonlinear(&[rec], &wform_model(), &NlOptions::default()).unwrap();
    assert!(fit.converged);
    for p in &fit.parameters {
        let tv = truth(&p.name);
        assert!(
            (p.estimate / tv - 1.0).abs() < 1e-6,
            "{}: {} vs {tv}",
            p.name,
            p.estimate
        );
    }
}

#[test]
fn nonlinear_estimated_initial_states_recover_the_start() {
    let rec = noisy_record();
    let opts = NlOptions {
        initial_states: NlInitialStates::Estimated,
        ..Default::default()
    };
    let fit = output_error_nonlinear(&[rec], &wform_model(), &opts).unwrap();
    assert!(fit.converged);
    assert_covers(&fit, 3.0);
    let (x0, se) = (&fit.initial_states[0], &fit.initial_state_std_errors[0]);
    assert!((x0[0] - 4.0).abs() < 3.0 * se[0], "{x0:?} +- {se:?}");
    assert!(x0[1].abs() < 3.0 * se[1], "{x0:?} +- {se:?}");
}

/// The ATTAS short period in alpha-form as an expression model: `alphadot = q + Z`,
/// `qdot = M`, Z and M linear in alpha, q, de and a bias, started at `start`.
fn attas_model(start: impl Fn(&str) -> f64) -> NlModel {
    let eq = |name: &str, regs: [(&str, &str); 4]| NlEquation {
        name: name.into(),
        terms: regs.iter().map(|(p, r)| term(p, r, start(p))).collect(),
    };
    NlModel {
        states: vec![("alpha".into(), e("q + Z")), ("q".into(), e("M"))],
        auxiliaries: vec![],
        equations: vec![
            eq(
                "Z",
                [
                    ("Z_alpha", "alpha"),
                    ("Z_q", "q"),
                    ("Z_de", "de"),
                    ("Z_0", "1"),
                ],
            ),
            eq(
                "M",
                [
                    ("M_alpha", "alpha"),
                    ("M_q", "q"),
                    ("M_de", "de"),
                    ("M_0", "1"),
                ],
            ),
        ],
        observations: vec![],
    }
}

/// The ATTAS manoeuvres as records: joined end to end into one, or one each.
fn attas_records(ms: &[ident_ls::Manoeuvre], join: bool) -> Vec<NlRecord> {
    let columns = |ms: &[ident_ls::Manoeuvre]| {
        let mut columns: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for m in ms {
            for (name, s) in [
                ("alpha", Signal::Alpha),
                ("q", Signal::Q),
                ("de", Signal::Elevator),
            ] {
                columns
                    .entry(name.into())
                    .or_default()
                    .extend_from_slice(m.signal(s).unwrap());
            }
        }
        columns
    };
    if join {
        vec![NlRecord {
            name: "attas joined".into(),
            dt_s: ms[0].dt_s(),
            columns: columns(ms),
        }]
    } else {
        ms.iter()
            .map(|m| NlRecord {
                name: m.name.clone(),
                dt_s: m.dt_s(),
                columns: columns(std::slice::from_ref(m)),
            })
            .collect()
    }
}

/// Joined and started from the first sample (the published setting), and separate records
/// with estimated initial states: the same estimates, standard errors and det(R) as the
/// linear engine (analytic sensitivities) from the same start (equation error).
#[test]
fn nonlinear_agrees_with_the_linear_output_error_on_attas() {
    let ms = attas_manoeuvres();
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let ls = ident_ls::estimate(&ms, &spec).unwrap();
    let model = attas_model(|name| ls.get(name).unwrap().estimate);
    for (join, x0) in [
        (true, InitialState::FirstSample),
        (false, InitialState::Estimated),
    ] {
        let lin = output_error(
            &ms,
            &spec,
            &OutputErrorOptions {
                join_manoeuvres: join,
                initial_state: x0,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(lin.converged);
        let opts = NlOptions {
            initial_states: match x0 {
                InitialState::FirstSample => NlInitialStates::Measured,
                InitialState::Estimated => NlInitialStates::Estimated,
            },
            ..Default::default()
        };
        let t = std::time::Instant::now();
        let fit = output_error_nonlinear(&attas_records(&ms, join), &model, &opts).unwrap();
        eprintln!(
            "join {join}, {x0:?}: nonlinear {} iterations in {:.2?}, det R {:e} (linear {:e})",
            fit.iterations,
            t.elapsed(),
            fit.det_r,
            lin.det_r
        );
        assert!(fit.converged);
        let mut worst = 0.0f64;
        for p in &fit.parameters {
            let l = lin.estimates.get(&p.name).unwrap();
            let rel = (p.estimate / l.estimate - 1.0).abs();
            let rel_se = (p.std_error / l.std_error - 1.0).abs();
            let rel_sc = (p.std_error_colored / l.std_error_colored - 1.0).abs();
            eprintln!(
                "{:8} nonlinear {:>10.6} +- {:.6} ({:.6})  linear {:>10.6} +- {:.6} ({:.6})  rel {rel:.2e}, se {rel_se:.2e}, coloured {rel_sc:.2e}",
                p.name, p.estimate, p.std_error, p.std_error_colored, l.estimate, l.std_error, l.std_error_colored
            );
            worst = worst.max(rel);
            // They differ only by central-difference vs analytic sensitivities (about 1e-9).
            assert!(
                rel < 1e-6,
                "{}: {} vs linear {}",
                p.name,
                p.estimate,
                l.estimate
            );
            assert!(rel_se < 1e-4, "{}", p.name);
            assert!(rel_sc < 1e-4, "{}", p.name);
        }
        eprintln!("largest relative difference of the estimates: {worst:.2e}");
        assert!((fit.det_r / lin.det_r - 1.0).abs() < 1e-6);
        assert_eq!(fit.initial_states.len(), lin.initial_states.len());
        for (a, b) in fit.initial_states.iter().zip(&lin.initial_states) {
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() < 1e-6 * y.abs().max(1e-3), "{a:?} vs {b:?}");
            }
        }
        for (a, b) in fit
            .initial_state_std_errors
            .iter()
            .zip(&lin.initial_state_std_errors)
        {
            for (x, y) in a.iter().zip(b) {
                assert!((x / y - 1.0).abs() < 1e-4, "{a:?} vs {b:?}");
            }
        }
        assert_eq!(
            fit.initial_state_std_errors.len(),
            lin.initial_state_std_errors.len()
        );
    }
}

#[test]
fn nonlinear_fixed_parameter_stays_at_its_value_with_nan_std_errors() {
    let mut model = wform_model();
    set_term(&mut model, "M_ww", |t| t.fixed = Some(truth("M_ww")));
    set_term(&mut model, "Z_0", |t| t.fixed = Some(truth("Z_0")));
    let fit = output_error_nonlinear(&[noisy_record()], &model, &NlOptions::default()).unwrap();
    assert!(fit.converged);
    assert_eq!(fit.parameters.len(), 8);
    for name in ["M_ww", "Z_0"] {
        let p = fit.get(name).unwrap();
        assert!(p.fixed);
        assert_eq!(p.estimate, truth(name));
        assert!(p.std_error.is_nan() && p.std_error_colored.is_nan());
    }
    assert_eq!(fit.parameters.iter().filter(|p| p.fixed).count(), 2);
    assert_covers(&fit, 3.0);
}

#[test]
fn nonlinear_bounds_are_respected_and_an_active_bound_is_warned() {
    let mut model = wform_model();
    // M_q (truth -2) is kept in [-1.5, -1]: the bound is active.
    set_term(&mut model, "M_q", |t| {
        t.bounds = Some((-1.5, -1.0));
        t.start = -1.2;
    });
    // Z_w (truth -1.2) in [-3, 0]: inactive.
    set_term(&mut model, "Z_w", |t| t.bounds = Some((-3.0, 0.0)));
    let fit = output_error_nonlinear(&[noisy_record()], &model, &NlOptions::default()).unwrap();
    eprintln!(
        "{} iterations, converged {}, det R {:e}, {:?}",
        fit.iterations, fit.converged, fit.det_r, fit.warnings
    );
    assert!(fit.converged);
    let mq = fit.get("M_q").unwrap().estimate;
    assert!((-1.5..=-1.0).contains(&mq), "{mq}");
    assert_eq!(mq, -1.5);
    assert!(fit
        .warnings
        .iter()
        .any(|w| w.contains("`M_q`") && w.contains("bound")));
    let zw = fit.get("Z_w").unwrap();
    assert!(zw.estimate > -3.0 && zw.estimate < 0.0);
    assert!(!fit.warnings.iter().any(|w| w.contains("`Z_w`")));
    assert!(fit.get("M_q").unwrap().std_error.is_finite());
}

#[test]
fn nonlinear_observation_output_is_matched() {
    // The initial states are estimated: a noisy first sample would otherwise start a
    // transient that the parameters absorb, and the residuals would exceed the noise.
    let opts = NlOptions {
        outputs: vec!["w".into(), "q".into(), "nz".into()],
        initial_states: NlInitialStates::Estimated,
        ..Default::default()
    };
    let rec = noisy_record();
    // An observation that is not an output needs no columns (`rho` is not in the record).
    let mut model = wform_model();
    model.observations.push(("lift".into(), e("-Z * rho * 10")));
    let fit = output_error_nonlinear(std::slice::from_ref(&rec), &model, &opts).unwrap();
    assert!(fit.converged);
    assert_eq!(fit.outputs, ["w", "q", "nz"]);
    assert_covers(&fit, 3.0);
    assert!((fit.noise_covariance[2].sqrt() / 0.005 - 1.0).abs() < 0.1);
    assert!(fit.r_squared[2] > 0.99, "{:?}", fit.r_squared);
    // The simulated nz is -Z/9.81 of the simulated state: residuals at the noise level.
    let rms: f64 = (rec.columns["nz"]
        .iter()
        .zip(&fit.simulated[0])
        .map(|(m, s)| (m - s[2]).powi(2))
        .sum::<f64>()
        / 1000.0)
        .sqrt();
    assert!((rms / 0.005 - 1.0).abs() < 0.1, "{rms}");
}

fn message(r: Result<NlFit, IdentError>) -> String {
    let msg = r.unwrap_err().to_string();
    eprintln!("{msg}");
    msg
}

#[test]
fn nonlinear_refuses_bad_models_naming_the_offending_name() {
    let rec = noisy_record();
    let run = |model: &NlModel, opts: &NlOptions| {
        message(output_error_nonlinear(
            std::slice::from_ref(&rec),
            model,
            opts,
        ))
    };
    let def = NlOptions::default();
    // Unknown output.
    let msg = run(
        &wform_model(),
        &NlOptions {
            outputs: vec!["w".into(), "theta".into()],
            ..Default::default()
        },
    );
    assert!(msg.contains("`theta`"), "{msg}");
    // Missing input column.
    let mut no_de = rec.clone();
    no_de.columns.remove("de");
    let msg = message(output_error_nonlinear(&[no_de], &wform_model(), &def));
    assert!(msg.contains("`de`") && msg.contains("wform7"), "{msg}");
    // deriv in the model.
    let mut m = wform_model();
    m.states[1].1 = e("M + 0*deriv(w)");
    let msg = run(&m, &def);
    assert!(msg.contains("deriv") && msg.contains("`q`"), "{msg}");
    // Duplicate name.
    let mut m = wform_model();
    m.auxiliaries.push(("w".into(), e("2*q")));
    let msg = run(&m, &def);
    assert!(msg.contains("duplicate") && msg.contains("`w`"), "{msg}");
    // An auxiliary using a later one.
    let mut m = wform_model();
    m.auxiliaries.push(("a1".into(), e("a2 + w")));
    m.auxiliaries.push(("a2".into(), e("2*q")));
    let msg = run(&m, &def);
    assert!(msg.contains("`a1`") && msg.contains("`a2`"), "{msg}");
    // A regressor using an equation.
    let mut m = wform_model();
    m.equations[1].terms.push(term("M_Z", "Z", 0.0));
    let msg = run(&m, &def);
    assert!(msg.contains("`M_Z`") && msg.contains("`Z`"), "{msg}");
    // A start outside the bounds.
    let mut m = wform_model();
    set_term(&mut m, "M_q", |t| t.bounds = Some((-1.0, 0.0)));
    let msg = run(&m, &def);
    assert!(msg.contains("`M_q`") && msg.contains("bounds"), "{msg}");
    // A parameter the outputs do not depend on.
    let mut m = wform_model();
    m.equations[1].terms.push(term("M_none", "0*q", 0.0));
    let msg = run(&m, &def);
    assert!(
        msg.contains("M_none") && msg.contains("nonlinear output error"),
        "{msg}"
    );
    // No free parameter.
    let mut m = wform_model();
    for eq in &mut m.equations {
        for t in &mut eq.terms {
            t.fixed = Some(1.0);
        }
    }
    let msg = run(&m, &def);
    assert!(msg.contains("no free parameter"), "{msg}");
    // Columns of different lengths, too few samples.
    let mut short = rec.clone();
    short.columns.get_mut("q").unwrap().pop();
    let msg = message(output_error_nonlinear(&[short], &wform_model(), &def));
    assert!(msg.contains("`q`") && msg.contains("wform7"), "{msg}");
    let mut tiny = rec.clone();
    tiny.columns.values_mut().for_each(|c| c.truncate(5));
    let msg = message(output_error_nonlinear(&[tiny], &wform_model(), &def));
    assert!(msg.contains("too few"), "{msg}");
}

#[test]
fn nonlinear_diverging_simulation_names_record_and_time() {
    // xdot = a x^2 from x0 = 1 with a = 1 is 1 / (1 - t): it blows up at t = 1 s.
    let m = NlModel {
        states: vec![("x".into(), e("F"))],
        equations: vec![NlEquation {
            name: "F".into(),
            terms: vec![term("a", "x^2", 1.0)],
        }],
        ..Default::default()
    };
    let rec = NlRecord {
        name: "blowup".into(),
        dt_s: 0.02,
        columns: BTreeMap::from([("x".to_string(), vec![1.0; 200])]),
    };
    let Err(err) = output_error_nonlinear(&[rec], &m, &NlOptions::default()) else {
        panic!("no error");
    };
    assert!(matches!(err, IdentError::Numerical(_)));
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(msg.contains("`blowup`") && msg.contains("t = 1."), "{msg}");
}
