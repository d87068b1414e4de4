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

/// A CSV the plots wrote: its header and its rows as fields.
fn read_plot_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

/// `aeroid identify FILE --plots DIR [--method M]`: the run's stdout.
fn identify_plots(file: &Path, dir: &Path, method: Option<&str>) -> String {
    let mut cmd = std::process::Command::new(support::BIN);
    cmd.arg("identify").arg(file).arg("--plots").arg(dir);
    if let Some(m) = method {
        cmd.args(["--method", m]);
    }
    let out = cmd.output().unwrap();
    support::assert_success(&out);
    String::from_utf8(out.stdout).unwrap()
}

/// The fit, residual and autocorrelation files of equation `eq` are consistent: the model is
/// measured minus residual, the autocorrelation is 1 at lag 0 and its band 1.96/sqrt(N).
fn check_fit_files(plots: &Path, eq: &str, samples: usize, output_in_title: &str) {
    let (h, rows) = read_plot_csv(&plots.join(format!("fit-{eq}.csv")));
    assert_eq!(h, ["manoeuvre", "t_s", "measured", "model", "residual"]);
    assert_eq!(rows.len(), samples, "fit-{eq}.csv: one row per sample");
    let mut ss_res = 0.0;
    for r in &rows {
        let (z, y, e) = (num(&r[2]), num(&r[3]), num(&r[4]));
        assert!((z - y - e).abs() <= 1e-12 * (1.0 + z.abs()), "{r:?}");
        ss_res += e * e;
    }
    assert!(ss_res > 0.0, "fit-{eq}: a zero residual is not a fit");
    let svg = std::fs::read_to_string(plots.join(format!("fit-{eq}.svg"))).unwrap();
    let texts = crate::rendered::text_contents(&svg);
    assert!(
        texts
            .iter()
            .any(|t| t.contains(&format!("equation {eq} (output {output_in_title})"))),
        "fit-{eq}.svg: {texts:?}"
    );
    for want in ["measured", "model", "residual"] {
        assert!(texts.iter().any(|t| t == want), "fit-{eq}.svg lacks {want}");
    }
    let (h, rows) = read_plot_csv(&plots.join(format!("residual-acf-{eq}.csv")));
    assert_eq!(h, ["lag", "lag_s", "autocorrelation", "band"]);
    assert!(
        rows.len() > 10,
        "residual-acf-{eq}.csv: {} lags",
        rows.len()
    );
    assert_eq!(rows[0][0], "0");
    assert!(
        (num(&rows[0][2]) - 1.0).abs() < 1e-12,
        "lag 0: {:?}",
        rows[0]
    );
    let band = 1.96 / (samples as f64).sqrt();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(num(&r[0]) as usize, k);
        assert!(num(&r[2]).abs() <= 1.0 + 1e-12, "{r:?}");
        assert!((num(&r[3]) - band).abs() < 1e-12, "{r:?}");
    }
    // lag_s at the ATTAS records' 25 Hz... or whatever their rate: increasing and uniform.
    let dt = num(&rows[1][1]);
    assert!(dt > 0.0 && (num(&rows[10][1]) - 10.0 * dt).abs() < 1e-9);
    let svg = std::fs::read_to_string(plots.join(format!("residual-acf-{eq}.svg"))).unwrap();
    assert!(svg.contains(&format!("±{band:.3}")), "band not labelled");
}

