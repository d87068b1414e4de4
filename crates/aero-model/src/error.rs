//! Errors of the airframe model.

use thiserror::Error;

/// Everything that can go wrong in `aero-model`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum AeroError {
    /// An aircraft or flight-condition value is outside its physical range.
    #[error("invalid value for `{key}`: {value} ({reason})")]
    InvalidParameter {
        /// Name of the parameter, as the aircraft file spells it.
        key: &'static str,
        /// The value that was rejected.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// No trimmed flight exists at the requested condition.
    #[error("no trim at {airspeed_mps} m/s, {altitude_m} m, flight path {flight_path_deg} deg: {reason}")]
    NoTrim {
        /// Requested airspeed.
        airspeed_mps: f64,
        /// Requested altitude.
        altitude_m: f64,
        /// Requested flight-path angle.
        flight_path_deg: f64,
        /// What made the trim fail (too slow, elevator limit, ...).
        reason: String,
    },
    /// The mode extraction did not find the expected eigen-structure.
    #[error("mode extraction failed: {0}")]
    Modes(String),
    /// A simulation diverged (non-finite state).
    #[error("simulation diverged at t = {t_s:.3} s: {reason}")]
    Diverged {
        /// Time of the first non-finite state.
        t_s: f64,
        /// Which state left the model's range.
        reason: String,
    },
}
