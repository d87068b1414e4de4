//! The excitation signals and their sampling.

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use crate::error::ExcitationError;
use crate::multisine::{Multisine, Spectrum};

/// The value of a designed multisine (peak 1) scaled by `amplitude`, `tau` into its window.
fn multisine_value(m: &Multisine, amplitude: f64, tau: f64) -> f64 {
    amplitude * m.value_at(tau)
}

/// Tolerance on step and window edges, as a fraction of the step (or of the window length for
/// sines and sweeps).
///
/// A sample time `t` that is within `EDGE_TOL` steps *before* an edge is treated as lying on
/// the edge, so that a step that starts at `start_s + j step_s` is on at the sample
/// `k / rate` that equals that time in exact arithmetic, even if floating point puts the sample
/// a few ulps early. `1e-8` of a step is far below one sample interval for any practical rate
/// (a 1000 s window sampled at 100 kHz still has 1e-5 s = 1 sample of tolerance only at the
/// extreme), and far above the rounding error of `k / rate` for records of up to 1e6 samples per
/// step.
pub const EDGE_TOL: f64 = 1e-8;

/// Frequency schedule of a [`Excitation::Sweep`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Schedule {
    /// The instantaneous frequency changes linearly with time:
    /// `omega(tau) = w0 + (w1 - w0) tau / T`.
    #[default]
    Linear,
    /// The instantaneous frequency changes exponentially with time (its logarithm is linear):
    /// `omega(tau) = w0 (w1 / w0)^(tau / T)`. Spends equal time per octave.
    Logarithmic,
}

impl Schedule {
    /// Lower-case name: `"linear"` or `"logarithmic"`.
    pub fn name(self) -> &'static str {
        match self {
            Schedule::Linear => "linear",
            Schedule::Logarithmic => "logarithmic",
        }
    }
}

impl fmt::Display for Schedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error of [`Schedule::from_str`]: the text is not a schedule name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown sweep schedule `{0}` (expected `linear` or `logarithmic`/`log`)")]
pub struct UnknownSchedule(pub String);

impl FromStr for Schedule {
    type Err = UnknownSchedule;

    /// Accepts `linear`/`lin` and `logarithmic`/`log`/`exponential`, in any case.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "linear" | "lin" => Ok(Schedule::Linear),
            "logarithmic" | "log" | "exponential" | "exp" => Ok(Schedule::Logarithmic),
            _ => Err(UnknownSchedule(s.to_string())),
        }
    }
}

