//! Errors of the validation crate.

use thiserror::Error;

/// Everything that can go wrong in `ccar60-validate`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ValidationError {
    /// A tolerance value is missing its physical meaning (not positive, not finite).
    #[error("invalid tolerance `{key}` = {value}: {reason}")]
    InvalidTolerance {
        /// The key as the tolerance file spells it (`phugoid.period_pct`, ...).
        key: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A test-plan value is out of range.
    #[error("invalid test plan `{key}` = {value}: {reason}")]
    InvalidPlan {
        /// The field of [`crate::TestPlan`] (`dt_s`, `phugoid_record_s`, ...).
        key: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// The time history handed to the damped-sinusoid estimator cannot be fitted.
    #[error("no oscillation to fit in {signal}: {reason}")]
    NoOscillation {
        /// Which time history (`reference phugoid airspeed`, ...).
        signal: String,
        /// What is missing (too short, flat, less than one cycle, ...).
        reason: String,
    },
    /// Input data are malformed (lengths, non-finite samples, time not increasing).
    #[error("bad data in {what}: {reason}")]
    BadData {
        /// Which series or record column.
        what: String,
        /// What is wrong, with the row where it applies.
        reason: String,
    },
    /// The linear model is unusable (non-finite entries, no phugoid pair).
    #[error("bad model: {0}")]
    BadModel(String),
    /// The airframe simulation or mode extraction failed.
    #[error("airframe: {0}")]
    Aero(#[from] aero_model::AeroError),
}
