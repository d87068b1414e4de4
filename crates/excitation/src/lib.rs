//! # excitation: flight-test excitation signals
//!
//! Pure, deterministic signal generators for system-identification flight tests: a single
//! pulse, the doublet (the paper's "dipole square wave"), the 3-2-1-1 multistep, a sine and a
//! phase-continuous frequency sweep with a linear or logarithmic frequency schedule, swept in
//! either direction (Zhao et al. 2013, section 4, recommend high-to-low: 1.50 -> 0.15 rad/s).
//!
//! The crate is unit-agnostic: the amplitude is in whatever unit the caller uses (aeroid passes
//! radians); times are seconds and frequencies rad/s. An [`Excitation`] is a value you can
//! evaluate at any time ([`Excitation::value_at`]) or sample at a rate
//! ([`Excitation::sample`], [`Excitation::sample_into`] without allocation). Sample `k` is at
//! `t = k / rate`, and the value at a sample time is the value just *after* it: a step that
//! begins at `start_s` is on at `t = start_s` and off at `t = end_s`, with a tolerance of
//! [`EDGE_TOL`] of a step so that steps whose length is a multiple of the sample interval land
//! on exactly the expected samples.
//!
//! [`multisine`] designs orthogonal phase-optimised multisines (Morelli; SIDPAC `mkmsswp`):
//! harmonics of `1/T` over a band, Schroeder phases improved for a low relative peak factor.
//!
//! No file formats, no other workspace crates: `validate` returns an [`ExcitationError`] that
//! names the offending field.
//!
//! The sweep of Table 1, row 2 of the paper (|A| = 20 deg, 1.50 -> 0.15 rad/s over 50 s,
//! linear), sampled at 100 Hz over its 50 s record:
//!
//! ```
//! use excitation::{energy, rms, Excitation, Schedule};
//!
//! let a = 20.0_f64.to_radians();
//! let sweep = Excitation::Sweep {
//!     amplitude: a,
//!     start_s: 0.0,
//!     start_rad_s: 1.50,
//!     end_rad_s: 0.15,
//!     duration_s: 50.0,
//!     schedule: Schedule::Linear,
//! };
//! sweep.validate()?;
//! assert_eq!(sweep.kind(), "sweep");
//!
//! let rate_hz = 100.0;
//! let n = sweep.samples_to_end(rate_hz);
//! assert_eq!(n, 5000); // t = 0, 0.01, ..., 49.99 s
//! let x = sweep.try_sample(rate_hz, n)?;
//!
//! // Bounded by the amplitude, starting at phase zero, zero once the sweep is over.
//! assert!(x.iter().all(|v| v.abs() <= a));
//! assert_eq!(x[0], 0.0);
//! assert_eq!(sweep.value_at(50.0), 0.0);
//!
//! // High to low: 1.50 rad/s at the start, 0.15 rad/s at the end, linear in between.
//! let w = |t: f64| sweep.instantaneous_frequency_rad_s(t).unwrap();
//! assert!((w(0.0) - 1.50).abs() < 1e-12);
//! assert!((w(25.0) - 0.825).abs() < 1e-12);
//! assert!((w(49.99) - 0.15).abs() < 1e-3);
//!
//! // Phase continuity: no sample-to-sample jump above A * omega_max * dt.
//! let dt = 1.0 / rate_hz;
//! assert!(x.windows(2).all(|p| (p[1] - p[0]).abs() <= a * 1.50 * dt * 1.01));
//!
//! // The total phase of a linear sweep is (w0 + w1) T / 2 = 41.25 rad, so the samples change
//! // sign floor(41.25 / pi) = 13 times.
//! let total = sweep.total_phase_rad().unwrap();
//! assert!((total - 41.25).abs() < 1e-12);
//! let crossings = x[1..].windows(2).filter(|p| p[0] * p[1] < 0.0).count();
//! assert_eq!(crossings, (total / std::f64::consts::PI).floor() as usize);
//!
//! // Energy and RMS close to those of a sine of the same amplitude (A^2 T / 2, A / sqrt 2).
//! let e = energy(&x, dt);
//! assert!((e / (a * a * 50.0 / 2.0) - 1.0).abs() < 0.15);
//! assert!((rms(&x) / (a / 2f64.sqrt()) - 1.0).abs() < 0.08);
//!
//! // Scaling to a target response keeps the shape.
//! let half = sweep.with_amplitude(a / 2.0);
//! assert!((half.value_at(12.34) - sweep.value_at(12.34) / 2.0).abs() < 1e-15);
//! # Ok::<(), excitation::ExcitationError>(())
//! ```
#![deny(missing_docs)]

pub mod error;
pub mod multisine;
pub mod signal;

pub use error::ExcitationError;
pub use signal::{energy, rms, Excitation, Schedule, UnknownSchedule, EDGE_TOL};
