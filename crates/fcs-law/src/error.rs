//! Errors of the control-law crate.

use thiserror::Error;

/// Everything that can go wrong in `fcs-law`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FcsError {
    /// A gain is negative, not finite, or beyond [`crate::MAX_GAIN`].
    #[error("invalid control-law gain `{key}`: {} (must lie in 0..{})", fmt_gain(*value), crate::MAX_GAIN)]
    InvalidGain {
        /// The gain's key.
        key: &'static str,
        /// Its value.
        value: f64,
    },
    /// The sample interval is not a positive finite number.
    #[error("invalid sample interval {0} s")]
    InvalidStep(f64),
    /// A batch of flights ([`crate::simulate_closed_loop_batch`]) with a different number of
    /// excitations and noise models.
    #[error("a batch of {flights} flights with {noise_models} noise models (one per flight)")]
    BatchShape {
        /// Number of excitations.
        flights: usize,
        /// Number of noise models.
        noise_models: usize,
    },
    /// The airframe model failed (divergence, linearisation).
    #[error(transparent)]
    Model(#[from] aero_model::AeroError),
}

/// A gain as a message prints it: exponent form when huge or tiny (`1e308`, not 309 digits).
fn fmt_gain(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
