//! Canonical signals and the units they may be given in.
//!
//! Inside `ident-ls` every signal is SI with angles in radians; [`Unit::to_si`] converts at
//! the edge. A unit is accepted for a signal only when it measures the same quantity
//! ([`Unit::quantity`] equals [`Signal::quantity`]).

use crate::error::IdentError;
use std::fmt;

/// Standard gravity used for the `g` unit, m/s^2 (same value as `aero_model::G0_MPS2`).
pub const G0_MPS2: f64 = aero_model::G0_MPS2;
const FT_M: f64 = 0.3048;
const LBF_N: f64 = 4.448_221_615_260_5;
const SLUG_KG: f64 = 14.593_902_937_206_4;

/// What a unit (or a signal) measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Quantity {
    /// Angle (SI: rad).
    Angle,
    /// Angular rate (rad/s).
    AngularRate,
    /// Angular acceleration (rad/s^2).
    AngularAcceleration,
    /// Velocity (m/s).
    Velocity,
    /// Acceleration or specific force (m/s^2).
    Acceleration,
    /// Pressure (Pa).
    Pressure,
    /// Mass density (kg/m^3).
    Density,
    /// Force (N).
    Force,
    /// Length (m).
    Length,
    /// A pure number (coefficients, ratios, throttle fraction).
    Dimensionless,
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quantity::Angle => "angle",
            Quantity::AngularRate => "angular rate",
            Quantity::AngularAcceleration => "angular acceleration",
            Quantity::Velocity => "velocity",
            Quantity::Acceleration => "acceleration",
            Quantity::Pressure => "pressure",
            Quantity::Density => "density",
            Quantity::Force => "force",
            Quantity::Length => "length",
            Quantity::Dimensionless => "dimensionless",
        })
    }
}

/// The canonical signals of a longitudinal flight-test record (all SI, radians).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Signal {
    /// True airspeed V, m/s.
    Airspeed,
    /// Angle of attack, rad.
    Alpha,
    /// Pitch rate, rad/s.
    Q,
    /// Pitch attitude, rad.
    Theta,
    /// Elevator deflection, rad.
    Elevator,
    /// Body-z specific force at the c.g., m/s^2 (about -g in level flight).
    Az,
    /// Body-x specific force at the c.g., m/s^2.
    Ax,
    /// Specific force along the flight path (wind x axis), m/s^2.
    Axk,
    /// Pitch acceleration, rad/s^2.
    Qdot,
    /// Rate of change of the angle of attack, rad/s.
    Alphadot,
    /// Rate of change of the airspeed, m/s^2.
    Vdot,
    /// Dynamic pressure, Pa.
    Qbar,
    /// Air density, kg/m^3.
    Density,
    /// Altitude, m.
    Altitude,
    /// The loaded excitation: the signal the flight-test system injects (added to the
    /// elevator command), rad. Known exactly, it is the instrument of
    /// [`crate::iv::estimate_iv`].
    Loaded,
}

impl Signal {
    /// All signals.
    pub const ALL: [Signal; 15] = [
        Signal::Airspeed,
        Signal::Alpha,
        Signal::Q,
        Signal::Theta,
        Signal::Elevator,
        Signal::Az,
        Signal::Ax,
        Signal::Axk,
        Signal::Qdot,
        Signal::Alphadot,
        Signal::Vdot,
        Signal::Qbar,
        Signal::Density,
        Signal::Altitude,
        Signal::Loaded,
    ];

    /// The canonical name (as written in IDENT.toml `[data.signals]`).
    pub fn name(self) -> &'static str {
        match self {
            Signal::Airspeed => "airspeed",
            Signal::Alpha => "alpha",
            Signal::Q => "q",
            Signal::Theta => "theta",
            Signal::Elevator => "elevator",
            Signal::Az => "az",
            Signal::Ax => "ax",
            Signal::Axk => "axk",
            Signal::Qdot => "qdot",
            Signal::Alphadot => "alphadot",
            Signal::Vdot => "vdot",
            Signal::Qbar => "qbar",
            Signal::Density => "density",
            Signal::Altitude => "altitude",
            Signal::Loaded => "loaded",
        }
    }

    /// Parses a canonical name (see [`Signal::name`]).
    pub fn parse(s: &str) -> Result<Signal, IdentError> {
        Signal::ALL
            .iter()
            .copied()
            .find(|sig| sig.name() == s)
            .ok_or_else(|| IdentError::UnknownName {
                what: "signal",
                name: s.to_string(),
                expected: Signal::ALL.map(Signal::name).join(", "),
            })
    }

    /// The quantity this signal measures.
    pub fn quantity(self) -> Quantity {
        match self {
            Signal::Airspeed => Quantity::Velocity,
            Signal::Alpha | Signal::Theta | Signal::Elevator | Signal::Loaded => Quantity::Angle,
            Signal::Q | Signal::Alphadot => Quantity::AngularRate,
            Signal::Qdot => Quantity::AngularAcceleration,
            Signal::Az | Signal::Ax | Signal::Axk | Signal::Vdot => Quantity::Acceleration,
            Signal::Qbar => Quantity::Pressure,
            Signal::Density => Quantity::Density,
            Signal::Altitude => Quantity::Length,
        }
    }
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A unit a column may be given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[allow(missing_docs)]
pub enum Unit {
    Deg,
    Rad,
    DegPerS,
    RadPerS,
    DegPerS2,
    RadPerS2,
    MPerS,
    FtPerS,
    Knot,
    G,
    MPerS2,
    FtPerS2,
    Pa,
    LbfPerFt2,
    KgPerM3,
    SlugPerFt3,
    Newton,
    Lbf,
    Metre,
    Foot,
    /// A pure number (`1`).
    One,
}

