//! Aircraft and campaign files: TOML -> validated plan (checked once, then trusted).

use crate::error::input_error;
use crate::fsio::read_text;
use crate::tomlutil::{fmt_value, key_error, key_error_nth, parse};
use aero_model::{
    ActuatorData, AeroCoefficients, Aircraft, Channel, Geometry, Limits, MassProperties,
    NoiseModel, Propulsion, TrimCondition,
};
use excitation::{Excitation, Schedule};
use fcs_law::{ControlLaw, FbwGains, SimpleGains};
use ident_ls::{
    Differentiation, EquationSpec, EstimationSpec, MassGeometry, OutputKind, Regressor,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- aircraft file

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AircraftFile {
    name: String,
    mass: MassFile,
    geometry: GeometryFile,
    aero: AeroFile,
    propulsion: PropulsionFile,
    actuator: ActuatorFile,
    #[serde(default)]
    limits: Option<LimitsFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MassFile {
    mass_kg: f64,
    iyy_kg_m2: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometryFile {
    wing_area_m2: f64,
    mean_chord_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AeroFile {
    cl0: f64,
    cl_alpha: f64,
    #[serde(default)]
    cl_alpha2: f64,
    cl_q: f64,
    #[serde(default)]
    cl_alphadot: f64,
    cl_de: f64,
    cd0: f64,
    cd_k: f64,
    cm0: f64,
    cm_alpha: f64,
    #[serde(default)]
    cm_alpha2: f64,
    cm_q: f64,
    cm_alphadot: f64,
    cm_de: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PropulsionFile {
    thrust_angle_deg: f64,
    thrust_speed_exponent: f64,
    #[serde(default)]
    thrust_offset_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorFile {
    time_constant_s: f64,
    rate_limit_deg_s: f64,
    position_limit_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    alpha_max_deg: f64,
}

/// Longest name (campaign, aircraft, case) accepted, in characters.
pub const MAX_NAME_CHARS: usize = 200;

/// A name must be non-empty, at most [`MAX_NAME_CHARS`] long and on one line: names go into
/// reports, directory names and one-line errors.
fn check_name(name: &str) -> Result<(), String> {
    if name.trim().is_empty() {
        return Err("the name is empty".into());
    }
    let n = name.chars().count();
    if n > MAX_NAME_CHARS {
        return Err(format!(
            "the name is {n} characters long (at most {MAX_NAME_CHARS})"
        ));
    }
    if name.chars().any(char::is_control) {
        return Err("the name contains a control character (newline, tab...)".into());
    }
    Ok(())
}

/// Physically plausible ranges of the aircraft file's values, in the file's units (checked
/// after `Aircraft::validate`, which rejects non-finite and non-positive values): a value
/// outside them is a unit mistake or a typo, not an airplane.
const AIRCRAFT_RANGES: [(&str, &str, f64, f64); 8] = [
    ("mass", "mass_kg", 100.0, 2.0e6),
    ("mass", "iyy_kg_m2", 10.0, 1.0e10),
    ("geometry", "wing_area_m2", 1.0, 2000.0),
    ("geometry", "mean_chord_m", 0.1, 50.0),
    ("actuator", "time_constant_s", 1e-4, 5.0),
    ("actuator", "rate_limit_deg_s", 0.1, 1000.0),
    ("actuator", "position_limit_deg", 0.1, 90.0),
    ("limits", "alpha_max_deg", 1.0, 45.0),
];

fn check_aircraft_ranges(path: &Path, text: &str, f: &AircraftFile) -> anyhow::Result<()> {
    let value = |key: &str| match key {
        "mass_kg" => Some(f.mass.mass_kg),
        "iyy_kg_m2" => Some(f.mass.iyy_kg_m2),
        "wing_area_m2" => Some(f.geometry.wing_area_m2),
        "mean_chord_m" => Some(f.geometry.mean_chord_m),
        "time_constant_s" => Some(f.actuator.time_constant_s),
        "rate_limit_deg_s" => Some(f.actuator.rate_limit_deg_s),
        "position_limit_deg" => Some(f.actuator.position_limit_deg),
        "alpha_max_deg" => f.limits.as_ref().map(|l| l.alpha_max_deg),
        _ => None,
    };
    for (section, key, lo, hi) in AIRCRAFT_RANGES {
        let Some(v) = value(key) else { continue };
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            return Err(key_error(
                path,
                text,
                section,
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
    if !(f.propulsion.thrust_angle_deg.is_finite() && f.propulsion.thrust_angle_deg.abs() <= 30.0) {
        return Err(key_error(
            path,
            text,
            "propulsion",
            "thrust_angle_deg",
            format!(
                "{} is not a plausible value (expected -30..30)",
                fmt_value(f.propulsion.thrust_angle_deg)
            ),
        ));
    }
    Ok(())
}

/// Reads and validates an aircraft file.
pub fn load_aircraft(path: &Path) -> anyhow::Result<Aircraft> {
    let text = read_text(path)?;
    let f: AircraftFile = parse(path, &text)?;
    check_name(&f.name).map_err(|m| key_error(path, &text, "", "name", m))?;
    for (key, v) in [
        ("rate_limit_deg_s", f.actuator.rate_limit_deg_s),
        ("position_limit_deg", f.actuator.position_limit_deg),
    ] {
        // Checked here, in the file's unit (Aircraft::validate would quote rad).
        if !(v.is_finite() && v > 0.0) {
            return Err(key_error(
                path,
                &text,
                "actuator",
                key,
                format!("{} must be a finite positive number", fmt_value(v)),
            ));
        }
    }
    let ac = Aircraft {
        name: f.name.clone(),
        mass: MassProperties {
            mass_kg: f.mass.mass_kg,
            iyy_kg_m2: f.mass.iyy_kg_m2,
        },
        geometry: Geometry {
            wing_area_m2: f.geometry.wing_area_m2,
            mean_chord_m: f.geometry.mean_chord_m,
        },
        aero: AeroCoefficients {
            cl0: f.aero.cl0,
            cl_alpha: f.aero.cl_alpha,
            cl_alpha2: f.aero.cl_alpha2,
            cl_q: f.aero.cl_q,
            cl_alphadot: f.aero.cl_alphadot,
            cl_de: f.aero.cl_de,
            cd0: f.aero.cd0,
            cd_k: f.aero.cd_k,
            cm0: f.aero.cm0,
            cm_alpha: f.aero.cm_alpha,
            cm_alpha2: f.aero.cm_alpha2,
            cm_q: f.aero.cm_q,
            cm_alphadot: f.aero.cm_alphadot,
            cm_de: f.aero.cm_de,
        },
        propulsion: Propulsion {
            thrust_angle_rad: f.propulsion.thrust_angle_deg.to_radians(),
            thrust_speed_exponent: f.propulsion.thrust_speed_exponent,
            thrust_offset_m: f.propulsion.thrust_offset_m,
        },
        actuator: ActuatorData {
            time_constant_s: f.actuator.time_constant_s,
            rate_limit_rad_s: f.actuator.rate_limit_deg_s.to_radians(),
            position_limit_rad: f.actuator.position_limit_deg.to_radians(),
        },
        limits: Limits {
            alpha_max_rad: f
                .limits
                .as_ref()
                .map(|l| l.alpha_max_deg)
                .unwrap_or(15.0)
                .to_radians(),
        },
    };
    if let Err(e) = ac.validate() {
        let (section, key) = match &e {
            aero_model::AeroError::InvalidParameter { key, .. } => {
                key.split_once('.').unwrap_or(("", key))
            }
            _ => ("", ""),
        };
        return Err(key_error(path, &text, section, key, e));
    }
    check_aircraft_ranges(path, &text, &f)?;
    Ok(ac)
}

// ---------------------------------------------------------------- campaign file

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    name: String,
    aircraft: String,
    #[serde(default = "default_rate")]
    sample_rate_hz: f64,
    trim: TrimFile,
    fcs: FcsFile,
    #[serde(default)]
    sensors: Option<SensorsFile>,
    #[serde(default)]
    identification: Option<IdentificationFile>,
    #[serde(default)]
    validation: Option<ValidationFile>,
    #[serde(default)]
    case: Vec<CaseFile>,
}

fn default_rate() -> f64 {
    100.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrimFile {
    airspeed_mps: f64,
    altitude_m: f64,
    #[serde(default)]
    flight_path_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FcsFile {
    law: String,
    k_fn: Option<f64>,
    k_nz1: Option<f64>,
    k_q1: Option<f64>,
    k_q: Option<f64>,
    k_alpha: Option<f64>,
    k_nz: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsFile {
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    noise: BTreeMap<String, f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IdentificationFile {
    #[serde(default)]
    method: Option<String>,
    airspeed_ref_mps: Option<f64>,
    #[serde(default)]
    equation: Vec<EquationFile>,
}

/// One `[[equation]]` table (shared with the identification file's format).
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct EquationFile {
    /// Equation name (`Z`, `M`, `X`, ...).
    pub name: String,
    /// Output (`az/V0`, `alphadot`, `qdot`, `axk`, `vdot`, `CZ`, `CX`, `Cm`).
    pub output: String,
    /// Regressor names.
    pub regressors: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ValidationFile {
    #[serde(default)]
    tolerances: Option<String>,
    #[serde(default)]
    enabled: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    name: String,
    record_s: f64,
    excitation: ExcitationFile,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct ExcitationFile {
    kind: String,
    amplitude_deg: f64,
    #[serde(default)]
    start_s: f64,
    start_rad_s: Option<f64>,
    end_rad_s: Option<f64>,
    omega_rad_s: Option<f64>,
    duration_s: Option<f64>,
    step_s: Option<f64>,
    width_s: Option<f64>,
    schedule: Option<String>,
}

/// One case of a campaign, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct CasePlan {
    /// Case name.
    pub name: String,
    /// Record length, s.
    pub record_s: f64,
    /// Number of samples of the record.
    pub samples: usize,
    /// The loaded excitation (amplitude in radians).
    pub excitation: Excitation,
}

/// Validation settings of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationPlan {
    /// The tolerance set.
    pub tolerances: ccar60_validate::ToleranceSet,
    /// Where it was read from.
    pub tolerances_path: Option<PathBuf>,
}

/// A validated campaign: everything checked, nothing left to fail on input.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Campaign name.
    pub name: String,
    /// The campaign file.
    pub path: PathBuf,
    /// The aircraft file.
    pub aircraft_path: PathBuf,
    /// The aircraft.
    pub aircraft: Aircraft,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Trim condition.
    pub trim: TrimCondition,
    /// Control law.
    pub law: ControlLaw,
    /// Sensor noise (SI) and the base seed.
    pub noise: NoiseModel,
    /// Sensor noise as written (CSV column -> std in the column's unit), for reports.
    pub noise_columns: BTreeMap<String, f64>,
    /// Identification method name (`ls` by default).
    pub method: String,
    /// What to identify.
    pub identification: EstimationSpec,
    /// Validation settings (None: no validation).
    pub validation: Option<ValidationPlan>,
    /// The cases.
    pub cases: Vec<CasePlan>,
}

impl Plan {
    /// Sample interval, s.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }
    /// Finds a case by name.
    pub fn case(&self, name: &str) -> anyhow::Result<&CasePlan> {
        self.cases.iter().find(|c| c.name == name).ok_or_else(|| {
            let names: Vec<&str> = self.cases.iter().map(|c| c.name.as_str()).collect();
            input_error(format!(
                "{}: no case named `{name}` (cases: {})",
                self.path.display(),
                names.join(", ")
            ))
        })
    }
}

/// The CSV column names of the flight record and the channel and unit factor (SI per column unit).
pub const NOISE_COLUMNS: [(&str, Channel, f64); 11] = [
    ("airspeed_mps", Channel::Airspeed, 1.0),
    ("alpha_deg", Channel::Alpha, std::f64::consts::PI / 180.0),
    ("q_dps", Channel::Q, std::f64::consts::PI / 180.0),
    ("theta_deg", Channel::Theta, std::f64::consts::PI / 180.0),
    ("altitude_m", Channel::Altitude, 1.0),
    ("ax_mps2", Channel::Ax, 1.0),
    ("az_mps2", Channel::Az, 1.0),
    ("axk_mps2", Channel::Axk, 1.0),
    ("nz_g", Channel::Nz, 1.0),
    ("de_deg", Channel::Elevator, std::f64::consts::PI / 180.0),
    (
        "de_loaded_deg",
        Channel::ElevatorLoaded,
        std::f64::consts::PI / 180.0,
    ),
];

/// The default identification of the paper's model (X, Z and M equations of eq. 3-5).
pub fn default_equations() -> Vec<EquationSpec> {
    use Regressor::*;
    vec![
        EquationSpec {
            name: "X".into(),
            output: OutputKind::Axk,
            regressors: vec![Airspeed, Alpha, Elevator, Bias],
        },
        EquationSpec {
            name: "Z".into(),
            output: OutputKind::AzOverV0,
            regressors: vec![Airspeed, Alpha, Q, Elevator, Bias],
        },
        EquationSpec {
            name: "M".into(),
            output: OutputKind::Qdot,
            regressors: vec![Airspeed, Alpha, Q, Elevator, Bias],
        },
    ]
}

/// Converts `[[equation]]` tables; errors name the file and the equation.
pub fn equations_from_files(
    path: &Path,
    text: &str,
    eqs: &[EquationFile],
    section: &str,
) -> anyhow::Result<Vec<EquationSpec>> {
    let mut out = Vec::with_capacity(eqs.len());
    let mut seen = std::collections::BTreeSet::new();
    for e in eqs {
        if e.name.trim().is_empty() {
            return Err(key_error(
                path,
                text,
                section,
                "name",
                "an equation needs a name",
            ));
        }
        if !seen.insert(e.name.clone()) {
            return Err(key_error(
                path,
                text,
                section,
                "name",
                format!("equation `{}` is given twice", e.name),
            ));
        }
        let output = OutputKind::parse(&e.output).map_err(|err| {
            key_error(
                path,
                text,
                section,
                "output",
                format!("equation `{}`: {err}", e.name),
            )
        })?;
        if e.regressors.is_empty() {
            return Err(key_error(
                path,
                text,
                section,
                "regressors",
                format!("equation `{}` has no regressors", e.name),
            ));
        }
        let mut regs = Vec::with_capacity(e.regressors.len());
        for r in &e.regressors {
            let reg = Regressor::parse(r).map_err(|err| {
                key_error(
                    path,
                    text,
                    section,
                    "regressors",
                    format!("equation `{}`: {err}", e.name),
                )
            })?;
            if regs.contains(&reg) {
                return Err(key_error(
                    path,
                    text,
                    section,
                    "regressors",
                    format!("equation `{}`: regressor `{r}` is given twice", e.name),
                ));
            }
            regs.push(reg);
        }
        out.push(EquationSpec {
            name: e.name.clone(),
            output,
            regressors: regs,
        });
    }
    Ok(out)
}

fn excitation_from(path: &Path, text: &str, ci: usize, c: &CaseFile) -> anyhow::Result<Excitation> {
    let e = &c.excitation;
    let err = |key: &str, msg: String| {
        key_error_nth(
            path,
            text,
            "case",
            ci,
            key,
            format!("case `{}`: {msg}", c.name),
        )
    };
    let need = |v: Option<f64>, key: &str| {
        v.ok_or_else(|| err(key, format!("excitation kind `{}` needs `{key}`", e.kind)))
    };
    let a = e.amplitude_deg.to_radians();
    let unused = |keys: &[(&str, bool)]| -> anyhow::Result<()> {
        for (k, present) in keys {
            if *present {
                return Err(err(
                    k,
                    format!("`{k}` does not apply to excitation kind `{}`", e.kind),
                ));
            }
        }
        Ok(())
    };
    let ex = match e.kind.as_str() {
        "sweep" => {
            unused(&[
                ("omega_rad_s", e.omega_rad_s.is_some()),
                ("step_s", e.step_s.is_some()),
                ("width_s", e.width_s.is_some()),
            ])?;
            let schedule = match e.schedule.as_deref() {
                None => Schedule::Linear,
                Some(s) => s
                    .parse::<Schedule>()
                    .map_err(|x| err("schedule", x.to_string()))?,
            };
            Excitation::Sweep {
                amplitude: a,
                start_s: e.start_s,
                start_rad_s: need(e.start_rad_s, "start_rad_s")?,
                end_rad_s: need(e.end_rad_s, "end_rad_s")?,
                duration_s: need(e.duration_s, "duration_s")?,
                schedule,
            }
        }
        "sine" => Excitation::Sine {
            amplitude: a,
            start_s: e.start_s,
            omega_rad_s: need(e.omega_rad_s, "omega_rad_s")?,
            duration_s: need(e.duration_s, "duration_s")?,
        },
        "3211" => Excitation::ThreeTwoOneOne {
            amplitude: a,
            start_s: e.start_s,
            step_s: need(e.step_s, "step_s")?,
        },
        "doublet" => Excitation::Doublet {
            amplitude: a,
            start_s: e.start_s,
            step_s: need(e.step_s, "step_s")?,
        },
        "pulse" => Excitation::Pulse {
            amplitude: a,
            start_s: e.start_s,
            width_s: need(e.width_s, "width_s")?,
        },
        other => {
            return Err(err(
                "kind",
                format!("unknown excitation kind `{other}` (sweep, 3211, doublet, pulse, sine)"),
            ));
        }
    };
    if !e.amplitude_deg.is_finite() || e.amplitude_deg.abs() > 90.0 {
        return Err(err(
            "amplitude_deg",
            format!(
                "amplitude {} deg is not a physical elevator amplitude",
                fmt_value(e.amplitude_deg)
            ),
        ));
    }
    ex.validate().map_err(|x| err(x.field(), x.to_string()))?;
    Ok(ex)
}

fn law_from(path: &Path, text: &str, f: &FcsFile) -> anyhow::Result<ControlLaw> {
    let law = match f.law.as_str() {
        "fbw" => {
            let d = FbwGains::default();
            ControlLaw::Fbw(FbwGains {
                k_fn: f.k_fn.unwrap_or(d.k_fn),
                k_nz1: f.k_nz1.unwrap_or(d.k_nz1),
                k_q1: f.k_q1.unwrap_or(d.k_q1),
                k_q: f.k_q.unwrap_or(d.k_q),
                k_alpha: f.k_alpha.unwrap_or(d.k_alpha),
                k_nz: f.k_nz.unwrap_or(d.k_nz),
            })
        }
        "simple" => {
            for (k, v) in [
                ("k_fn", f.k_fn),
                ("k_nz1", f.k_nz1),
                ("k_q1", f.k_q1),
                ("k_nz", f.k_nz),
            ] {
                if v.is_some() {
                    return Err(key_error(
                        path,
                        text,
                        "fcs",
                        k,
                        "this gain belongs to the fbw law, not the simple law",
                    ));
                }
            }
            let d = SimpleGains::default();
            ControlLaw::Simple(SimpleGains {
                k_alpha: f.k_alpha.unwrap_or(d.k_alpha),
                k_q: f.k_q.unwrap_or(d.k_q),
            })
        }
        "open-loop" => {
            let any = [f.k_fn, f.k_nz1, f.k_q1, f.k_q, f.k_alpha, f.k_nz]
                .iter()
                .any(Option::is_some);
            if any {
                return Err(key_error(
                    path,
                    text,
                    "fcs",
                    "law",
                    "open loop takes no gains",
                ));
            }
            ControlLaw::OpenLoop
        }
        other => {
            return Err(key_error(
                path,
                text,
                "fcs",
                "law",
                format!("unknown law `{other}` (fbw, simple, open-loop)"),
            ))
        }
    };
    law.validate().map_err(|e| {
        let key = match &e {
            fcs_law::FcsError::InvalidGain { key, .. } => *key,
            _ => "law",
        };
        key_error(path, text, "fcs", key, e)
    })?;
    Ok(law)
}

fn resolve(base: &Path, rel: &str) -> PathBuf {
    let p = Path::new(rel);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// The file that `section.key` of the file at `path` names (relative to it), which must exist.
fn existing_file(
    path: &Path,
    text: &str,
    section: &str,
    key: &str,
    rel: &str,
) -> anyhow::Result<PathBuf> {
    let p = resolve(path, rel);
    if !p.is_file() {
        return Err(key_error(
            path,
            text,
            section,
            key,
            format!("no such file: {}", p.display()),
        ));
    }
    Ok(p)
}

/// Reads a tolerance set file.
pub fn load_tolerances(path: &Path) -> anyhow::Result<ccar60_validate::ToleranceSet> {
    let text = read_text(path)?;
    let t: ccar60_validate::ToleranceSet = parse(path, &text)?;
    t.validate()
        .map_err(|e| input_error(format!("{}: {e}", path.display())))?;
    Ok(t)
}

/// Reads a campaign file (and the aircraft and tolerance files it names) into a [`Plan`].
pub fn load_campaign(path: &Path) -> anyhow::Result<Plan> {
    let text = read_text(path)?;
    let f: CampaignFile = parse(path, &text)?;
    check_name(&f.name).map_err(|m| key_error(path, &text, "", "name", m))?;
    let num = |section: &str, key: &str, v: f64, ok: bool, why: &str| -> anyhow::Result<()> {
        if v.is_finite() && ok {
            Ok(())
        } else {
            Err(key_error(
                path,
                &text,
                section,
                key,
                format!("{} {why}", fmt_value(v)),
            ))
        }
    };
    num(
        "",
        "sample_rate_hz",
        f.sample_rate_hz,
        f.sample_rate_hz > 0.0 && f.sample_rate_hz <= 10_000.0,
        "must lie in (0, 10000] Hz",
    )?;
    num(
        "trim",
        "airspeed_mps",
        f.trim.airspeed_mps,
        f.trim.airspeed_mps > 1.0 && f.trim.airspeed_mps < 400.0,
        "must lie within 1..400 m/s",
    )?;
    num(
        "trim",
        "altitude_m",
        f.trim.altitude_m,
        (-500.0..=20_000.0).contains(&f.trim.altitude_m),
        "must lie within -500..20000 m",
    )?;
    num(
        "trim",
        "flight_path_deg",
        f.trim.flight_path_deg,
        f.trim.flight_path_deg.abs() <= 20.0,
        "must lie within +-20 deg",
    )?;
    let aircraft_path = existing_file(path, &text, "", "aircraft", &f.aircraft)?;
    let aircraft = load_aircraft(&aircraft_path)?;
    let law = law_from(path, &text, &f.fcs)?;

    let mut noise = NoiseModel::none();
    let mut noise_columns = BTreeMap::new();
    if let Some(s) = &f.sensors {
        noise.seed = s.seed;
        for (col, &std) in &s.noise {
            let Some((_, ch, k)) = NOISE_COLUMNS.iter().find(|(c, _, _)| c == col) else {
                let names: Vec<&str> = NOISE_COLUMNS.iter().map(|c| c.0).collect();
                return Err(key_error(
                    path,
                    &text,
                    "sensors.noise",
                    col,
                    format!("unknown column (columns: {})", names.join(", ")),
                ));
            };
            if !(std.is_finite() && std >= 0.0) {
                return Err(key_error(
                    path,
                    &text,
                    "sensors.noise",
                    col,
                    format!("standard deviation {std} must be finite and >= 0"),
                ));
            }
            noise.std[*ch as usize] = std * k;
            noise_columns.insert(col.clone(), std);
        }
    }

    let (method, airspeed_ref, equations) = match &f.identification {
        Some(i) => {
            let eqs = if i.equation.is_empty() {
                default_equations()
            } else {
                equations_from_files(path, &text, &i.equation, "identification.equation")?
            };
            if let Some(v) = i.airspeed_ref_mps {
                num(
                    "identification",
                    "airspeed_ref_mps",
                    v,
                    v > 1.0,
                    "must be a positive airspeed",
                )?;
            }
            (
                i.method.clone().unwrap_or_else(|| "ls".into()),
                i.airspeed_ref_mps,
                eqs,
            )
        }
        None => ("ls".to_string(), None, default_equations()),
    };
    crate::methods::check_method_name(&method)
        .map_err(|e| key_error(path, &text, "identification", "method", e))?;
    let identification = EstimationSpec {
        equations,
        airspeed_ref_mps: airspeed_ref,
        aircraft: Some(MassGeometry {
            mass_kg: aircraft.mass.mass_kg,
            iyy_kg_m2: aircraft.mass.iyy_kg_m2,
            wing_area_m2: aircraft.geometry.wing_area_m2,
            mean_chord_m: aircraft.geometry.mean_chord_m,
        }),
        differentiation: Differentiation::default(),
    };

    let validation = match &f.validation {
        Some(v) if v.enabled == Some(false) => None,
        Some(ValidationFile {
            tolerances: Some(t),
            ..
        }) => {
            let tp = existing_file(path, &text, "validation", "tolerances", t)?;
            Some(ValidationPlan {
                tolerances: load_tolerances(&tp)?,
                tolerances_path: Some(tp),
            })
        }
        _ => Some(ValidationPlan {
            tolerances: ccar60_validate::ToleranceSet::ccar60(),
            tolerances_path: None,
        }),
    };

    if f.case.is_empty() {
        return Err(input_error(format!(
            "{}: the campaign has no [[case]]",
            path.display()
        )));
    }
    let mut cases = Vec::with_capacity(f.case.len());
    let mut names = std::collections::BTreeSet::new();
    let mut slugs = BTreeMap::new();
    for (ci, c) in f.case.iter().enumerate() {
        // An error at `case.<key>` of this (the ci-th) case.
        let err = |key: &str, msg: String| key_error_nth(path, &text, "case", ci, key, msg);
        check_name(&c.name).map_err(|m| err("name", format!("case {}: {m}", ci + 1)))?;
        if !names.insert(c.name.clone()) {
            return Err(err("name", format!("case `{}` is given twice", c.name)));
        }
        // Cases are written to directories named after them: two names must not share one.
        let slug = crate::runcmd::slug(&c.name, 0, 1);
        if slug.is_empty() {
            return Err(err(
                "name",
                format!(
                    "case `{}`: the name needs a letter or digit (it names the case's output directory)",
                    c.name
                ),
            ));
        }
        if let Some(other) = slugs.insert(slug.clone(), c.name.clone()) {
            return Err(err(
                "name",
                format!(
                    "cases `{other}` and `{}` would share the output directory `{slug}`",
                    c.name
                ),
            ));
        }
        if !(c.record_s.is_finite() && c.record_s > 0.0 && c.record_s <= 3600.0) {
            return Err(err(
                "record_s",
                format!(
                    "case `{}`: record length {} s must lie in (0, 3600]",
                    c.name,
                    fmt_value(c.record_s)
                ),
            ));
        }
        let excitation = excitation_from(path, &text, ci, c)?;
        excitation
            .check_sample_rate(f.sample_rate_hz)
            .map_err(|x| {
                // The sample rate is the campaign's; the frequency that breaks it is the case's.
                let key = match x.field() {
                    "sample_rate_hz" => "excitation",
                    k => k,
                };
                err(key, format!("case `{}`: {x}", c.name))
            })?;
        let samples = (c.record_s * f.sample_rate_hz).round() as usize;
        if samples < 10 {
            return Err(err(
                "record_s",
                format!("case `{}`: {samples} samples are too few", c.name),
            ));
        }
        cases.push(CasePlan {
            name: c.name.clone(),
            record_s: c.record_s,
            samples,
            excitation,
        });
    }

    Ok(Plan {
        name: f.name,
        path: path.to_path_buf(),
        aircraft_path,
        aircraft,
        sample_rate_hz: f.sample_rate_hz,
        trim: TrimCondition {
            airspeed_mps: f.trim.airspeed_mps,
            altitude_m: f.trim.altitude_m,
            flight_path_rad: f.trim.flight_path_deg.to_radians(),
        },
        law,
        noise,
        noise_columns,
        method,
        identification,
        validation,
        cases,
    })
}
