//! # spectral: spectra, frequency responses and excitation design
//!
//! Section 4 of Zhao et al. (2013) designs the excitation of a high-gain fly-by-wire
//! airliner in two parts: choose the signal type whose spectrum the control law changes
//! least (Figs. 7-8), then size a frequency sweep from the frequency responses of the terms
//! of the linear model (Fig. 9, eqs. 9-15). This crate provides the pieces and the procedure:
//!
//! - [`amplitude_spectrum`] / [`amplitude_spectrum_padded`] (realfft) and [`fourier_at`]
//!   (direct sums at chosen frequencies, e.g. on a [`log_grid`]): `|F(omega)|` with omega in
//!   rad/s, scaled as the continuous Fourier transform (see [`spectrum`] for the scaling,
//!   the windows and the discrete Parseval relation);
//! - [`compare_signals`]: loaded versus final deflection — shape correlation, band energy
//!   kept, in-band fractions, the 90 % energy band and its narrowing (see [`compare`]);
//! - [`term_responses`]: `G(i omega) = (i omega I - A)^{-1} B` of an aero-model
//!   [`aero_model::LinearModel`] and the amplitude of each term of the X, Z and M equations
//!   per unit elevator; [`fall_of`] applies eq. 10 to one curve (see [`response`]);
//! - [`design()`]: the whole procedure of Fig. 6 (see [`design`](mod@design)), returning a
//!   [`Design`] (serialisable with the `serde` feature, off by default) whose [`Recommended`]
//!   sweep pastes into a campaign ([`Recommended::to_toml_case`]).
//!
//! ```
//! use spectral::{amplitude_spectrum, fourier_at, log_grid, term_responses, Window};
//! use aero_model::{linearise, research_airliner, trim, TrimCondition};
//!
//! // A 40 s sine at 100 Hz, on FFT bin 8: |F| = A T / 2 at its frequency.
//! let (dt, n) = (0.01, 4000);
//! let w0 = 8.0 * 2.0 * std::f64::consts::PI / 40.0;
//! let x: Vec<f64> = (0..n).map(|k| 0.1 * (w0 * k as f64 * dt).sin()).collect();
//! let s = amplitude_spectrum(&x, dt, Window::Rectangular)?;
//! let (w_peak, f_peak) = s.peak(0.0).unwrap();
//! assert!((w_peak - w0).abs() < 1e-12 && (f_peak - 0.1 * 40.0 / 2.0).abs() < 1e-9);
//! // the same number from the chosen-frequency transform
//! assert!((fourier_at(&x, dt, &[w0])?[0].norm() - f_peak).abs() < 1e-9);
//!
//! // Term responses of the research airliner over 0.1-10 rad/s (Fig. 9).
//! let t = aero_model::research_trim()?;
//! let lin = linearise(&t)?;
//! let r = term_responses(&lin, &log_grid(0.1, 10.0, 50)?)?;
//! let m_alpha = r.term("M_alpha").unwrap();
//! assert!(m_alpha.amplitude[0] > m_alpha.amplitude[49]); // falls with frequency
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod accuracy;
pub mod compare;
mod complex;
pub mod design;
pub mod error;
pub mod response;
pub mod spectrum;

pub use compare::{
    compare_signals, spectra_on_grid, CompareOptions, SpectraOnGrid, SpectralComparison,
};
pub use complex::Complex64;
pub use design::{
    design, multistep_peak, AmplitudeSearch, Candidate, CandidateRun, ClosedLoopBand, Design,
    DesignCurves, DesignModes, DesignOptions, Eq10Reading, IdentificationChoice, OmegaHighTable,
    RankEntry, Recommended, TermOmegaHigh,
};
pub use error::SpectralError;
/// Signal energy `dt sum x_k^2` (the left side of Parseval), from the excitation crate.
pub use excitation::energy;
/// The complex-number crate of [`Complex64`] (as realfft uses it).
pub use num_complex;
pub use response::{
    fall_from, fall_of, state_response, term_responses, Equation, Fall, FallReference, FallScale,
    FrequencyResponses, TermResponse, STATE_NAMES,
};
pub use spectrum::{
    amplitude_at, amplitude_spectrum, amplitude_spectrum_padded, fourier_at, log_grid, Spectrum,
    Window,
};
