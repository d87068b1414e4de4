//! Identification files (IDENT.toml + CSV or MATLAB MAT-file records): read once into a
//! checked [`LoadedIdent`].
//!
//! ```toml
//! method = "ls"                 # optional; "ls" (equation-error least squares) is the default
//! [data]
//! files = ["maneuver1.csv", "maneuver2.csv"]   # relative to this file; one manoeuvre each
//!                               # (a `.mat` file: MATLAB v5/v7, variables as columns)
//! time = "t_s"                  # or a MAT-file matrix column: { column = "data", index = 1 }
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
//! # theta  = { column = "data", index = 8, unit = "deg" }  # a MAT-file matrix, 1-based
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
//! output = "az/V0"              # or "alphadot", "qdot", "axk", "vdot", "CZ", "CX", "Cm",
//!                               # "CL", "CD", a signal, or an expression
//! regressors = ["alpha", "elevator", "bias"]
//! ```
//!
//! The open model structure (docs/model-files.md): `[data.signals]` maps any column under any
//! name (a canonical name gets its meaning, any other is the user's signal, in any unit);
//! `[data.derived]` computes signals from others; regressors and outputs are expressions;
//! `fixed`, `start`, `bounds` per equation; `[[state]]`, `[[observation]]`, `[output_error]`,
//! `[iv]`, `[ftr]` (read by the private `modelfile` module, shared with campaign files).
//!
//! Every problem with the file or the data is an input error (exit status 2) naming the file,
//! the key (with its line), and for data the CSV file, column and row (the MAT-file,
//! variable and sample).

