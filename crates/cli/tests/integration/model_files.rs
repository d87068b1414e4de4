//! The open model structure (issue 12) from the user's side: a record of another aircraft in
//! `w` form with a pilot input, flown under a pitch-rate feedback, identified by every method
//! from a file that names its own signals, derives alpha, holds a parameter fixed, adds a
//! nonlinear term and names its instrument; a coefficient model with thrust; and the worked
//! files of docs/model-files.md, which must be the files tested here.

use crate::support;
use campaign::Method;
use std::fmt::Write as _;
use std::path::Path;

/// The true model of the synthetic record (not any real aircraft): reference speed 60 m/s,
/// `wdot = Z + 60 q`, `qdot = M`,
/// `Z = Z_alpha atan(w/60) + Z_de de + Z_0`,
/// `M = M_w w + M_w^2 w^2 + M_q q + M_de de + M_0`; the elevator is the pilot's input
/// minus 0.3 times the measured pitch rate.
const TRUTH: [(&str, f64); 8] = [
    ("Z_alpha", -72.0),
    ("Z_de", -5.0),
    ("Z_0", 0.05),
    ("M_w", -0.05),
    ("M_w^2", -0.005),
    ("M_q", -1.5),
    ("M_de", -2.0),
    ("M_0", 0.01),
];

fn truth(name: &str) -> f64 {
    TRUTH.iter().find(|(n, _)| *n == name).unwrap().1
}

/// A seeded normal sample (Box-Muller over a 64-bit LCG): the test's own noise.
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// The pilot's input, rad: a 3211 from 2 s (1 s steps) and a doublet from 14 s, 3 deg.
fn pilot(t: f64) -> f64 {
    let a = 3f64.to_radians();
    let s = |t0: f64, t1: f64| if t >= t0 && t < t1 { 1.0 } else { 0.0 };
    a * (s(2.0, 5.0) - s(5.0, 7.0) + s(7.0, 8.0) - s(8.0, 9.0))
        + a * (s(14.0, 16.0) - s(16.0, 18.0))
}

/// The record: `T, W (m/s), Q (deg/s), DE (deg), DPLT (deg), AZ (m/s^2)` at 50 Hz for 30 s,
/// simulated by RK4 (the elevator held over a step), with seeded sensor noise on W, Q, AZ.
fn w_form_csv() -> String {
    let p = |n: &str| truth(n);
    let zdot = |w: f64, q: f64, de: f64| {
        let z = p("Z_alpha") * (w / 60.0).atan() + p("Z_de") * de + p("Z_0");
        let m = p("M_w") * w + p("M_w^2") * w * w + p("M_q") * q + p("M_de") * de + p("M_0");
        ([z + 60.0 * q, m], z)
    };
    let (dt, n) = (0.02, 1501);
    let mut noise = Noise(7);
    // Trim: the bias terms balance at a small w, q = 0 (found by the simulation settling).
    let (mut w, mut q) = (0.0f64, 0.0f64);
    for _ in 0..5000 {
        let (d, _) = zdot(w, q, 0.0);
        w += dt * d[0];
        q += dt * d[1];
    }
    let mut s = String::from("T,W,Q,DE,DPLT,AZ\n");
    for i in 0..n {
        let t = i as f64 * dt;
        let q_meas = q + 0.001 * noise.normal();
        let de = pilot(t) - 0.3 * q_meas;
        let (_, z) = zdot(w, q, de);
        writeln!(
            s,
            "{t},{},{},{},{},{}",
            w + 0.02 * noise.normal(),
            q_meas.to_degrees(),
            de.to_degrees(),
            pilot(t).to_degrees(),
            z + 0.02 * noise.normal()
        )
        .unwrap();
        let f = |w: f64, q: f64| zdot(w, q, de).0;
        let k1 = f(w, q);
        let k2 = f(w + 0.5 * dt * k1[0], q + 0.5 * dt * k1[1]);
        let k3 = f(w + 0.5 * dt * k2[0], q + 0.5 * dt * k2[1]);
        let k4 = f(w + dt * k3[0], q + dt * k3[1]);
        w += dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
        q += dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
    }
    s
}

/// The worked file of docs/model-files.md for this record.
pub const W_FORM_FILE: &str = r#"method = "output-error"

[data]
files = ["w-form.csv"]
time = "T"
[data.signals]
w = { column = "W", unit = "m/s" }
q = { column = "Q", unit = "deg/s" }
elevator = { column = "DE", unit = "deg" }
pilot = { column = "DPLT", unit = "deg" }
az = { column = "AZ", unit = "m/s^2" }
[data.derived]
alpha = "atan(w / 60)"

