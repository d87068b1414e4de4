//! Identification files (IDENT.toml + CSV records) and the `aeroid identify` command.
//!
//! ```toml
//! method = "ls"                 # optional; "ls" (equation-error least squares) is the default
//! [data]
//! files = ["maneuver1.csv", "maneuver2.csv"]   # relative to this file; one manoeuvre each
//! time = "t_s"
//! t_start_s = 0.0               # optional window, applied to every file
//! t_end_s = 25.0
//! airspeed_ref_mps = 128.5      # optional V0 (default: the mean airspeed of all records)
//! alpha_vane_ahead_m = 12.75    # optional: refer alpha from a vane this far ahead of the
//!                               # accelerometers' point to that point (`aeroid compat` measures it)
//! [data.signals]                # canonical signal = { column, unit }
//! airspeed = { column = "vtas_mps", unit = "m/s" }
//! alpha    = { column = "alpha_deg", unit = "deg" }
//! q        = { column = "q_dps", unit = "deg/s" }
//! elevator = { column = "de_deg", unit = "deg" }
//! az       = { column = "az_mps2", unit = "m/s^2" }
//! qdot     = { column = "qdot_dps2", unit = "deg/s^2" }   # optional (else differentiated)
//! [aircraft]                    # coefficient form / qhat only
//! mass_kg = 60000.0
//! iyy_kg_m2 = 4.0e6
//! wing_area_m2 = 122.6
//! mean_chord_m = 4.19
//! [differentiation]             # optional: Savitzky-Golay half window and polynomial order
//! half_window_s = 0.05
//! poly_order = 2
//! [[equation]]
//! name = "Z"
//! output = "az/V0"              # or "alphadot", "qdot", "axk", "vdot", "CZ", "CX", "Cm"
//! regressors = ["alpha", "elevator", "bias"]
//! ```
//!
//! Every problem with the file or the data is an input error (exit status 2) naming the file,
//! the key (with its line), and for data the CSV file, column and row.

