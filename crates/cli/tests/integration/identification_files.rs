//! Identification files: the ATTAS configurations run, and bad input is an input error
//! naming the place (moved from the library's unit tests).

use crate::support;
use campaign::CampaignError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What `aeroid identify PATH [--json]` prints (the file's own method).
fn run_identify(path: &Path, json: bool) -> Result<String, CampaignError> {
    support::identify(path, json, None)
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Published output-error estimates (tests/data/attas/published-oe.toml).
fn published() -> BTreeMap<String, f64> {
    let text = std::fs::read_to_string(repo().join("tests/data/attas/published-oe.toml")).unwrap();
    toml::from_str(&text).unwrap()
}

#[test]
fn attas_configs_run() {
    let path = repo().join("configs/attas/attas-ls.toml");
    let text = run_identify(&path, false).unwrap();
    eprintln!("{text}");
    let json = run_identify(&path, true).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["method"], "ls");
    eprintln!("| parameter | LS (this) | std error (coloured) | published output error |");
    for (name, oe) in published() {
        let p = &v["parameters"][&name];
        let e = p["estimate"].as_f64().unwrap();
        eprintln!(
            "| {name} | {e:.5} | {:.5} | {oe} |",
            p["std_error_colored"].as_f64().unwrap()
        );
        assert!(p["std_error"].as_f64().unwrap() > 0.0);
    }
    for name in ["M_alpha", "M_de"] {
        let e = v["parameters"][name]["estimate"].as_f64().unwrap();
        let oe = published()[name];
        assert!(e / oe > 0.5 && e / oe < 2.0, "{name} {e} vs {oe}");
    }
    assert_eq!(v["equations"]["M"]["samples"], 1252);
    // The regressor correlation matrix: symmetric, unit diagonal, one VIF per regressor.
    let c = &v["equations"]["M"]["regressor_correlation"];
    let names = c["regressors"].as_array().unwrap();
    let m = c["matrix"].as_array().unwrap();
    assert!(names.len() >= 2 && m.len() == names.len(), "{c}");
    assert_eq!(c["vif"].as_array().unwrap().len(), names.len());
    for (i, row) in m.iter().enumerate() {
        for (j, r) in row.as_array().unwrap().iter().enumerate() {
            let r = r.as_f64().unwrap();
            let rt = m[j][i].as_f64().unwrap();
            assert!(
                (r - rt).abs() < 1e-12 && (i != j || (r - 1.0).abs() < 1e-9),
                "{c}"
            );
        }
    }
    assert!(text.contains("M_alpha") && text.contains("cond(H scaled)"));
    assert!(
        text.contains("Regressor correlation of equation `M`"),
        "{text}"
    );
    // The differentiator used is reported: ATTAS is sampled at 25 Hz, alphadot and qdot
    // differentiated by the three-point fit (m = round(0.05 s / 0.04 s) = 1).
    let d = &v["derivatives"][0];
    assert_eq!(d["kind"], "savitzky-golay");
    assert!(
        (d["sample_rate_hz"].as_f64().unwrap() - 25.0).abs() < 1e-6,
        "{d}"
    );
    assert_eq!(d["points"], 3);
    let signals = d["signals"].to_string();
    assert!(signals.contains("alphadot from alpha"), "{d}");
    assert!(
        text.contains("Differentiation at 25.0000 Hz: savitzky-golay"),
        "{text}"
    );
    let oe = run_identify(&repo().join("configs/attas/attas-oe.toml"), true).unwrap();
    let v_oe: serde_json::Value = serde_json::from_str(&oe).unwrap();
    assert!(
        v_oe.get("derivatives").is_none(),
        "output error integrates: {oe}"
    );
    // The az/V0 variant.
    let az = run_identify(&repo().join("configs/attas/attas-ls-az.toml"), true).unwrap();
    let v: serde_json::Value = serde_json::from_str(&az).unwrap();
    eprintln!("{az}");
    assert!(v["parameters"]["Z_alpha"]["estimate"].as_f64().unwrap() < 0.0);
    // Deterministic output.
    assert_eq!(json, run_identify(&path, true).unwrap());
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn csv(n: usize) -> String {
    let mut s = String::from("t_s,alpha_deg,q_dps,de_deg,qdot_dps2\n");
    for i in 0..n {
        let t = i as f64 * 0.04;
        let a = 2.0 + (1.1 * t).sin();
        let q = (2.3 * t).cos();
        let de = -1.0 + 0.5 * (0.7 * t).sin();
        let qd = -4.0 * a - 1.5 * q - 6.0 * de + 0.3;
        s.push_str(&format!("{t},{a},{q},{de},{qd}\n"));
    }
    s
}

const GOOD: &str = r#"
[data]
files = ["rec.csv"]
time = "t_s"
[data.signals]
alpha = { column = "alpha_deg", unit = "deg" }
q = { column = "q_dps", unit = "deg/s" }
elevator = { column = "de_deg", unit = "deg" }
qdot = { column = "qdot_dps2", unit = "deg/s^2" }
[[equation]]
name = "M"
output = "qdot"
regressors = ["alpha", "q", "elevator", "bias"]
"#;

fn err(dir: &Path, toml_text: &str) -> String {
    let p = write(dir, "IDENT.toml", toml_text);
    let e = run_identify(&p, true).unwrap_err();
    assert!(e.is_input(), "{e}");
    e.one_line()
}

#[test]
fn bad_input_is_an_input_error_naming_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "rec.csv", &csv(100));
    // The good file works and recovers the parameters (units converted).
    let p = write(d, "IDENT.toml", GOOD);
    let v: serde_json::Value = serde_json::from_str(&run_identify(&p, true).unwrap()).unwrap();
    assert!((v["parameters"]["M_de"]["estimate"].as_f64().unwrap() + 6.0).abs() < 1e-9);
    // Unknown key (deny_unknown_fields) with its line.
    let e = err(
        d,
        &GOOD.replace("time = \"t_s\"", "time = \"t_s\"\ntimes = 3"),
    );
    assert!(e.contains("IDENT.toml:5") && e.contains("times"), "{e}");
    // Unknown method.
    let e = err(d, &format!("method = \"magic\"\n{GOOD}"));
    assert!(e.contains("method") && e.contains("magic"), "{e}");
    // Unknown unit, wrong-dimension unit, unknown signal, output, regressor.
    let e = err(d, &GOOD.replace("unit = \"deg/s\"", "unit = \"deg/h\""));
    assert!(
        e.contains("data.signals.q.unit") && e.contains("deg/h"),
        "{e}"
    );
    let e = err(
        d,
        &GOOD.replace(
            "alpha = { column = \"alpha_deg\", unit = \"deg\" }",
            "airspeed = { column = \"alpha_deg\", unit = \"deg\" }",
        ),
    );
    assert!(e.contains("airspeed") && e.contains("velocity"), "{e}");
    // A free signal name is the user's own signal; the equation that reads `elevator` then
    // finds no such signal: an error naming the key and the signals there are.
    let e = err(d, &GOOD.replace("elevator = {", "stick = {"));
    assert!(
        e.contains("regressors") && e.contains("`elevator`") && e.contains("stick"),
        "{e}"
    );
    let e = err(d, &GOOD.replace("elevator = {", "2stick = {"));
    assert!(e.contains("data.signals.2stick"), "{e}");
    let e = err(d, &GOOD.replace("output = \"qdot\"", "output = \"pdot\""));
    assert!(
        e.contains("IDENT.toml:12: `equation.output`")
            && e.contains("equation `M`")
            && e.contains("unknown signal `pdot`"),
        "{e}"
    );
    let e = err(d, &GOOD.replace("\"bias\"]", "\"beta\"]"));
    assert!(e.contains("regressors") && e.contains("beta"), "{e}");
    // Missing column, named with the CSV file.
    let e = err(d, &GOOD.replace("column = \"de_deg\"", "column = \"de\""));
    assert!(e.contains("rec.csv") && e.contains("`de`"), "{e}");
    // NaN in the CSV: file, column, row.
    let mut lines: Vec<String> = csv(100).lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[10].split(',').map(String::from).collect();
    fields[1] = "NaN".into();
    lines[10] = fields.join(",");
    write(d, "rec.csv", &(lines.join("\n") + "\n"));
    let e = err(d, GOOD);
    assert!(
        e.contains("rec.csv: column `alpha_deg`, data row 10 (line 11)"),
        "{e}"
    );
    // Window too short.
    write(d, "rec.csv", &csv(100));
    let e = err(
        d,
        &GOOD.replace(
            "time = \"t_s\"",
            "time = \"t_s\"\nt_start_s = 1.0\nt_end_s = 1.1",
        ),
    );
    assert!(e.contains("window") && e.contains("samples"), "{e}");
    // Empty CSV, missing data file, empty toml.
    write(d, "rec.csv", "");
    let e = err(d, GOOD);
    assert!(e.contains("rec.csv") && e.contains("empty"), "{e}");
    let e = err(d, &GOOD.replace("rec.csv", "nope.csv"));
    assert!(e.contains("nope.csv"), "{e}");
    let e = err(d, "");
    assert!(e.contains("empty"), "{e}");
    // Collinear regressors: an input error naming them.
    let mut s = String::from("t_s,alpha_deg,q_dps,de_deg,qdot_dps2\n");
    for i in 0..100 {
        let t = i as f64 * 0.04;
        let a = (1.1 * t).sin();
        s.push_str(&format!("{t},{a},{},{},{}\n", (2.3 * t).cos(), 2.0 * a, -a));
    }
    write(d, "rec.csv", &s);
    let e = err(d, GOOD);
    assert!(
        e.contains("collinear") && e.contains("M_alpha") && e.contains("M_de"),
        "{e}"
    );
}

#[test]
fn identify_plots_writes_a_fit_plot_per_equation_and_says_when_a_method_has_none() {
    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("plots");
    let out = std::process::Command::new(support::BIN)
        .arg("identify")
        .arg(repo().join("configs/attas/attas-ls.toml"))
        .arg("--plots")
        .arg(&plots)
        .output()
        .unwrap();
    support::assert_success(&out);
    let stdout = String::from_utf8(out.stdout).unwrap();
    for eq in ["Z", "M"] {
        let f = plots.join(format!("fit-{eq}.svg"));
        assert!(stdout.contains(&f.display().to_string()), "{stdout}");
        let svg = std::fs::read_to_string(&f).unwrap();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{f:?}");
        assert!(
            svg.contains("measured") && svg.contains("residual"),
            "{f:?}"
        );
    }
    let out = std::process::Command::new(support::BIN)
        .arg("identify")
        .arg(repo().join("configs/attas/attas-oe.toml"))
        .arg("--plots")
        .arg(dir.path().join("oe"))
        .output()
        .unwrap();
    support::assert_success(&out);
    assert!(String::from_utf8(out.stdout)
        .unwrap()
        .contains("no fit plots"));
}