/// A flight-test excitation signal.
///
/// Amplitudes are in whatever unit the caller uses (aeroid passes radians of elevator or
/// pitch-stick command); times are in seconds, frequencies in rad/s. Every signal is zero
/// outside its active window `[start_s, end_s)`.
///
/// Sample-point convention: the value at time `t` is the value of the signal just *after* `t`,
/// so a step that begins at `start_s` is on at `t = start_s` and off at `t = end_s`
/// (see [`EDGE_TOL`] for the floating-point tolerance on edges).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Excitation {
    /// One step of height `amplitude` from start_s lasting width_s.
    ///
    /// ```
    /// use excitation::Excitation;
    ///
    /// // 2 units for 0.3 s from 0.2 s, at 10 Hz
    /// let p = Excitation::Pulse { amplitude: 2.0, start_s: 0.2, width_s: 0.3 };
    /// assert_eq!(p.sample(10.0, 7), [0.0, 0.0, 2.0, 2.0, 2.0, 0.0, 0.0]);
    /// ```
    Pulse {
        /// Height of the step (signed).
        amplitude: f64,
        /// Time the step begins, s.
        start_s: f64,
        /// Length of the step, s.
        width_s: f64,
    },
    /// The paper's "dipole square wave": +A for step_s then -A for step_s.
    ///
    /// ```
    /// use excitation::Excitation;
    ///
    /// let d = Excitation::Doublet { amplitude: 1.0, start_s: 0.0, step_s: 0.2 };
    /// assert_eq!(d.sample(10.0, 5), [1.0, 1.0, -1.0, -1.0, 0.0]);
    /// assert_eq!(d.end_s(), 0.4);
    /// ```
    Doublet {
        /// Height A of each half (signed: a negative value starts with the negative half).
        amplitude: f64,
        /// Time the first half begins, s.
        start_s: f64,
        /// Length of each half, s.
        step_s: f64,
    },
    /// 3-2-1-1: +A for 3 step_s, -A for 2, +A for 1, -A for 1 (total 7 step_s).
    ///
    /// ```
    /// use excitation::Excitation;
    ///
    /// let m = Excitation::ThreeTwoOneOne { amplitude: 0.5, start_s: 0.0, step_s: 1.0 };
    /// assert_eq!(m.sample(1.0, 8), [0.5, 0.5, 0.5, -0.5, -0.5, 0.5, -0.5, 0.0]);
    /// assert_eq!(m.kind(), "3211");
    /// ```
    ThreeTwoOneOne {
        /// Height A of each step (signed).
        amplitude: f64,
        /// Time the first step begins, s.
        start_s: f64,
        /// Length of the unit step, s (the manoeuvre lasts 7 step_s).
        step_s: f64,
    },
    /// A sin(omega (t - start_s)) over duration_s.
    ///
    /// ```
    /// use excitation::Excitation;
    ///
    /// let w = std::f64::consts::PI; // rad/s: a 2 s period
    /// let s = Excitation::Sine { amplitude: 3.0, start_s: 1.0, omega_rad_s: w, duration_s: 4.0 };
    /// assert_eq!(s.value_at(1.0), 0.0); // starts at phase zero
    /// assert!((s.value_at(1.5) - 3.0).abs() < 1e-12); // a quarter period later
    /// assert_eq!(s.value_at(5.0), 0.0); // off after the window
    /// ```
    Sine {
        /// Amplitude A (signed).
        amplitude: f64,
        /// Time the sine begins (at phase zero), s.
        start_s: f64,
        /// Angular frequency, rad/s.
        omega_rad_s: f64,
        /// Length of the active window, s.
        duration_s: f64,
    },
    /// Phase-continuous frequency sweep A sin(phi(t)), phi(start)=0, instantaneous frequency
    /// going from start_rad_s to end_rad_s (either direction: high-to-low is allowed and is what the
    /// paper recommends) over duration_s, with a linear or logarithmic schedule.
    ///
    /// ```
    /// use excitation::{Excitation, Schedule};
    ///
    /// // the paper's high-to-low sweep, 1.50 -> 0.15 rad/s over 50 s, logarithmic here
    /// let s = Excitation::Sweep {
    ///     amplitude: 1.0, start_s: 0.0, start_rad_s: 1.5, end_rad_s: 0.15, duration_s: 50.0,
    ///     schedule: Schedule::Logarithmic,
    /// };
    /// s.validate()?;
    /// let w = |t| s.instantaneous_frequency_rad_s(t).unwrap();
    /// assert!((w(0.0) - 1.5).abs() < 1e-12);
    /// assert!((w(25.0) - (1.5f64 * 0.15).sqrt()).abs() < 1e-12); // geometric mean half-way
    /// assert_eq!(s.frequency_band_rad_s(), Some((0.15, 1.5)));
    /// # Ok::<(), excitation::ExcitationError>(())
    /// ```
    Sweep {
        /// Amplitude A (signed).
        amplitude: f64,
        /// Time the sweep begins (at phase zero), s.
        start_s: f64,
        /// Instantaneous frequency at `start_s`, rad/s.
        start_rad_s: f64,
        /// Instantaneous frequency reached at `start_s + duration_s`, rad/s.
        end_rad_s: f64,
        /// Length of the sweep, s.
        duration_s: f64,
        /// How the frequency moves from `start_rad_s` to `end_rad_s`.
        schedule: Schedule,
    },
    /// An optimised multisine of period `duration_s` over `[low_rad_s, high_rad_s]` with a
    /// flat amplitude spectrum, scaled to peak `|amplitude|` (see
    /// [`Multisine::design`](crate::multisine::Multisine::design): harmonics of
    /// `1 / duration_s`, Schroeder phases improved for a low relative peak factor), one period
    /// from `start_s`. Deterministic: the variant stores the design parameters and the signal
    /// is designed from them when sampled ([`sample_into`](Self::sample_into) designs once
    /// per call; [`value_at`](Self::value_at) designs at every call, so sample instead).
    ///
    /// ```
    /// use excitation::Excitation;
    ///
    /// let m = Excitation::Multisine {
    ///     amplitude: 1.0, start_s: 0.0, low_rad_s: 0.15, high_rad_s: 2.5, duration_s: 50.0,
    /// };
    /// m.validate()?;
    /// let x = m.try_sample(100.0, 6000)?;
    /// let peak = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    /// assert!((peak - 1.0).abs() < 0.02);
    /// assert!(x[5000..].iter().all(|v| *v == 0.0)); // one period, then off
    /// assert!(m.relative_peak_factor().unwrap() < 1.6);
    /// # Ok::<(), excitation::ExcitationError>(())
    /// ```
    Multisine {
        /// Peak amplitude (signed: a negative value flips the signal).
        amplitude: f64,
        /// Time the multisine begins, s.
        start_s: f64,
        /// Low edge of the band, rad/s.
        low_rad_s: f64,
        /// High edge of the band, rad/s.
        high_rad_s: f64,
        /// Period and length of the active window, s.
        duration_s: f64,
    },
}

