//! Errors of the control-law crate.

use thiserror::Error;

/// Everything that can go wrong in `fcs-law`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FcsError {
    /// A gain is negative or not finite.
    #[error("invalid control-law gain `{key}`: {value} (must be finite and >= 0)")]
    InvalidGain {
        /// The gain's key.
        key: &'static str,
        /// Its value.
        value: f64,
    },
    /// The sample interval is not a positive finite number.
    #[error("invalid sample interval {0} s")]
    InvalidStep(f64),
    /// The airframe model failed (divergence, linearisation).
    #[error(transparent)]
    Model(#[from] aero_model::AeroError),
}