#[test]
fn identify_plots_write_fits_residual_autocorrelations_and_estimates_with_their_data() {
    let dir = tempfile::tempdir().unwrap();
    let file = repo().join("configs/attas/attas-ls.toml");
    let plots = dir.path().join("plots");
    let stdout = identify_plots(&file, &plots, None);
    let loaded = campaign::ident::load(&file).unwrap();
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    for eq in ["Z", "M"] {
        for f in [
            format!("fit-{eq}.svg"),
            format!("fit-{eq}.csv"),
            format!("residual-acf-{eq}.svg"),
            format!("residual-acf-{eq}.csv"),
        ] {
            let f = plots.join(f);
            assert!(stdout.contains(&f.display().to_string()), "{stdout}");
        }
        let output = if eq == "Z" { "alphadot" } else { "qdot" };
        check_fit_files(&plots, eq, samples, output);
    }
    assert!(!stdout.contains("no fit plots"), "{stdout}");

    // The estimates: one row per parameter of the JSON, bars of ±2 coloured std errors
    // around ±1.
    let json: serde_json::Value =
        serde_json::from_str(&run_identify(&file, true).unwrap()).unwrap();
    let params = json["parameters"].as_object().unwrap();
    let (h, rows) = read_plot_csv(&plots.join("estimates.csv"));
    assert_eq!(
        h,
        [
            "parameter",
            "unit",
            "estimate",
            "std_error",
            "std_error_colored",
            "normalised_lower",
            "normalised_upper"
        ]
    );
    assert_eq!(rows.len(), params.len());
    let mut crossing_zero = 0;
    for r in &rows {
        let p = &params[&r[0]];
        assert_eq!(r[1], p["unit"].as_str().unwrap());
        let est = p["estimate"].as_f64().unwrap();
        // (serde_json's default parser may be an ulp off the shortest form's value)
        assert!((num(&r[2]) - est).abs() <= 1e-14 * est.abs(), "{r:?}");
        let sc = p["std_error_colored"].as_f64().unwrap();
        let (lo, hi) = (num(&r[5]), num(&r[6]));
        let sign = est.signum();
        assert!((lo - (sign - 2.0 * sc / est.abs())).abs() < 1e-9, "{r:?}");
        assert!((hi - (sign + 2.0 * sc / est.abs())).abs() < 1e-9, "{r:?}");
        if lo < 0.0 && hi > 0.0 {
            crossing_zero += 1;
        }
    }
    // ATTAS's parameters are well determined: most bars stay clear of zero.
    assert!(
        crossing_zero < rows.len() / 2,
        "{crossing_zero} of {}",
        rows.len()
    );
    let svg = std::fs::read_to_string(plots.join("estimates.svg")).unwrap();
    let texts = crate::rendered::text_contents(&svg);
    for r in &rows {
        assert!(
            texts.iter().any(|t| t == &r[0]),
            "estimates.svg lacks {}",
            r[0]
        );
    }
    for t in ["equation Z", "equation M"] {
        assert!(texts.iter().any(|x| x == t), "estimates.svg lacks {t}");
    }

    // Rendered: texts inside the canvas, data lines drawn.
    for f in [
        "fit-Z",
        "fit-M",
        "residual-acf-Z",
        "residual-acf-M",
        "estimates",
    ] {
        crate::rendered::check_svg_figure(&plots.join(format!("{f}.svg")), 10, 800);
    }
}

#[test]
fn identify_plots_of_output_error_show_the_matched_state_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let file = repo().join("configs/attas/attas-oe.toml");
    let plots = dir.path().join("oe");
    let stdout = identify_plots(&file, &plots, None);
    assert!(!stdout.contains("no fit plots"), "{stdout}");
    let loaded = campaign::ident::load(&file).unwrap();
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    // Z is matched on alpha, M on q: the measured column is the state, in rad and rad/s.
    check_fit_files(&plots, "Z", samples, "alpha");
    check_fit_files(&plots, "M", samples, "q");
    let (_, rows) = read_plot_csv(&plots.join("fit-Z.csv"));
    let alpha0 = loaded.manoeuvres[0]
        .signal(ident_ls::Signal::Alpha)
        .expect("alpha")[0];
    assert!(
        (num(&rows[0][2]) - alpha0).abs() < 1e-12,
        "{:?} vs {alpha0}",
        rows[0]
    );
    crate::rendered::check_svg_figure(&plots.join("fit-M.svg"), 10, 2000);
}

#[test]
fn identify_plots_of_a_frequency_domain_method_write_the_estimates_only_and_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let file = repo().join("configs/attas/attas-ls.toml");
    let plots = dir.path().join("ftr");
    let stdout = identify_plots(&file, &plots, Some("ftr"));
    assert!(stdout.contains("no fit plots"), "{stdout}");
    let mut names: Vec<String> = std::fs::read_dir(&plots)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["estimates.csv", "estimates.svg"]);
}

