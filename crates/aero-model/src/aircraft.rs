//! Aircraft data: mass, geometry, aerodynamic polynomials, propulsion and actuator.
//!
//! All values are SI and radians. Rates are non-dimensionalised by `c / (2 V)`
//! (`q_hat = q c / 2V`, `alphadot_hat = alphadot c / 2V`). Elevator deflection is
//! positive trailing edge down, so `cm_de < 0` and `cl_de > 0`.

use crate::error::AeroError;

/// Mass and inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Pitch moment of inertia about the c.g., kg m^2.
    pub iyy_kg_m2: f64,
}

/// Reference geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Wing reference area, m^2.
    pub wing_area_m2: f64,
    /// Mean aerodynamic chord, m.
    pub mean_chord_m: f64,
}

/// Aerodynamic coefficients (per rad, rates per unit of the hatted rate).
///
/// `CL = cl0 + cl_alpha a + cl_alpha2 a^2 + cl_q q_hat + cl_alphadot ad_hat + cl_de de`,
/// `CD = cd0 + cd_k CL_s^2` with `CL_s` the static part (without the rate terms),
/// `Cm = cm0 + cm_alpha a + cm_alpha2 a^2 + cm_q q_hat + cm_alphadot ad_hat + cm_de de`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(missing_docs)]
pub struct AeroCoefficients {
    pub cl0: f64,
    pub cl_alpha: f64,
    pub cl_alpha2: f64,
    pub cl_q: f64,
    pub cl_alphadot: f64,
    pub cl_de: f64,
    pub cd0: f64,
    pub cd_k: f64,
    pub cm0: f64,
    pub cm_alpha: f64,
    pub cm_alpha2: f64,
    pub cm_q: f64,
    pub cm_alphadot: f64,
    pub cm_de: f64,
}

/// Propulsion with a fixed throttle: `T = T_trim (V / V_trim)^n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Propulsion {
    /// Inclination of the thrust line above the body x axis, rad.
    pub thrust_angle_rad: f64,
    /// Exponent `n` of the thrust-speed law (negative: thrust falls with speed).
    pub thrust_speed_exponent: f64,
    /// Distance of the thrust line below the c.g., m (positive: thrust pitches nose up).
    pub thrust_offset_m: f64,
}

/// Elevator actuator data (used by the control-law crate; trim checks the position limit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorData {
    /// First-order lag time constant, s.
    pub time_constant_s: f64,
    /// Rate limit, rad/s.
    pub rate_limit_rad_s: f64,
    /// Position limit (symmetric), rad.
    pub position_limit_rad: f64,
}

/// Validity limits of the aerodynamic data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Highest angle of attack of the aerodynamic data (stall), rad.
    pub alpha_max_rad: f64,
}

/// A complete longitudinal aircraft description.
#[derive(Debug, Clone, PartialEq)]
pub struct Aircraft {
    /// Display name.
    pub name: String,
    /// Mass and inertia.
    pub mass: MassProperties,
    /// Reference geometry.
    pub geometry: Geometry,
    /// Aerodynamic polynomials.
    pub aero: AeroCoefficients,
    /// Propulsion.
    pub propulsion: Propulsion,
    /// Elevator actuator.
    pub actuator: ActuatorData,
    /// Validity limits.
    pub limits: Limits,
}

fn positive(key: &'static str, v: f64) -> Result<(), AeroError> {
    if !v.is_finite() || v <= 0.0 {
        return Err(AeroError::InvalidParameter {
            key,
            value: v,
            reason: "must be a finite positive number",
        });
    }
    Ok(())
}

fn finite(key: &'static str, v: f64) -> Result<(), AeroError> {
    if !v.is_finite() {
        return Err(AeroError::InvalidParameter {
            key,
            value: v,
            reason: "must be finite",
        });
    }
    Ok(())
}

impl Aircraft {
    /// Checks every value for physical sense; the first offending key is named.
    pub fn validate(&self) -> Result<(), AeroError> {
        positive("mass.mass_kg", self.mass.mass_kg)?;
        positive("mass.iyy_kg_m2", self.mass.iyy_kg_m2)?;
        positive("geometry.wing_area_m2", self.geometry.wing_area_m2)?;
        positive("geometry.mean_chord_m", self.geometry.mean_chord_m)?;
        let a = &self.aero;
        for (k, v) in [
            ("aero.cl0", a.cl0),
            ("aero.cl_alpha2", a.cl_alpha2),
            ("aero.cl_q", a.cl_q),
            ("aero.cl_alphadot", a.cl_alphadot),
            ("aero.cl_de", a.cl_de),
            ("aero.cm0", a.cm0),
            ("aero.cm_alpha", a.cm_alpha),
            ("aero.cm_alpha2", a.cm_alpha2),
            ("aero.cm_q", a.cm_q),
            ("aero.cm_alphadot", a.cm_alphadot),
            ("aero.cm_de", a.cm_de),
        ] {
            finite(k, v)?;
        }
        positive("aero.cl_alpha", a.cl_alpha)?;
        positive("aero.cd0", a.cd0)?;
        if !a.cd_k.is_finite() || a.cd_k < 0.0 {
            return Err(AeroError::InvalidParameter {
                key: "aero.cd_k",
                value: a.cd_k,
                reason: "must be finite and >= 0",
            });
        }
        if a.cm_de == 0.0 {
            return Err(AeroError::InvalidParameter {
                key: "aero.cm_de",
                value: 0.0,
                reason: "the elevator must have pitch authority",
            });
        }
        let p = &self.propulsion;
        finite("propulsion.thrust_angle_deg", p.thrust_angle_rad)?;
        if p.thrust_angle_rad.abs() > 0.5 {
            return Err(AeroError::InvalidParameter {
                key: "propulsion.thrust_angle_deg",
                value: p.thrust_angle_rad.to_degrees(),
                reason: "must lie within +-28 deg",
            });
        }
        finite("propulsion.thrust_speed_exponent", p.thrust_speed_exponent)?;
        if p.thrust_speed_exponent.abs() > 5.0 {
            return Err(AeroError::InvalidParameter {
                key: "propulsion.thrust_speed_exponent",
                value: p.thrust_speed_exponent,
                reason: "must lie within -5..5",
            });
        }
        finite("propulsion.thrust_offset_m", p.thrust_offset_m)?;
        positive("actuator.time_constant_s", self.actuator.time_constant_s)?;
        positive("actuator.rate_limit_deg_s", self.actuator.rate_limit_rad_s)?;
        positive(
            "actuator.position_limit_deg",
            self.actuator.position_limit_rad,
        )?;
        if self.actuator.position_limit_rad > std::f64::consts::FRAC_PI_2 {
            return Err(AeroError::InvalidParameter {
                key: "actuator.position_limit_deg",
                value: self.actuator.position_limit_rad.to_degrees(),
                reason: "must be below 90 deg",
            });
        }
        positive("limits.alpha_max_deg", self.limits.alpha_max_rad)?;
        Ok(())
    }
}