[[equation]]
name = "Z"
output = "az"
regressors = ["alpha", "elevator", "bias"]

[[equation]]
name = "M"
output = "qdot"
regressors = ["w", "w^2", "q", "elevator", "bias"]
fixed = { elevator = -2.0 }

[[state]]
name = "w"
derivative = "Z + 60 * q"
[[state]]
name = "q"
derivative = "M"

[output_error]
outputs = ["w", "q", "az"]
initial_states = "estimated"
[iv]
instruments = ["pilot"]
"#;

fn parameters(json: &str) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["parameters"].clone()
}

#[test]
fn a_w_form_record_with_a_fixed_parameter_is_identified_by_every_method() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("w-form.csv"), w_form_csv()).unwrap();
    let ident = dir.path().join("IDENT.toml");
    std::fs::write(&ident, W_FORM_FILE).unwrap();
    eprintln!("| parameter | truth | ls | output-error | ftr | iv |");
    let mut all = Vec::new();
    // Filter error takes the linear model only (it says so: the test at the end).
    for m in [Method::Ls, Method::OutputError, Method::Ftr, Method::Iv] {
        let json = support::identify(&ident, true, Some(m)).unwrap_or_else(|e| panic!("{m}: {e}"));
        all.push((m, parameters(&json)));
    }
    for (name, t) in TRUTH {
        let row: Vec<String> = all
            .iter()
            .map(|(_, p)| format!("{:.4}", p[name]["estimate"].as_f64().unwrap()))
            .collect();
        eprintln!("| {name} | {t} | {} |", row.join(" | "));
    }
    for (m, p) in &all {
        // The fixed parameter is held, flagged, and has no standard error.
        assert_eq!(p["M_de"]["estimate"], -2.0, "{m}");
        assert_eq!(p["M_de"]["fixed"], true, "{m}");
        assert!(p["M_de"]["std_error"].is_null(), "{m}");
        assert!(p["M_w"]["fixed"].is_null(), "{m}");
        // Parameter names: the user's signals by their own names, an expression by its text.
        for name in ["Z_alpha", "Z_de", "M_w", "M_w^2", "M_q"] {
            let e = p[name]["estimate"].as_f64().unwrap();
            let rel = (e - truth(name)).abs() / truth(name).abs();
            // Equation error on the differentiated, closed-loop q is the least accurate.
            let tol = if *m == Method::OutputError {
                0.05
            } else {
                0.25
            };
            assert!(rel < tol, "{m}: {name} = {e}, truth {}", truth(name));
        }
    }
    // Output error has finite, positive standard errors on every free parameter. (Its
    // errors are not within a few of them: the record holds the elevator over each sample, a
    // zero-order hold, and the simulation interpolates it linearly, FVSysID's convention; a
    // model error of the order of a sample that the Cramer-Rao bounds do not cover.)
    let oe = &all[1].1;
    for name in ["Z_alpha", "Z_de", "M_w", "M_w^2", "M_q"] {
        let s = oe[name]["std_error_colored"].as_f64().unwrap();
        assert!(s > 0.0 && s < 0.05 * truth(name).abs(), "{name}: {s}");
    }
    let e = support::identify(&ident, true, Some(Method::FilterError)).unwrap_err();
    assert!(e.is_input() && e.one_line().contains("filter-error"), "{e}");
}