use crate::error::input_error;
use ident_ls::{
    estimate, read_csv, ColumnSpec, Differentiation, EquationSpec, Estimates, EstimationSpec,
    IdentError, Manoeuvre, MassGeometry, OutputKind, Regressor, Signal, Unit,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IdentToml {
    method: Option<String>,
    data: DataToml,
    aircraft: Option<AircraftToml>,
    differentiation: Option<DiffToml>,
    #[serde(default)]
    equation: Vec<EquationToml>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DataToml {
    files: Vec<String>,
    time: String,
    t_start_s: Option<f64>,
    t_end_s: Option<f64>,
    airspeed_ref_mps: Option<f64>,
    alpha_vane_ahead_m: Option<f64>,
    signals: BTreeMap<String, SignalToml>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SignalToml {
    column: String,
    unit: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AircraftToml {
    mass_kg: f64,
    iyy_kg_m2: f64,
    wing_area_m2: f64,
    mean_chord_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DiffToml {
    half_window_s: Option<f64>,
    poly_order: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EquationToml {
    name: String,
    output: String,
    regressors: Vec<String>,
}

/// A checked identification file: the manoeuvres (read, converted, windowed) and the spec.
#[derive(Debug, Clone)]
pub struct LoadedIdent {
    /// The identification file.
    pub path: PathBuf,
    /// Estimation method.
    pub method: String,
    /// The CSV files, resolved against the identification file's directory.
    pub files: Vec<PathBuf>,
    /// One manoeuvre per file, SI.
    pub manoeuvres: Vec<Manoeuvre>,
    /// What to estimate.
    pub spec: EstimationSpec,
    /// The alpha vane's distance ahead of the reference point, when the file refers alpha to
    /// that point (`data.alpha_vane_ahead_m`), m.
    pub alpha_vane_ahead_m: Option<f64>,
}

/// Best-effort line of `key` (a `key =` assignment, or a `[table]` header) in `text`.
fn line_of_key(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

fn at(text: &str, key: &str) -> String {
    match line_of_key(text, key) {
        Some(l) => format!(" (line {l})"),
        None => String::new(),
    }
}

/// Reads and checks an identification file and its CSV records.
pub fn load(path: &Path) -> anyhow::Result<LoadedIdent> {
    let file = path.display().to_string();
    let text = crate::fsio::read_text(path)?;
    let doc: IdentToml = crate::tomlutil::parse(path, &text)?;
    let method = match doc.method.as_deref() {
        None => "ls".to_string(),
        Some(m) if crate::methods::METHODS.contains(&m) => m.to_string(),
        Some(other) => {
            return Err(input_error(format!(
                "{file}: key `method`{}: unknown method `{other}` (methods: {})",
                at(&text, "method"),
                crate::methods::METHODS.join(", ")
            )))
        }
    };
    let data = &doc.data;
    if data.files.is_empty() {
        return Err(input_error(format!(
            "{file}: key `data.files`{}: no data files given",
            at(&text, "files")
        )));
    }
    // Signals.
    let mut columns = Vec::new();
    for (name, s) in &data.signals {
        let signal = Signal::parse(name).map_err(|e| {
            input_error(format!(
                "{file}: key `data.signals.{name}`{}: {e}",
                at(&text, name)
            ))
        })?;
        let unit = Unit::parse(&s.unit).map_err(|e| {
            input_error(format!(
                "{file}: key `data.signals.{name}.unit`{}: {e}",
                at(&text, name)
            ))
        })?;
        unit.check_for(signal).map_err(|e| {
            input_error(format!(
                "{file}: key `data.signals.{name}.unit`{}: {e}",
                at(&text, name)
            ))
        })?;
        columns.push(ColumnSpec {
            signal,
            column: s.column.clone(),
            unit,
        });
    }
    // Window.
    for (k, v) in [
        ("t_start_s", data.t_start_s),
        ("t_end_s", data.t_end_s),
        ("airspeed_ref_mps", data.airspeed_ref_mps),
        ("alpha_vane_ahead_m", data.alpha_vane_ahead_m),
    ] {
        if let Some(v) = v {
            if !v.is_finite() {
                return Err(input_error(format!(
                    "{file}: key `data.{k}`{}: {v} is not a finite number",
                    at(&text, k)
                )));
            }
        }
    }
    if let (Some(a), Some(b)) = (data.t_start_s, data.t_end_s) {
        if b <= a {
            return Err(input_error(format!(
                "{file}: key `data.t_end_s`{}: the window end {b} s is not after its start {a} s",
                at(&text, "t_end_s")
            )));
        }
    }
    // Equations.
    if doc.equation.is_empty() {
        return Err(input_error(format!(
            "{file}: no [[equation]] tables: nothing to estimate"
        )));
    }
    let mut equations = Vec::new();
    for (i, e) in doc.equation.iter().enumerate() {
        let where_ = format!("{file}: [[equation]] {} (`{}`)", i + 1, e.name);
        let output = OutputKind::parse(&e.output)
            .map_err(|err| input_error(format!("{where_}, key `output`: {err}")))?;
        let regressors = e
            .regressors
            .iter()
            .map(|r| Regressor::parse(r))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|err| input_error(format!("{where_}, key `regressors`: {err}")))?;
        equations.push(EquationSpec {
            name: e.name.clone(),
            output,
            regressors,
        });
    }
    let mut differentiation = Differentiation::default();
    if let Some(d) = &doc.differentiation {
        if let Some(h) = d.half_window_s {
            differentiation.half_window_s = h;
        }
        if let Some(p) = d.poly_order {
            differentiation.poly_order = p;
        }
    }
    let aircraft = doc.aircraft.as_ref().map(|a| MassGeometry {
        mass_kg: a.mass_kg,
        iyy_kg_m2: a.iyy_kg_m2,
        wing_area_m2: a.wing_area_m2,
        mean_chord_m: a.mean_chord_m,
    });
    // Records.
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut files = Vec::new();
    let mut manoeuvres = Vec::new();
    for f in &data.files {
        let p = dir.join(f);
        let m =
            read_csv(&p, &data.time, &columns).map_err(|e| input_error(format!("{file}: {e}")))?;
        let m = match (data.t_start_s, data.t_end_s) {
            (None, None) => m,
            (a, b) => m
                .window(a.unwrap_or(f64::NEG_INFINITY), b.unwrap_or(f64::INFINITY))
                .map_err(|e| input_error(format!("{file}: [data] window: {e}")))?,
        };
        let m = match data.alpha_vane_ahead_m {
            None => m,
            Some(x) => ident_ls::refer_alpha(&m, x).map_err(|e| {
                input_error(format!(
                    "{file}: key `data.alpha_vane_ahead_m`{}: {e}",
                    at(&text, "alpha_vane_ahead_m")
                ))
            })?,
        };
        files.push(p);
        manoeuvres.push(m);
    }
    Ok(LoadedIdent {
        path: path.to_path_buf(),
        method,
        files,
        manoeuvres,
        spec: EstimationSpec {
            equations,
            airspeed_ref_mps: data.airspeed_ref_mps,
            aircraft,
            differentiation,
        },
        alpha_vane_ahead_m: data.alpha_vane_ahead_m,
    })
}

/// Runs the estimation of a loaded file. Errors about the data (missing signals, collinear
/// regressors, too few samples) are input errors naming the identification file.
pub fn run_loaded(loaded: &LoadedIdent) -> anyhow::Result<Estimates> {
    let file = loaded.path.display().to_string();
    match loaded.method.as_str() {
        "ls" => estimate(&loaded.manoeuvres, &loaded.spec).map_err(|e: IdentError| {
            if e.is_input() {
                input_error(format!("{file}: {e}"))
            } else {
                anyhow::anyhow!("{file}: {e}")
            }
        }),
        m => crate::methods::estimate(m, &loaded.manoeuvres, &loaded.spec)
            .map_err(|e| input_error(format!("{file}: {e}"))),
    }
}

/// The JSON report (see [`crate::methods::json_report`], the one writer for every method).
pub fn json_report(method: &str, est: &Estimates) -> anyhow::Result<String> {
    crate::methods::json_report(method, est)
}

/// A number with 6 significant digits, plain when 1e-4 <= |v| < 1e6, else exponential.
fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 || (1e-4..1e6).contains(&a) {
        let digits = if a == 0.0 {
            5
        } else {
            (5 - a.log10().floor() as i32).clamp(0, 10) as usize
        };
        format!("{v:.digits$}")
    } else {
        format!("{v:.5e}")
    }
}

fn table(header: &[&str], rows: &[Vec<String>], left: usize) -> String {
    let n = header.len();
    let mut w: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate() {
            w[i] = w[i].max(c.len());
        }
    }
    let fmt_row = |cells: Vec<String>| -> String {
        let mut line = String::new();
        for (i, c) in cells.iter().enumerate() {
            if i > 0 {
                line.push_str("  ");
            }
            if i < left {
                line.push_str(&format!("{c:<width$}", width = w[i]));
            } else {
                line.push_str(&format!("{c:>width$}", width = w[i]));
            }
        }
        line.trim_end().to_string() + "\n"
    };
    let mut s = fmt_row(header.iter().map(|h| h.to_string()).collect());
    let total: usize = w.iter().sum::<usize>() + 2 * (n - 1);
    s.push_str(&"-".repeat(total));
    s.push('\n');
    for r in rows {
        s.push_str(&fmt_row(r.clone()));
    }
    s
}

/// The human report: parameters (estimate, standard errors, relative coloured standard
/// error), per-equation diagnostics and the warnings, as aligned plain-text tables.
pub fn text_report(loaded: &LoadedIdent, est: &Estimates) -> String {
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    let mut s = format!(
        "Identification: {} (method {}: equation-error least squares)\n",
        loaded.path.display(),
        loaded.method
    );
    s.push_str(&format!(
        "{} manoeuvre(s), {samples} samples; reference airspeed V0 = {} m/s\n",
        loaded.manoeuvres.len(),
        if est.airspeed_ref_mps.is_finite() {
            format!("{:.3}", est.airspeed_ref_mps)
        } else {
            "n/a".into()
        }
    ));
    for m in &loaded.manoeuvres {
        s.push_str(&format!(
            "  {}: {} samples, {:.3} s to {:.3} s, dt {:.4} s\n",
            m.name,
            m.len(),
            m.t_s[0],
            m.t_s[m.len() - 1],
            m.dt_s()
        ));
    }
    if let Some(x) = loaded.alpha_vane_ahead_m {
        s.push_str(&format!(
            "alpha referred from a vane {x} m ahead to the reference point (alpha + x q / V)\n"
        ));
    }
    s.push_str("Units: SI, angles in rad (per rad, per rad/s, per m/s).\n\n");
    let rows: Vec<Vec<String>> = est
        .parameters
        .iter()
        .map(|p| {
            let rel = if p.estimate != 0.0 {
                format!("{:.2}", 100.0 * p.std_error_colored / p.estimate.abs())
            } else {
                "-".into()
            };
            vec![
                p.name.clone(),
                num(p.estimate),
                num(p.std_error),
                num(p.std_error_colored),
                rel,
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "parameter",
            "estimate",
            "std error",
            "std error (coloured)",
            "rel. std error (coloured) %",
        ],
        &rows,
        1,
    ));
    s.push('\n');
    let rows: Vec<Vec<String>> = est
        .equations
        .iter()
        .map(|e| {
            vec![
                e.name.clone(),
                e.output.name().to_string(),
                e.samples.to_string(),
                format!("{:.5}", e.r_squared),
                num(e.residual_rms),
                format!("{:.2}", e.condition_number),
                format!("{:.2}", e.max_vif),
                e.max_lag.to_string(),
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "equation",
            "output",
            "samples",
            "R^2",
            "residual RMS",
            "cond(H scaled)",
            "max VIF",
            "max lag",
        ],
        &rows,
        2,
    ));
    s.push('\n');
    if est.warnings.is_empty() {
        s.push_str("Warnings: none\n");
    } else {
        s.push_str("Warnings:\n");
        for w in &est.warnings {
            s.push_str(&format!("  - {w}\n"));
        }
    }
    s
}

/// The body of `aeroid identify IDENT.toml [--json]`: loads, estimates and returns the text
/// to print (JSON or the human tables). Nothing is written.
pub fn run_identify(path: &Path, json: bool) -> anyhow::Result<String> {
    let loaded = load(path)?;
    if loaded.method != "ls" {
        let m = loaded.method.clone();
        return crate::methods::run_identify_with_method(path, json, &m);
    }
    let est = run_loaded(&loaded)?;
    if json {
        json_report(&loaded.method, &est)
    } else {
        Ok(text_report(&loaded, &est))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::is_input_error;

    fn repo() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    /// Published output-error estimates (tests/data/attas/published-oe.toml).
    fn published() -> BTreeMap<String, f64> {
        let text =
            std::fs::read_to_string(repo().join("tests/data/attas/published-oe.toml")).unwrap();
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
        assert!(text.contains("M_alpha") && text.contains("cond(H scaled)"));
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
        assert!(is_input_error(&e), "{e:#}");
        crate::error::one_line(&e)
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
        let e = err(d, &GOOD.replace("elevator = {", "stick = {"));
        assert!(e.contains("data.signals.stick"), "{e}");
        let e = err(d, &GOOD.replace("output = \"qdot\"", "output = \"pdot\""));
        assert!(
            e.contains("[[equation]] 1 (`M`)") && e.contains("pdot"),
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
}