/// `configs/attas/attas-oe.toml` written beside its data with `extra` appended.
fn attas_oe_variant(dir: &Path, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("configs/attas/attas-oe.toml"))
        .unwrap()
        .replace(
            "../../tests/data/attas/",
            &format!("{}/", repo().join("tests/data/attas").display()),
        );
    let file = dir.join("attas-variant.toml");
    std::fs::write(&file, format!("{text}\n{extra}\n")).unwrap();
    file
}

#[test]
fn identify_plots_of_the_nonlinear_output_error_show_its_simulated_outputs() {
    let dir = tempfile::tempdir().unwrap();
    // estimated initial states run the nonlinear engine (campaign::method::needs_nonlinear)
    let file = attas_oe_variant(dir.path(), "[output_error]\ninitial_states = \"estimated\"");
    let plots = dir.path().join("nl");
    let stdout = identify_plots(&file, &plots, None);
    assert!(!stdout.contains("no fit plots"), "{stdout}");
    let loaded = campaign::ident::load(&file).unwrap();
    assert!(campaign::method::needs_nonlinear(&loaded.spec));
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    check_fit_files(&plots, "Z", samples, "alpha");
    check_fit_files(&plots, "M", samples, "q");
    // the measured column is the recorded alpha, and the model a simulation close to it
    let (_, rows) = read_plot_csv(&plots.join("fit-Z.csv"));
    let alpha = loaded.manoeuvres[0]
        .signal(ident_ls::Signal::Alpha)
        .expect("alpha");
    for (r, a) in rows.iter().zip(alpha) {
        assert!((num(&r[2]) - a).abs() < 1e-12, "{r:?} vs {a}");
    }
    let rms = |k: usize| {
        (rows.iter().map(|r| num(&r[k]).powi(2)).sum::<f64>() / rows.len() as f64).sqrt()
    };
    let (alpha_rms, residual_rms) = (rms(2), rms(4));
    assert!(
        residual_rms < 0.2 * alpha_rms,
        "{residual_rms} vs {alpha_rms}"
    );
    crate::rendered::check_svg_figure(&plots.join("fit-Z.svg"), 10, 2000);
}

#[test]
fn identify_plots_of_filter_error_show_the_one_step_prediction_and_its_innovation() {
    let dir = tempfile::tempdir().unwrap();
    let file = attas_oe_variant(dir.path(), "");
    let plots = dir.path().join("fe");
    let stdout = identify_plots(&file, &plots, Some("filter-error"));
    assert!(!stdout.contains("no fit plots"), "{stdout}");
    let loaded = campaign::ident::load(&file).unwrap();
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    for (eq, state) in [("Z", "alpha"), ("M", "q")] {
        let (h, rows) = read_plot_csv(&plots.join(format!("fit-{eq}.csv")));
        assert_eq!(h, ["manoeuvre", "t_s", "measured", "model", "residual"]);
        assert_eq!(rows.len(), samples);
        // each record starts at its measurement: a zero innovation at its first sample only
        let mut start = 0;
        for m in &loaded.manoeuvres {
            assert_eq!(num(&rows[start][4]), 0.0, "{eq}: {:?}", rows[start]);
            assert!(rows[start + 1..start + m.len()]
                .iter()
                .any(|r| num(&r[4]) != 0.0));
            start += m.len();
        }
        let svg = std::fs::read_to_string(plots.join(format!("fit-{eq}.svg"))).unwrap();
        let texts = crate::rendered::text_contents(&svg);
        assert!(
            texts.iter().any(|t| t == "one-step prediction"),
            "{texts:?}"
        );
        assert!(
            texts
                .iter()
                .any(|t| t.contains(&format!("(output {state})"))),
            "{texts:?}"
        );
        crate::rendered::check_svg_figure(&plots.join(format!("fit-{eq}.svg")), 10, 2000);
    }
}
