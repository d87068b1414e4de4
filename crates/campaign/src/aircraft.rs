//! Aircraft files: TOML -> a validated `Aircraft` (checked once, then trusted).

use crate::error::Result;
use crate::tomlutil::read_text;
use crate::tomlutil::{fmt_value, key_error};
use aero_model::{
    ActuatorData, AeroCoefficients, Aircraft, Geometry, Limits, MassProperties, Propulsion,
};
use serde::Deserialize;
use std::path::Path;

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
pub(crate) fn check_name(name: &str) -> Result<(), String> {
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

fn check_aircraft_ranges(path: &Path, text: &str, f: &AircraftFile) -> Result<()> {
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
pub fn load_aircraft(path: &Path) -> Result<Aircraft> {
    let text = read_text(path)?;
    let f: AircraftFile =
        crate::tomlutil::parse_kind(path, &text, crate::tomlutil::FileKind::Aircraft)?;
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
