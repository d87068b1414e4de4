//! Errors of the excitation generators.

use thiserror::Error;

/// Everything that can go wrong when checking or sampling an excitation.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ExcitationError {
    /// A field of an [`Excitation`](crate::Excitation) is outside its admissible range.
    #[error("invalid `{field}` of the {kind} excitation: {value} ({reason})")]
    InvalidField {
        /// Kind of excitation, as [`Excitation::kind`](crate::Excitation::kind) spells it.
        kind: &'static str,
        /// Name of the offending field, exactly as the enum variant spells it
        /// (`amplitude`, `start_s`, `width_s`, `step_s`, `omega_rad_s`, `start_rad_s`,
        /// `end_rad_s`, `duration_s`).
        field: &'static str,
        /// The value that was rejected.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// The sample rate is not usable for this excitation.
    #[error("invalid `sample_rate_hz` for the {kind} excitation: {value} Hz ({reason})")]
    InvalidSampleRate {
        /// Kind of excitation, as [`Excitation::kind`](crate::Excitation::kind) spells it.
        kind: &'static str,
        /// The rejected sample rate in Hz.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
}

impl ExcitationError {
    /// The name of the offending field (`"sample_rate_hz"` for a bad sample rate).
    pub fn field(&self) -> &'static str {
        match self {
            ExcitationError::InvalidField { field, .. } => field,
            ExcitationError::InvalidSampleRate { .. } => "sample_rate_hz",
        }
    }

    /// The rejected value.
    pub fn value(&self) -> f64 {
        match self {
            ExcitationError::InvalidField { value, .. }
            | ExcitationError::InvalidSampleRate { value, .. } => *value,
        }
    }
}