/// Levels (in units of the amplitude) of the successive steps of a doublet.
const DOUBLET_LEVELS: [f64; 2] = [1.0, -1.0];
/// Levels (in units of the amplitude) of the successive unit steps of a 3-2-1-1.
const LEVELS_3211: [f64; 7] = [1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0];

fn check_finite(
    kind: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), ExcitationError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ExcitationError::InvalidField {
            kind,
            field,
            value,
            reason: "must be finite",
        })
    }
}

fn check_positive(
    kind: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), ExcitationError> {
    check_finite(kind, field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ExcitationError::InvalidField {
            kind,
            field,
            value,
            reason: "must be strictly positive",
        })
    }
}

fn check_start(kind: &'static str, value: f64) -> Result<(), ExcitationError> {
    check_finite(kind, "start_s", value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ExcitationError::InvalidField {
            kind,
            field: "start_s",
            value,
            reason: "must not be negative",
        })
    }
}

/// Index of the step containing `t` for a train of `n` steps of length `step` from `start`,
/// or `None` outside the train (or if the arithmetic is not finite).
#[inline]
fn step_index(t: f64, start: f64, step: f64, n: usize) -> Option<usize> {
    let u = (t - start) / step + EDGE_TOL;
    if !u.is_finite() || u < 0.0 {
        return None;
    }
    let i = u.floor();
    if i < n as f64 {
        Some(i as usize)
    } else {
        None
    }
}

/// Time since `start` if `t` lies in `[start, start + duration)`, else `None`.
#[inline]
fn window_tau(t: f64, start: f64, duration: f64) -> Option<f64> {
    let tau = t - start;
    let u = tau / duration + EDGE_TOL;
    if !u.is_finite() || !(0.0..1.0).contains(&u) {
        return None;
    }
    Some(tau.max(0.0))
}

/// Phase of a sweep `tau` seconds after its start.
#[inline]
fn sweep_phase(w0: f64, w1: f64, t_len: f64, schedule: Schedule, tau: f64) -> f64 {
    match schedule {
        Schedule::Linear => w0 * tau + (w1 - w0) * tau * tau / (2.0 * t_len),
        Schedule::Logarithmic => {
            let l = (w1 / w0).ln();
            if l == 0.0 {
                w0 * tau
            } else {
                // w0 T / ln(r) * (r^(tau/T) - 1), written with expm1 so that it stays accurate
                // when r is close to 1.
                w0 * t_len * (tau / t_len * l).exp_m1() / l
            }
        }
    }
}