const UNIT_TABLE: [(&str, Unit); 21] = [
    ("deg", Unit::Deg),
    ("rad", Unit::Rad),
    ("deg/s", Unit::DegPerS),
    ("rad/s", Unit::RadPerS),
    ("deg/s^2", Unit::DegPerS2),
    ("rad/s^2", Unit::RadPerS2),
    ("m/s", Unit::MPerS),
    ("ft/s", Unit::FtPerS),
    ("kt", Unit::Knot),
    ("g", Unit::G),
    ("m/s^2", Unit::MPerS2),
    ("ft/s^2", Unit::FtPerS2),
    ("Pa", Unit::Pa),
    ("lbf/ft^2", Unit::LbfPerFt2),
    ("kg/m^3", Unit::KgPerM3),
    ("slug/ft^3", Unit::SlugPerFt3),
    ("N", Unit::Newton),
    ("lbf", Unit::Lbf),
    ("m", Unit::Metre),
    ("ft", Unit::Foot),
    ("1", Unit::One),
];

impl Unit {
    /// Parses a unit string. Accepted (case-sensitive): `deg`, `rad`, `deg/s`, `rad/s`,
    /// `deg/s^2`, `rad/s^2`, `m/s`, `ft/s`, `kt`, `g`, `m/s^2`, `ft/s^2`, `Pa`, `lbf/ft^2`,
    /// `kg/m^3`, `slug/ft^3`, `N`, `lbf`, `m`, `ft`, `1` (a pure number); also the aliases `s2` for `s^2`,
    /// `m3`/`ft3`/`ft2` without the caret, `kn`/`kts` for `kt`, `psf` for `lbf/ft^2`.
    pub fn parse(s: &str) -> Result<Unit, IdentError> {
        let t = s.trim();
        let norm = match t {
            "kts" | "kn" => "kt".to_string(),
            "psf" => "lbf/ft^2".to_string(),
            "-" | "none" => "1".to_string(),
            _ => t
                .replace("s2", "s^2")
                .replace("m3", "m^3")
                .replace("ft3", "ft^3")
                .replace("ft2", "ft^2")
                .replace("^^", "^"),
        };
        UNIT_TABLE
            .iter()
            .find(|(n, _)| *n == norm)
            .map(|(_, u)| *u)
            .ok_or_else(|| IdentError::UnknownUnit {
                unit: s.to_string(),
                known: UNIT_TABLE.map(|(n, _)| n).join(", "),
            })
    }

    /// The canonical spelling.
    pub fn name(self) -> &'static str {
        UNIT_TABLE
            .iter()
            .find(|(_, u)| *u == self)
            .map(|(n, _)| *n)
            .unwrap_or("?")
    }

    /// The factor that converts a value in this unit to SI (radians for angles).
    pub fn si_factor(self) -> f64 {
        let deg = std::f64::consts::PI / 180.0;
        match self {
            Unit::Deg | Unit::DegPerS | Unit::DegPerS2 => deg,
            Unit::Rad | Unit::RadPerS | Unit::RadPerS2 => 1.0,
            Unit::MPerS
            | Unit::MPerS2
            | Unit::Pa
            | Unit::KgPerM3
            | Unit::Newton
            | Unit::Metre
            | Unit::One => 1.0,
            Unit::FtPerS | Unit::FtPerS2 | Unit::Foot => FT_M,
            Unit::Knot => 1852.0 / 3600.0,
            Unit::G => G0_MPS2,
            Unit::LbfPerFt2 => LBF_N / (FT_M * FT_M),
            Unit::SlugPerFt3 => SLUG_KG / (FT_M * FT_M * FT_M),
            Unit::Lbf => LBF_N,
        }
    }

    /// Converts `v` in this unit to SI.
    #[inline]
    pub fn to_si(self, v: f64) -> f64 {
        v * self.si_factor()
    }

    /// What the unit measures.
    pub fn quantity(self) -> Quantity {
        match self {
            Unit::Deg | Unit::Rad => Quantity::Angle,
            Unit::DegPerS | Unit::RadPerS => Quantity::AngularRate,
            Unit::DegPerS2 | Unit::RadPerS2 => Quantity::AngularAcceleration,
            Unit::MPerS | Unit::FtPerS | Unit::Knot => Quantity::Velocity,
            Unit::G | Unit::MPerS2 | Unit::FtPerS2 => Quantity::Acceleration,
            Unit::Pa | Unit::LbfPerFt2 => Quantity::Pressure,
            Unit::KgPerM3 | Unit::SlugPerFt3 => Quantity::Density,
            Unit::Newton | Unit::Lbf => Quantity::Force,
            Unit::Metre | Unit::Foot => Quantity::Length,
            Unit::One => Quantity::Dimensionless,
        }
    }

    /// Checks that this unit fits `signal`; the error names the signal.
    pub fn check_for(self, signal: Signal) -> Result<(), IdentError> {
        if self.quantity() == signal.quantity() {
            Ok(())
        } else {
            Err(IdentError::UnitMismatch {
                signal: signal.name().to_string(),
                unit: self.name().to_string(),
                unit_quantity: self.quantity().to_string(),
                signal_quantity: signal.quantity().to_string(),
            })
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