#[test]
fn an_expression_naming_an_unknown_signal_is_an_input_error_naming_key_and_name() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("w-form.csv"), w_form_csv()).unwrap();
    let ident = dir.path().join("IDENT.toml");
    let cases = [
        (
            W_FORM_FILE.replace("\"w^2\"", "\"w*thrust\""),
            vec![
                "IDENT.toml:",
                "equation.regressors",
                "`M`",
                "unknown signal `thrust`",
            ],
        ),
        (
            W_FORM_FILE.replace("atan(w / 60)", "atan(vz / 60)"),
            vec!["IDENT.toml:", "data.derived.alpha", "unknown signal `vz`"],
        ),
        (
            W_FORM_FILE.replace("\"Z + 60 * q\"", "\"Z + 60 * r\""),
            vec!["IDENT.toml:", "state.derivative", "unknown name `r`"],
        ),
        (
            W_FORM_FILE.replace("instruments = [\"pilot\"]", "instruments = [\"stick\"]"),
            vec!["iv.instruments", "unknown signal `stick`"],
        ),
        (
            W_FORM_FILE.replace(
                "outputs = [\"w\", \"q\", \"az\"]",
                "outputs = [\"w\", \"nz\"]",
            ),
            vec!["output_error.outputs", "`nz`"],
        ),
        (
            W_FORM_FILE.replace("fixed = { elevator", "fixed = { theta"),
            vec!["equation.fixed", "`theta` is not one of its regressors"],
        ),
        (
            W_FORM_FILE.replace("\"w^2\"", "\"w^\""),
            vec!["equation.regressors", "`M`"],
        ),
        (
            W_FORM_FILE.replace(
                "initial_states = \"estimated\"",
                "initial_states = \"estimated\"\nstabilise = \"sideways\"",
            ),
            vec!["output_error.stabilise", "`sideways`", "\"feedback\""],
        ),
        (
            W_FORM_FILE.replace(
                "initial_states = \"estimated\"",
                "initial_states = \"estimated\"\nfeedback_gain_per_s = 2.0",
            ),
            vec!["output_error.feedback_gain_per_s", "stabilise = \"feedback\" only"],
        ),
        (
            W_FORM_FILE.replace(
                "initial_states = \"estimated\"",
                "initial_states = \"estimated\"\nstabilise = \"feedback\"\nfeedback_gain_per_s = 1e308",
            ),
            vec!["output_error.feedback_gain_per_s", "0..1000"],
        ),
        (
            format!("{W_FORM_FILE}\n[differentiation]\nheld = [\"stick\"]\n"),
            vec!["differentiation.held", "unknown signal `stick`"],
        ),
        (
            W_FORM_FILE.replace(
                "fixed = { elevator = -2.0 }",
                "fixed = { elevator = -2.0 }\ncandidates = [\"w^3\"]\nselect = \"stepwise\"\nprune = \"aic\"",
            ),
            vec!["equation.prune", "`aic`", "\"pse\" or \"none\""],
        ),
        (
            W_FORM_FILE.replace(
                "fixed = { elevator = -2.0 }",
                "fixed = { elevator = -2.0 }\nprune = \"none\"",
            ),
            vec!["equation.prune", "needs `candidates`"],
        ),
    ];
    for (text, needles) in cases {
        std::fs::write(&ident, &text).unwrap();
        let e = campaign::ident::load(&ident).unwrap_err();
        assert!(e.is_input(), "{e}");
        let line = e.one_line();
        for n in needles {
            assert!(line.contains(n), "`{n}` not in: {line}");
        }
    }
}

/// A coefficient model with thrust: the drag polar `CD = CD_0 + CD_alpha alpha + CD_alpha2
/// alpha^2` from wind-axis accelerometer coefficients, whose thrust part enters as a known
/// term (fixed at `-1/S`) of the regressor `thrust*cos(alpha + 0.0524)/qbar`.
pub const THRUST_FILE: &str = r#"[data]
files = ["thrust.csv"]
time = "t"
[data.signals]
alpha = { column = "AOA", unit = "deg" }
ax = { column = "AX", unit = "m/s^2" }
az = { column = "AZ", unit = "m/s^2" }
qbar = { column = "QBAR", unit = "Pa" }
thrust = { column = "FN", unit = "N" }
[aircraft]
mass_kg = 45000.0
iyy_kg_m2 = 2.5e6
wing_area_m2 = 122.6
mean_chord_m = 4.19

[[equation]]
name = "CD"
output = "CD"
regressors = ["bias", "alpha", "alpha^2", { expr = "thrust*cos(alpha + 0.0524)/qbar", name = "T" }]
fixed = { T = -0.008156606851549756 }

[[equation]]
name = "CL"
output = "CL"
regressors = ["bias", "alpha", { expr = "thrust*sin(alpha + 0.0524)/qbar", name = "T" }]
fixed = { T = 0.008156606851549756 }
"#;

/// `t, AOA (deg), AX, AZ (m/s^2), QBAR (Pa), FN (N)`: body-axis specific forces of the
/// aerodynamic coefficients `CL = 0.3 + 5.5 alpha`, `CD = 0.025 + 0.1 alpha + 1.2 alpha^2`
/// and a thrust `FN` at 3 deg to the body axis, with seeded noise on AX and AZ.
fn thrust_csv() -> String {
    let (m, s_ref, eps) = (45000.0, 122.6, 0.0524f64);
    let mut noise = Noise(11);
    let mut out = String::from("t,AOA,AX,AZ,QBAR,FN\n");
    for i in 0..2000 {
        let t = i as f64 * 0.05;
        let alpha = 0.02 + 0.08 * (0.5 + 0.5 * (0.21 * t).sin()) + 0.01 * (1.3 * t).sin();
        let qbar = 6000.0 + 1500.0 * (0.05 * t).cos();
        let thrust = 60000.0 + 20000.0 * (0.13 * t + 1.0).sin();
        let (cl, cd) = (0.3 + 5.5 * alpha, 0.025 + 0.1 * alpha + 1.2 * alpha * alpha);
        let (sa, ca) = alpha.sin_cos();
        // Body-axis aerodynamic force coefficients from the wind-axis ones.
        let (cx, cz) = (-cd * ca + cl * sa, -cd * sa - cl * ca);
        let ax = (qbar * s_ref * cx + thrust * eps.cos()) / m + 0.005 * noise.normal();
        let az = (qbar * s_ref * cz - thrust * eps.sin()) / m + 0.005 * noise.normal();
        writeln!(out, "{t},{},{ax},{az},{qbar},{thrust}", alpha.to_degrees()).unwrap();
    }
    out
}