/// Instantaneous frequency of a sweep `tau` seconds after its start.
#[inline]
fn sweep_frequency(w0: f64, w1: f64, t_len: f64, schedule: Schedule, tau: f64) -> f64 {
    match schedule {
        Schedule::Linear => w0 + (w1 - w0) * tau / t_len,
        Schedule::Logarithmic => w0 * (tau / t_len * (w1 / w0).ln()).exp(),
    }
}

impl Excitation {
    /// Checks every field: all must be finite, `start_s >= 0`, lengths (`width_s`, `step_s`,
    /// `duration_s`) and frequencies strictly positive, and the end time finite. The error
    /// names the offending field as the variant spells it. The amplitude may be negative
    /// (a signal that starts in the negative sense) or zero.
    pub fn validate(&self) -> Result<(), ExcitationError> {
        let kind = self.kind();
        check_finite(kind, "amplitude", self.amplitude())?;
        check_start(kind, self.start_s())?;
        let length_field = match *self {
            Excitation::Pulse { width_s, .. } => {
                check_positive(kind, "width_s", width_s)?;
                ("width_s", width_s)
            }
            Excitation::Doublet { step_s, .. } | Excitation::ThreeTwoOneOne { step_s, .. } => {
                check_positive(kind, "step_s", step_s)?;
                ("step_s", step_s)
            }
            Excitation::Sine {
                omega_rad_s,
                duration_s,
                ..
            } => {
                check_positive(kind, "omega_rad_s", omega_rad_s)?;
                check_positive(kind, "duration_s", duration_s)?;
                ("duration_s", duration_s)
            }
            Excitation::Sweep {
                start_rad_s,
                end_rad_s,
                duration_s,
                ..
            } => {
                check_positive(kind, "start_rad_s", start_rad_s)?;
                check_positive(kind, "end_rad_s", end_rad_s)?;
                check_positive(kind, "duration_s", duration_s)?;
                ("duration_s", duration_s)
            }
            Excitation::Multisine {
                low_rad_s,
                high_rad_s,
                duration_s,
                ..
            } => {
                // The checks of the design, without designing (validation stays cheap).
                check_positive(kind, "low_rad_s", low_rad_s)?;
                check_positive(kind, "high_rad_s", high_rad_s)?;
                check_positive(kind, "duration_s", duration_s)?;
                let w0 = 2.0 * PI / duration_s;
                if high_rad_s <= low_rad_s || (high_rad_s / w0).floor() < (low_rad_s / w0).ceil() {
                    return Err(ExcitationError::InvalidField {
                        kind,
                        field: "high_rad_s",
                        value: high_rad_s,
                        reason: "the band must be increasing and hold a harmonic of 1/duration_s",
                    });
                }
                ("duration_s", duration_s)
            }
        };
        if !self.end_s().is_finite() {
            return Err(ExcitationError::InvalidField {
                kind,
                field: length_field.0,
                value: length_field.1,
                reason: "the end time start_s + duration overflows",
            });
        }
        Ok(())
    }