use crate::error::{input, Result};
use crate::method::Method;
use crate::modelfile::{
    read_model, EquationFile, FtrFile, IvFile, ModelParts, ObservationFile, OutputErrorFile,
    StateFile,
};
use crate::tomlutil::fmt_value;
use ident_ls::{
    read_record, ColumnSpec, Differentiation, Estimates, EstimationSpec, Manoeuvre, MassGeometry,
    Signal, Unit,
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
    equation: Vec<EquationFile>,
    #[serde(default)]
    state: Vec<StateFile>,
    #[serde(default)]
    observation: Vec<ObservationFile>,
    output_error: Option<OutputErrorFile>,
    iv: Option<IvFile>,
    ftr: Option<FtrFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DataToml {
    files: Vec<String>,
    /// `"t_s"`, or `{ column = "data", index = 1 }` (a MAT-file matrix column).
    time: toml::Value,
    t_start_s: Option<f64>,
    t_end_s: Option<f64>,
    airspeed_ref_mps: Option<f64>,
    alpha_vane_ahead_m: Option<f64>,
    signals: BTreeMap<String, SignalToml>,
    derived: Option<BTreeMap<String, String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SignalToml {
    column: String,
    unit: String,
    /// The 1-based column of a matrix variable of a MAT-file.
    index: Option<usize>,
}

/// `time = "t_s"`, or a matrix column of a MAT-file: `time = { column = "data", index = 1 }`.
fn time_parts(v: &toml::Value) -> std::result::Result<(String, Option<usize>), String> {
    const FORM: &str = "expected a column name (`time = \"t_s\"`) or a MAT-file matrix column (`time = { column = \"data\", index = 1 }`)";
    match v {
        toml::Value::String(s) => Ok((s.clone(), None)),
        toml::Value::Table(t) => {
            if let Some(k) = t.keys().find(|k| *k != "column" && *k != "index") {
                return Err(format!("unknown key `{k}`: {FORM}"));
            }
            let column = match t.get("column") {
                Some(toml::Value::String(s)) => s.clone(),
                _ => return Err(FORM.into()),
            };
            let index = match t.get("index") {
                None => None,
                Some(toml::Value::Integer(i)) if *i >= 1 => Some(*i as usize),
                Some(_) => return Err(format!("`index` is a 1-based column number: {FORM}")),
            };
            Ok((column, index))
        }
        _ => Err(FORM.into()),
    }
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
    /// Signals held between samples: equation error at mid-samples.
    #[serde(default)]
    held: Vec<String>,
}

/// A checked identification file: the manoeuvres (read, converted, windowed) and the spec.
#[derive(Debug, Clone)]
pub struct LoadedIdent {
    /// The identification file.
    pub path: PathBuf,
    /// Estimation method (the file's `method`, `ls` by default).
    pub method: Method,
    /// The record files (CSV or MAT-file), resolved against the identification file's
    /// directory.
    pub files: Vec<PathBuf>,
    /// One manoeuvre per file, SI.
    pub manoeuvres: Vec<Manoeuvre>,
    /// What to estimate.
    pub spec: EstimationSpec,
    /// The alpha vane's distance ahead of the reference point, when the file refers alpha to
    /// that point (`data.alpha_vane_ahead_m`), m.
    pub alpha_vane_ahead_m: Option<f64>,
    /// The time column of the records (the variable of a MAT-file).
    pub time_column: String,
    /// The 1-based column of the time in a MAT-file's matrix variable (`time = { column,
    /// index }`).
    pub time_index: Option<usize>,
    /// The column map of the records (`[data.signals]`).
    pub columns: Vec<ColumnSpec>,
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

/// Plausible ranges of an identification file's `[aircraft]` values (SI): any airplane from a
/// model of 0.1 kg to the heaviest airliners and freighters (an A380 or An-225: 6e5 kg,
/// 845 m^2, a chord of about 12 m), with margin either side. A value outside is a typo or
/// a unit mistake (tonnes typed for kg, `1e308`), not an airplane: it gave NaN estimates.
pub const IDENT_AIRCRAFT_RANGES: [(&str, f64, f64); 4] = [
    ("mass_kg", 0.1, 1.0e6),
    ("iyy_kg_m2", 1.0e-5, 1.0e9),
    ("wing_area_m2", 0.01, 2000.0),
    ("mean_chord_m", 0.01, 50.0),
];

/// Plausible reference airspeeds (`data.airspeed_ref_mps`), m/s: a model airplane at 1 m/s
/// to Mach 3.
pub const AIRSPEED_RANGE_MPS: (f64, f64) = (1.0, 1000.0);

fn check_ident_aircraft(path: &Path, text: &str, a: &AircraftToml) -> Result<()> {
    for (key, lo, hi) in IDENT_AIRCRAFT_RANGES {
        let v = match key {
            "mass_kg" => a.mass_kg,
            "iyy_kg_m2" => a.iyy_kg_m2,
            "wing_area_m2" => a.wing_area_m2,
            _ => a.mean_chord_m,
        };
        if !(lo..=hi).contains(&v) {
            return Err(crate::tomlutil::key_error(
                path,
                text,
                "aircraft",
                key,
                format!(
                    "{} is not a plausible value (expected {}..{})",
                    fmt_value(v),
                    fmt_value(lo),
                    fmt_value(hi)
                ),
            ));
        }
    }
    Ok(())
}

/// Reads and checks an identification file and its CSV records.
pub fn load(path: &Path) -> Result<LoadedIdent> {
    let file = path.display().to_string();
    let text = crate::tomlutil::read_text(path)?;
    let doc: IdentToml =
        crate::tomlutil::parse_kind(path, &text, crate::tomlutil::FileKind::Identification)?;
    let method = match doc.method.as_deref() {
        None => Method::Ls,
        Some(m) => Method::parse(m)
            .map_err(|e| input(format!("{file}: key `method`{}: {e}", at(&text, "method"))))?,
    };
    let data = &doc.data;
    if data.files.is_empty() {
        return Err(input(format!(
            "{file}: key `data.files`{}: no data files given",
            at(&text, "files")
        )));
    }
    // Signals: a canonical name keeps its meaning (and its unit must fit it); any other name
    // is the user's own signal, in any unit.
    let mut columns = Vec::new();
    for (name, s) in &data.signals {
        let unit = Unit::parse(&s.unit).map_err(|e| {
            let e = match e {
                ident_ls::IdentError::UnknownUnit { unit, known } => format!(
                    "unknown unit `{unit}`{} (known: {known})",
                    crate::tomlutil::hint(&unit, known.split(", "))
                ),
                e => e.to_string(),
            };
            input(format!(
                "{file}: key `data.signals.{name}.unit`{}: {e}",
                at(&text, name)
            ))
        })?;
        let spec = ColumnSpec {
            name: name.clone(),
            column: s.column.clone(),
            unit,
            index: s.index,
        };
        spec.check().map_err(|e| {
            let key = if Signal::parse(name).is_ok() {
                format!("data.signals.{name}.unit")
            } else {
                format!("data.signals.{name}")
            };
            input(format!("{file}: key `{key}`{}: {e}", at(&text, name)))
        })?;
        columns.push(spec);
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
                return Err(input(format!(
                    "{file}: key `data.{k}`{}: {v} is not a finite number",
                    at(&text, k)
                )));
            }
        }
    }
    if let (Some(a), Some(b)) = (data.t_start_s, data.t_end_s) {
        if b <= a {
            return Err(input(format!(
                "{file}: key `data.t_end_s`{}: the window end {b} s is not after its start {a} s",
                at(&text, "t_end_s")
            )));
        }
    }
    // Equations and the rest of the model.
    if doc.equation.is_empty() {
        return Err(input(format!(
            "{file}: no [[equation]] tables: nothing to estimate"
        )));
    }
    let mut spec = EstimationSpec::default();
    let signal_names = columns.iter().map(|c| c.name.clone()).collect();
    read_model(
        path,
        &text,
        &ModelParts {
            equations: &doc.equation,
            equation_section: "equation",
            prefix: "",
            derived: data.derived.as_ref(),
            states: &doc.state,
            observations: &doc.observation,
            output_error: doc.output_error.as_ref(),
            iv: doc.iv.as_ref(),
            ftr: doc.ftr.as_ref(),
        },
        Some(&signal_names),
        &mut spec,
    )?;
    let mut differentiation = Differentiation::default();
    if let Some(d) = &doc.differentiation {
        if let Some(h) = d.half_window_s {
            differentiation.half_window_s = h;
        }
        if let Some(p) = d.poly_order {
            differentiation.poly_order = p;
        }
        for h in &d.held {
            if !signal_names.contains(h) {
                return Err(input(format!(
                    "{file}: key `differentiation.held`{}: unknown signal `{h}` (signals: {})",
                    at(&text, "held"),
                    signal_names.iter().cloned().collect::<Vec<_>>().join(", ")
                )));
            }
        }
        spec.settings.held_inputs = d.held.clone();
    }
    if let Some(a) = &doc.aircraft {
        check_ident_aircraft(path, &text, a)?;
    }
    if let Some(v) = data.airspeed_ref_mps {
        let (lo, hi) = AIRSPEED_RANGE_MPS;
        if !(lo..=hi).contains(&v) {
            return Err(crate::tomlutil::key_error(
                path,
                &text,
                "data",
                "airspeed_ref_mps",
                format!(
                    "{} m/s is not a plausible airspeed (expected {}..{})",
                    fmt_value(v),
                    fmt_value(lo),
                    fmt_value(hi)
                ),
            ));
        }
    }
    let aircraft = doc.aircraft.as_ref().map(|a| MassGeometry {
        mass_kg: a.mass_kg,
        iyy_kg_m2: a.iyy_kg_m2,
        wing_area_m2: a.wing_area_m2,
        mean_chord_m: a.mean_chord_m,
    });
    // Records.
    let (time_column, time_index) = time_parts(&data.time)
        .map_err(|e| input(format!("{file}: key `data.time`{}: {e}", at(&text, "time"))))?;
    let time_column = time_column.as_str();
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut files = Vec::new();
    let mut manoeuvres = Vec::new();
    for f in &data.files {
        let p = dir.join(f);
        let m = read_record(&p, time_column, time_index, &columns)
            .map_err(|e| input(format!("{file}: {e}")))?;
        let m = match (data.t_start_s, data.t_end_s) {
            (None, None) => m,
            (a, b) => m
                .window(a.unwrap_or(f64::NEG_INFINITY), b.unwrap_or(f64::INFINITY))
                .map_err(|e| input(format!("{file}: [data] window: {e}")))?,
        };
        let m = ident_ls::with_derived(std::slice::from_ref(&m), &spec.derived, &differentiation)
            .map_err(|e| input(format!("{file}: [data.derived]: {e}")))?
            .into_owned()
            .remove(0);
        let m = match data.alpha_vane_ahead_m {
            None => m,
            Some(x) => ident_ls::refer_alpha(&m, x).map_err(|e| {
                input(format!(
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
            airspeed_ref_mps: data.airspeed_ref_mps,
            aircraft,
            differentiation,
            ..spec
        },
        alpha_vane_ahead_m: data.alpha_vane_ahead_m,
        time_column: time_column.to_string(),
        time_index,
        columns,
    })
}

impl LoadedIdent {
    /// Runs `method` (the file's own when `None`) on the file's manoeuvres. Errors name the
    /// identification file and keep their kind: bad data (missing signals, collinear
    /// regressors, too few samples) is an input error, a numerical failure is not.
    pub fn estimate(&self, method: Option<Method>) -> Result<Estimates> {
        let method = method.unwrap_or(self.method);
        crate::method::estimate(method, &self.manoeuvres, &self.spec)
            .map_err(|e| e.at(self.path.display()))
    }

    /// The kinematic consistency of the file's records ([`ident_ls::check_kinematics`]:
    /// alpha-vane lever arm, rate and specific-force biases), before any derivative is
    /// estimated from them. Errors are input errors naming the file (a missing signal: its
    /// `[data.signals]` table).
    pub fn check_kinematics(&self) -> Result<ident_ls::KinematicCheck> {
        ident_ls::check_kinematics(&self.manoeuvres, &self.spec.differentiation).map_err(|e| {
            let key = if matches!(e, ident_ls::IdentError::Spec(_)) {
                " [data.signals]:"
            } else {
                ""
            };
            input(format!("{}:{key} {e}", self.path.display()))
        })
    }

    /// Reads another record (a flight not used for the identification, e.g. for
    /// validation) with this file's time column and signal map, unwindowed.
    pub fn read_record(&self, flight: &Path) -> Result<Manoeuvre> {
        read_record(flight, &self.time_column, self.time_index, &self.columns)
            .map_err(|e| input(format!("{}: {e}", flight.display())))
    }
}