#[test]
fn a_coefficient_model_with_thrust_gives_the_aerodynamic_polar() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("thrust.csv"), thrust_csv()).unwrap();
    let ident = dir.path().join("IDENT.toml");
    std::fs::write(&ident, THRUST_FILE).unwrap();
    let p = parameters(&support::identify(&ident, true, Some(Method::Ls)).unwrap());
    eprintln!("{p:#}");
    for (name, want, tol) in [
        ("CD_0", 0.025, 2e-3),
        ("CD_alpha", 0.1, 0.03),
        ("CD_alpha^2", 1.2, 0.15),
        ("CL_0", 0.3, 2e-3),
        ("CL_alpha", 5.5, 0.02),
    ] {
        let e = p[name]["estimate"].as_f64().unwrap();
        assert!((e - want).abs() < tol, "{name} = {e}, want {want}");
    }
    assert_eq!(p["CD_T"]["fixed"], true);
    // 1/S, as the file holds it.
    assert!((1.0f64 / 122.6 - 0.008156606851549756).abs() < 1e-18);
}

#[test]
fn the_worked_files_of_the_docs_are_the_tested_ones() {
    let doc = support::repo_text("docs/model-files.md");
    for (name, text) in [("w form", W_FORM_FILE), ("thrust", THRUST_FILE)] {
        assert!(
            doc.contains(text),
            "docs/model-files.md lacks the {name} file as tested"
        );
    }
    let attas = support::repo_text("configs/attas/attas-oe.toml");
    assert!(
        doc.contains(attas.trim()),
        "docs/model-files.md lacks configs/attas/attas-oe.toml"
    );
}

/// Where the docs' example files can be written for a reader to run (not a test).
#[allow(dead_code)]
pub fn write_examples(dir: &Path) {
    std::fs::write(dir.join("w-form.csv"), w_form_csv()).unwrap();
    std::fs::write(dir.join("thrust.csv"), thrust_csv()).unwrap();
}

#[test]
fn stepwise_regression_in_a_file_chooses_the_pitch_terms_and_reports_its_steps() {
    // The pilot's input is no candidate: under the feedback `de = pilot - 0.3 q`, `pilot` is
    // nearly `de + 0.3 q`, and stepwise then takes `pilot` in place of `de` (tried: selected
    // 0, w, pilot, q, w^2, w^3, w*q), the closed-loop collinearity that docs/methods.md
    // describes. With SIDPAC's F-to-enter of 4 on a differentiated, noisy qdot, small
    // spurious terms enter (`w^3`, `w*q`, partial F 14 and less); the pruning by PSE (the
    // default) removes them again, so exactly the true terms are selected.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("w-form.csv"), w_form_csv()).unwrap();
    let ident = dir.path().join("IDENT.toml");
    let text = W_FORM_FILE.replace(
        "regressors = [\"w\", \"w^2\", \"q\", \"elevator\", \"bias\"]\nfixed = { elevator = -2.0 }",
        "regressors = [\"bias\"]\ncandidates = [\"poly(w, 3)\", \"q\", \"elevator\", \"w*q\"]\nselect = \"stepwise\"",
    );
    assert_ne!(text, W_FORM_FILE);
    std::fs::write(&ident, &text).unwrap();
    let json = support::identify(&ident, true, Some(Method::Ls)).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let m = &v["equations"]["M"];
    let selected: Vec<&str> = m["selected"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    eprintln!("selected: {selected:?}\n{:#}", m["structure"]);
    let mut sorted = selected.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, ["0", "de", "q", "w", "w^2"], "{selected:?}");
    let steps = m["structure"].as_array().unwrap();
    assert!(steps.iter().any(|s| s["action"] == "pruned"), "{steps:?}");
    assert_eq!(m["structure"][0]["action"], "added");
    // The chosen model's parameters come out as usual; the text report has the step table.
    assert!(v["parameters"]["M_q"]["estimate"].as_f64().unwrap() < 0.0);
    let text = support::identify(&ident, false, Some(Method::Ls)).unwrap();
    assert!(
        text.contains("Structure of equation `M`") && text.contains("partial F"),
        "{text}"
    );
}