    /// Short name of the kind: `"pulse"`, `"doublet"`, `"3211"`, `"sine"`, `"sweep"` or
    /// `"multisine"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Excitation::Pulse { .. } => "pulse",
            Excitation::Doublet { .. } => "doublet",
            Excitation::ThreeTwoOneOne { .. } => "3211",
            Excitation::Sine { .. } => "sine",
            Excitation::Sweep { .. } => "sweep",
            Excitation::Multisine { .. } => "multisine",
        }
    }

    /// The (signed) amplitude; the signal never exceeds its absolute value.
    pub fn amplitude(&self) -> f64 {
        match *self {
            Excitation::Pulse { amplitude, .. }
            | Excitation::Doublet { amplitude, .. }
            | Excitation::ThreeTwoOneOne { amplitude, .. }
            | Excitation::Sine { amplitude, .. }
            | Excitation::Sweep { amplitude, .. }
            | Excitation::Multisine { amplitude, .. } => amplitude,
        }
    }

    /// Time the active window begins, s.
    pub fn start_s(&self) -> f64 {
        match *self {
            Excitation::Pulse { start_s, .. }
            | Excitation::Doublet { start_s, .. }
            | Excitation::ThreeTwoOneOne { start_s, .. }
            | Excitation::Sine { start_s, .. }
            | Excitation::Sweep { start_s, .. }
            | Excitation::Multisine { start_s, .. } => start_s,
        }
    }

    /// Length of the active window, s: `width_s`, `2 step_s`, `7 step_s` or `duration_s`.
    pub fn duration_s(&self) -> f64 {
        match *self {
            Excitation::Pulse { width_s, .. } => width_s,
            Excitation::Doublet { step_s, .. } => DOUBLET_LEVELS.len() as f64 * step_s,
            Excitation::ThreeTwoOneOne { step_s, .. } => LEVELS_3211.len() as f64 * step_s,
            Excitation::Sine { duration_s, .. }
            | Excitation::Sweep { duration_s, .. }
            | Excitation::Multisine { duration_s, .. } => duration_s,
        }
    }

    /// End of the active window, `start_s + duration_s`, s (the signal is zero from here on).
    pub fn end_s(&self) -> f64 {
        self.start_s() + self.duration_s()
    }

    /// Whether `t_s` lies in the active window `[start_s, end_s)` (with the edge tolerance of
    /// [`EDGE_TOL`]).
    pub fn is_active(&self, t_s: f64) -> bool {
        match *self {
            Excitation::Pulse {
                start_s, width_s, ..
            } => step_index(t_s, start_s, width_s, 1).is_some(),
            Excitation::Doublet {
                start_s, step_s, ..
            } => step_index(t_s, start_s, step_s, DOUBLET_LEVELS.len()).is_some(),
            Excitation::ThreeTwoOneOne {
                start_s, step_s, ..
            } => step_index(t_s, start_s, step_s, LEVELS_3211.len()).is_some(),
            Excitation::Sine {
                start_s,
                duration_s,
                ..
            }
            | Excitation::Sweep {
                start_s,
                duration_s,
                ..
            }
            | Excitation::Multisine {
                start_s,
                duration_s,
                ..
            } => window_tau(t_s, start_s, duration_s).is_some(),
        }
    }

    /// Value of the signal just after `t_s`; zero outside `[start_s, end_s)`.
    ///
    /// Never panics: for an excitation that fails [`validate`](Self::validate) the value is
    /// whatever the formulas give (possibly zero or NaN).
    pub fn value_at(&self, t_s: f64) -> f64 {
        match *self {
            Excitation::Pulse {
                amplitude,
                start_s,
                width_s,
            } => match step_index(t_s, start_s, width_s, 1) {
                Some(_) => amplitude,
                None => 0.0,
            },
            Excitation::Doublet {
                amplitude,
                start_s,
                step_s,
            } => match step_index(t_s, start_s, step_s, DOUBLET_LEVELS.len()) {
                Some(i) => amplitude * DOUBLET_LEVELS[i],
                None => 0.0,
            },
            Excitation::ThreeTwoOneOne {
                amplitude,
                start_s,
                step_s,
            } => match step_index(t_s, start_s, step_s, LEVELS_3211.len()) {
                Some(i) => amplitude * LEVELS_3211[i],
                None => 0.0,
            },
            Excitation::Sine { amplitude, .. } | Excitation::Sweep { amplitude, .. } => {
                match self.phase_rad(t_s) {
                    Some(phi) => amplitude * phi.sin(),
                    None => 0.0,
                }
            }
            Excitation::Multisine {
                start_s,
                duration_s,
                ..
            } => match (
                window_tau(t_s, start_s, duration_s),
                self.multisine_design(),
            ) {
                (Some(tau), Some(Ok(m))) => multisine_value(&m, self.amplitude(), tau),
                _ => 0.0,
            },
        }
    }

    /// The multisine of a [`Excitation::Multisine`], designed from its parameters (scaled to
    /// peak 1: the variant's amplitude multiplies it); `None` for the other kinds.
    ///
    /// # Errors
    /// The band or duration that [`Multisine::design`](crate::multisine::Multisine::design)
    /// rejects, named as the variant spells the field.
    pub fn multisine_design(&self) -> Option<Result<Multisine, ExcitationError>> {
        match *self {
            Excitation::Multisine {
                low_rad_s,
                high_rad_s,
                duration_s,
                ..
            } => Some(
                Multisine::design(low_rad_s, high_rad_s, duration_s, 1.0, 1, &Spectrum::Flat)
                    .map(|mut v| v.remove(0))
                    .map_err(|e| match e {
                        ExcitationError::InvalidField {
                            field,
                            value,
                            reason,
                            ..
                        } => {
                            let field = match (field, value) {
                                ("band_rad_s", v) if v == low_rad_s => "low_rad_s",
                                ("band_rad_s", _) => "high_rad_s",
                                (f, _) => f,
                            };
                            ExcitationError::InvalidField {
                                kind: "multisine",
                                field,
                                value,
                                reason,
                            }
                        }
                        other => other,
                    }),
            ),
            _ => None,
        }
    }

    /// The relative peak factor of a multisine
    /// ([`Multisine::relative_peak_factor`](crate::multisine::Multisine::relative_peak_factor));
    /// `None` for the other kinds and for a multisine that fails to design.
    pub fn relative_peak_factor(&self) -> Option<f64> {
        self.multisine_design()
            .and_then(Result::ok)
            .map(|m| m.relative_peak_factor())
    }

    /// Phase `phi(t)` of a sine or sweep inside its window (`phi(start_s) = 0`), rad;
    /// `None` for square waves and outside the window.
    pub fn phase_rad(&self, t_s: f64) -> Option<f64> {
        match *self {
            Excitation::Sine {
                start_s,
                omega_rad_s,
                duration_s,
                ..
            } => window_tau(t_s, start_s, duration_s).map(|tau| omega_rad_s * tau),
            Excitation::Sweep {
                start_s,
                start_rad_s,
                end_rad_s,
                duration_s,
                schedule,
                ..
            } => window_tau(t_s, start_s, duration_s)
                .map(|tau| sweep_phase(start_rad_s, end_rad_s, duration_s, schedule, tau)),
            _ => None,
        }
    }

    /// Total phase swept over the whole window, rad (`phi(end_s)` in the limit): `omega T`
    /// for a sine, `(w0 + w1) T / 2` for a linear sweep, `T (w1 - w0) / ln(w1 / w0)` for a
    /// logarithmic one. `None` for square waves. The number of zero crossings inside the
    /// window (not counting the one at `start_s`) is `floor(total / pi)` (minus one if the
    /// total is an exact multiple of pi).
    pub fn total_phase_rad(&self) -> Option<f64> {
        match *self {
            Excitation::Sine {
                omega_rad_s,
                duration_s,
                ..
            } => Some(omega_rad_s * duration_s),
            Excitation::Sweep {
                start_rad_s,
                end_rad_s,
                duration_s,
                schedule,
                ..
            } => Some(sweep_phase(
                start_rad_s,
                end_rad_s,
                duration_s,
                schedule,
                duration_s,
            )),
            _ => None,
        }
    }

    /// Instantaneous frequency `d phi / dt` of a sine or sweep inside its window, rad/s;
    /// `None` for square waves and outside the window.
    pub fn instantaneous_frequency_rad_s(&self, t_s: f64) -> Option<f64> {
        match *self {
            Excitation::Sine {
                start_s,
                omega_rad_s,
                duration_s,
                ..
            } => window_tau(t_s, start_s, duration_s).map(|_| omega_rad_s),
            Excitation::Sweep {
                start_s,
                start_rad_s,
                end_rad_s,
                duration_s,
                schedule,
                ..
            } => window_tau(t_s, start_s, duration_s)
                .map(|tau| sweep_frequency(start_rad_s, end_rad_s, duration_s, schedule, tau)),
            _ => None,
        }
    }

    /// `(lowest, highest)` instantaneous frequency of a sine or sweep, rad/s; `None` for square
    /// waves (whose spectra are broad: see the `spectral` crate).
    pub fn frequency_band_rad_s(&self) -> Option<(f64, f64)> {
        match *self {
            Excitation::Sine { omega_rad_s, .. } => Some((omega_rad_s, omega_rad_s)),
            Excitation::Sweep {
                start_rad_s,
                end_rad_s,
                ..
            } => Some((start_rad_s.min(end_rad_s), start_rad_s.max(end_rad_s))),
            Excitation::Multisine {
                low_rad_s,
                high_rad_s,
                ..
            } => Some((low_rad_s, high_rad_s)),
            _ => None,
        }
    }

    /// `n` samples at `sample_rate_hz`: element `k` is `value_at(k as f64 / sample_rate_hz)`,
    /// so sample 0 is at `t = 0` (the start of the record, not of the excitation).
    pub fn sample(&self, sample_rate_hz: f64, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        self.sample_into(sample_rate_hz, &mut out);
        out
    }

    /// Fills `out` with the samples of [`sample`](Self::sample), without allocating (a
    /// multisine is designed once per call, then evaluated at each sample).
    pub fn sample_into(&self, sample_rate_hz: f64, out: &mut [f64]) {
        if let Excitation::Multisine {
            amplitude,
            start_s,
            duration_s,
            ..
        } = *self
        {
            let m = self.multisine_design().and_then(Result::ok);
            for (k, o) in out.iter_mut().enumerate() {
                let t = k as f64 / sample_rate_hz;
                *o = match (&m, window_tau(t, start_s, duration_s)) {
                    (Some(m), Some(tau)) => multisine_value(m, amplitude, tau),
                    _ => 0.0,
                };
            }
            return;
        }
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.value_at(k as f64 / sample_rate_hz);
        }
    }

    /// Validates the excitation and the sample rate, then samples like
    /// [`sample`](Self::sample).
    ///
    /// Beyond [`validate`](Self::validate), rejects a sample rate that is not finite and
    /// positive, a sine or sweep whose highest frequency is at or above the Nyquist frequency
    /// (`omega_max >= pi * sample_rate_hz`), and a square wave whose step (or pulse width) is
    /// shorter than one sample interval, which the samples could miss entirely.
    pub fn try_sample(&self, sample_rate_hz: f64, n: usize) -> Result<Vec<f64>, ExcitationError> {
        self.check_sample_rate(sample_rate_hz)?;
        Ok(self.sample(sample_rate_hz, n))
    }

    /// The checks of [`try_sample`](Self::try_sample), without sampling.
    pub fn check_sample_rate(&self, sample_rate_hz: f64) -> Result<(), ExcitationError> {
        self.validate()?;
        let kind = self.kind();
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(ExcitationError::InvalidSampleRate {
                kind,
                value: sample_rate_hz,
                reason: "must be finite and strictly positive",
            });
        }
        if let Some((_, w_max)) = self.frequency_band_rad_s() {
            if w_max >= PI * sample_rate_hz {
                return Err(ExcitationError::InvalidSampleRate {
                    kind,
                    value: sample_rate_hz,
                    reason: "the highest excitation frequency is at or above the Nyquist frequency",
                });
            }
        }
        let dt = 1.0 / sample_rate_hz;
        let (field, step) = match *self {
            Excitation::Pulse { width_s, .. } => ("width_s", width_s),
            Excitation::Doublet { step_s, .. } | Excitation::ThreeTwoOneOne { step_s, .. } => {
                ("step_s", step_s)
            }
            _ => return Ok(()),
        };
        if step < dt * (1.0 - EDGE_TOL) {
            return Err(ExcitationError::InvalidField {
                kind,
                field,
                value: step,
                reason: "shorter than one sample interval at this sample rate",
            });
        }
        Ok(())
    }

    /// Number of samples from `t = 0` needed to cover the whole active window at
    /// `sample_rate_hz`: the smallest `n` such that sample `n` (at `n / rate`) is at or after
    /// `end_s` (within the edge tolerance). `sample(rate, samples_to_end(rate))` therefore
    /// contains every active sample and ends on the last one. Returns 0 for a rate or end time
    /// that is not finite and positive.
    pub fn samples_to_end(&self, sample_rate_hz: f64) -> usize {
        let x = self.end_s() * sample_rate_hz;
        if !(x.is_finite() && x > 0.0) {
            return 0;
        }
        let r = x.round();
        let n = if (x - r).abs() <= EDGE_TOL * x.max(1.0) {
            r
        } else {
            x.ceil()
        };
        if n >= usize::MAX as f64 {
            usize::MAX
        } else {
            n as usize
        }
    }

    /// The same shape with a new amplitude (used to scale an excitation to a target response).
    pub fn with_amplitude(&self, amplitude: f64) -> Excitation {
        let mut e = *self;
        match &mut e {
            Excitation::Pulse { amplitude: a, .. }
            | Excitation::Doublet { amplitude: a, .. }
            | Excitation::ThreeTwoOneOne { amplitude: a, .. }
            | Excitation::Sine { amplitude: a, .. }
            | Excitation::Sweep { amplitude: a, .. }
            | Excitation::Multisine { amplitude: a, .. } => *a = amplitude,
        }
        e
    }

    /// The same shape moved to begin at `start_s`.
    pub fn with_start_s(&self, start_s: f64) -> Excitation {
        let mut e = *self;
        match &mut e {
            Excitation::Pulse { start_s: s, .. }
            | Excitation::Doublet { start_s: s, .. }
            | Excitation::ThreeTwoOneOne { start_s: s, .. }
            | Excitation::Sine { start_s: s, .. }
            | Excitation::Sweep { start_s: s, .. }
            | Excitation::Multisine { start_s: s, .. } => *s = start_s,
        }
        e
    }
}

