//! Errors of the spectral crate.

use thiserror::Error;

/// Everything that can go wrong in `spectral`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SpectralError {
    /// A signal is too short to analyse.
    #[error("signal `{name}` has {len} samples, at least {min} are needed")]
    TooShort {
        /// Which signal.
        name: &'static str,
        /// Its length.
        len: usize,
        /// The minimum.
        min: usize,
    },
    /// A signal holds a NaN or an infinity.
    #[error("signal `{name}` has a non-finite value at sample {index}")]
    NonFinite {
        /// Which signal.
        name: &'static str,
        /// The first bad sample.
        index: usize,
    },
    /// Two signals that must have the same length do not.
    #[error("signals `{a}` ({len_a} samples) and `{b}` ({len_b} samples) differ in length")]
    LengthMismatch {
        /// First signal.
        a: &'static str,
        /// Its length.
        len_a: usize,
        /// Second signal.
        b: &'static str,
        /// Its length.
        len_b: usize,
    },
    /// A parameter (option, frequency, band) is out of range.
    #[error("invalid `{key}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        key: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The linear model's `sI - A` is singular at a frequency of the grid (a pole on the
    /// imaginary axis).
    #[error("sI - A is singular at omega = {omega_rad_s} rad/s")]
    Singular {
        /// The frequency, rad/s.
        omega_rad_s: f64,
    },
    /// A design step could not be completed.
    #[error("design step `{step}` failed: {reason}")]
    Design {
        /// The step (`modes`, `amplitude`, ...).
        step: &'static str,
        /// Why.
        reason: String,
    },
    /// The airframe model failed (modes, linearisation).
    #[error(transparent)]
    Model(#[from] aero_model::AeroError),
    /// The closed-loop simulation failed (divergence, invalid law).
    #[error(transparent)]
    Closedloop(#[from] fcs_law::FcsError),
    /// An excitation is invalid.
    #[error(transparent)]
    Excitation(#[from] excitation::ExcitationError),
}