impl fmt::Display for Excitation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Excitation::Pulse {
                amplitude,
                start_s,
                width_s,
            } => write!(
                f,
                "pulse A={amplitude} from {start_s} s, width {width_s} s"
            ),
            Excitation::Doublet {
                amplitude,
                start_s,
                step_s,
            } => write!(f, "doublet A={amplitude} from {start_s} s, step {step_s} s"),
            Excitation::ThreeTwoOneOne {
                amplitude,
                start_s,
                step_s,
            } => write!(f, "3211 A={amplitude} from {start_s} s, step {step_s} s"),
            Excitation::Sine {
                amplitude,
                start_s,
                omega_rad_s,
                duration_s,
            } => write!(
                f,
                "sine A={amplitude} at {omega_rad_s} rad/s from {start_s} s for {duration_s} s"
            ),
            Excitation::Sweep {
                amplitude,
                start_s,
                start_rad_s,
                end_rad_s,
                duration_s,
                schedule,
            } => write!(
                f,
                "{schedule} sweep A={amplitude} {start_rad_s}~{end_rad_s} rad/s from {start_s} s for {duration_s} s"
            ),
            Excitation::Multisine {
                amplitude,
                start_s,
                low_rad_s,
                high_rad_s,
                duration_s,
            } => write!(
                f,
                "multisine A={amplitude} {low_rad_s}~{high_rad_s} rad/s from {start_s} s for {duration_s} s"
            ),
        }
    }
}

/// Energy of a sampled signal, `sum x_k^2 dt` (rectangle rule), in unit^2 s.
pub fn energy(samples: &[f64], dt_s: f64) -> f64 {
    samples.iter().map(|x| x * x).sum::<f64>() * dt_s
}

/// Root-mean-square of a sampled signal, `sqrt(sum x_k^2 / n)`; 0 for an empty slice.
pub fn rms(samples: &[f64]) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    (samples.iter().map(|x| x * x).sum::<f64>() / samples.len() as f64).sqrt()
}
