//! Orthogonal phase-optimised multisines (Morelli 2003, "Multiple input design for real-time
//! parameter estimation in the frequency domain", IFAC SYSID; NASA SIDPAC `mkmsswp`).
//!
//! A multisine of period `T` is a sum of harmonics of `f0 = 1/T` inside a band:
//!
//! ```text
//! u(t) = sum_k a_k cos(2 pi k t / T + phi_k),   k in K (the harmonics in [w_low, w_high])
//! ```
//!
//! * **Harmonics**: `k = ceil(w_low T / 2 pi) ..= floor(w_high T / 2 pi)`; several inputs get
//!   disjoint sets (harmonic `j`-th of the band to input `j mod n_inputs`), so they are
//!   mutually orthogonal over `T` and can be flown together on several surfaces.
//! * **Amplitudes**: flat (`a_k` equal) or shaped by a caller's weights per harmonic.
//! * **Phases**: Schroeder's (`phi_k = -pi k^2 / M` over the `M` harmonics of the input,
//!   Schroeder 1970), then improved by the clipping iteration of Van der Ouderaa et al. (1988):
//!   clip the signal at a fraction of its peak, take the phases of the clipped signal's
//!   harmonics as the new phases, keep the amplitudes; the best iterate is kept.
//! * **Relative peak factor** `RPF = (max u - min u) / (2 sqrt(2) rms(u))` (Morelli's
//!   definition: 1 for a single sine); reported for the final phases.
//! * **Scaling**: the signal is scaled so that its largest magnitude over one period is the
//!   requested amplitude.
//!
//! Deterministic: no randomness (Schroeder phases are the start), fixed iteration counts.
//!
//! ```
//! use excitation::multisine::{Multisine, Spectrum};
//!
//! // 0.15 .. 2.5 rad/s over 50 s, peak 1: harmonics 2..19 of 1/50 Hz.
//! let m = Multisine::design(0.15, 2.5, 50.0, 1.0, 1, &Spectrum::Flat)?.remove(0);
//! assert_eq!(m.harmonics.first(), Some(&2));
//! assert_eq!(m.harmonics.last(), Some(&19));
//! let x = m.sample(100.0, 5000);
//! let peak = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
//! assert!((peak - 1.0).abs() < 0.02);
//! assert!(m.relative_peak_factor() < 1.6);
//! # Ok::<(), excitation::ExcitationError>(())
//! ```

use crate::error::ExcitationError;
use std::f64::consts::{PI, TAU};

/// The amplitude spectrum of a multisine.
#[derive(Debug, Clone, PartialEq)]
pub enum Spectrum {
    /// Equal amplitudes.
    Flat,
    /// A weight per harmonic of the band (in band order, before the split among inputs);
    /// must be positive and as many as the band's harmonics.
    Weights(Vec<f64>),
}

/// One multisine input.
#[derive(Debug, Clone, PartialEq)]
pub struct Multisine {
    /// Period `T`, s.
    pub period_s: f64,
    /// Harmonic numbers `k` (frequencies `2 pi k / T` rad/s).
    pub harmonics: Vec<u32>,
    /// Amplitude of each harmonic (after scaling to the peak).
    pub amplitudes: Vec<f64>,
    /// Phase of each harmonic, rad.
    pub phases: Vec<f64>,
}

/// Clipping iterations of the phase optimisation.
pub const PHASE_ITERATIONS: usize = 200;
/// The clipping level, a fraction of the current peak.
pub const CLIP_FRACTION: f64 = 0.9;
/// Points per period on which the peak and the phases are evaluated (at least 16 per the
/// highest harmonic).
const MIN_POINTS: usize = 512;

fn invalid(field: &'static str, value: f64, reason: &'static str) -> ExcitationError {
    ExcitationError::InvalidField {
        kind: "multisine",
        field,
        value,
        reason,
    }
}

impl Multisine {
    /// Designs `n_inputs` mutually orthogonal multisines over `[low_rad_s, high_rad_s]` of
    /// period `duration_s`, each scaled to peak `amplitude` (see the module documentation).
    ///
    /// # Errors
    /// A band that is not `0 < low < high`, a duration that is not positive, fewer harmonics
    /// in the band than inputs (the band must hold at least one harmonic per input: widen it
    /// or lengthen the duration), bad weights, `n_inputs` zero.
    pub fn design(
        low_rad_s: f64,
        high_rad_s: f64,
        duration_s: f64,
        amplitude: f64,
        n_inputs: usize,
        spectrum: &Spectrum,
    ) -> Result<Vec<Multisine>, ExcitationError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(invalid("duration_s", duration_s, "must be positive"));
        }
        if !(low_rad_s.is_finite() && low_rad_s > 0.0) {
            return Err(invalid(
                "band_rad_s",
                low_rad_s,
                "the low edge must be positive",
            ));
        }
        if !(high_rad_s.is_finite() && high_rad_s > low_rad_s) {
            return Err(invalid(
                "band_rad_s",
                high_rad_s,
                "the high edge must be above the low edge",
            ));
        }
        if !(amplitude.is_finite() && amplitude > 0.0) {
            return Err(invalid("amplitude", amplitude, "must be positive"));
        }
        if n_inputs == 0 {
            return Err(invalid("inputs", 0.0, "at least one input"));
        }
        let f0 = TAU / duration_s;
        let k_lo = (low_rad_s / f0).ceil().max(1.0) as u32;
        let k_hi = (high_rad_s / f0).floor() as u32;
        if k_hi < k_lo || ((k_hi - k_lo + 1) as usize) < n_inputs {
            return Err(invalid(
                "band_rad_s",
                high_rad_s,
                "the band holds fewer harmonics of 1/duration than inputs: widen it or lengthen the duration",
            ));
        }
        let band: Vec<u32> = (k_lo..=k_hi).collect();
        let weights: Vec<f64> = match spectrum {
            Spectrum::Flat => vec![1.0; band.len()],
            Spectrum::Weights(w) => {
                if w.len() != band.len() || w.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(invalid(
                        "spectrum",
                        w.len() as f64,
                        "needs one positive weight per harmonic of the band",
                    ));
                }
                w.clone()
            }
        };
        let mut out = Vec::with_capacity(n_inputs);
        for j in 0..n_inputs {
            let idx: Vec<usize> = (j..band.len()).step_by(n_inputs).collect();
            let harmonics: Vec<u32> = idx.iter().map(|&i| band[i]).collect();
            let amplitudes: Vec<f64> = idx.iter().map(|&i| weights[i]).collect();
            let m = harmonics.len() as f64;
            let phases: Vec<f64> = (1..=harmonics.len())
                .map(|k| -PI * (k * k) as f64 / m)
                .collect();
            let mut ms = Multisine {
                period_s: duration_s,
                harmonics,
                amplitudes,
                phases,
            };
            ms.optimise_phases();
            ms.scale_to_peak(amplitude);
            out.push(ms);
        }
        Ok(out)
    }

    /// Frequencies of the harmonics, rad/s.
    pub fn frequencies_rad_s(&self) -> Vec<f64> {
        self.harmonics
            .iter()
            .map(|&k| TAU * k as f64 / self.period_s)
            .collect()
    }

    /// The value at time `t` (periodic with the period).
    pub fn value_at(&self, t_s: f64) -> f64 {
        let w0 = TAU / self.period_s;
        self.harmonics
            .iter()
            .zip(&self.amplitudes)
            .zip(&self.phases)
            .map(|((&k, a), p)| a * (w0 * k as f64 * t_s + p).cos())
            .sum()
    }

    /// `n` samples at `rate_hz` from `t = 0`.
    pub fn sample(&self, rate_hz: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| self.value_at(i as f64 / rate_hz)).collect()
    }

    fn grid(&self) -> usize {
        let kmax = self.harmonics.iter().copied().max().unwrap_or(1) as usize;
        (16 * kmax).max(MIN_POINTS)
    }

    fn on_grid(&self, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| self.value_at(self.period_s * i as f64 / n as f64))
            .collect()
    }

    /// The relative peak factor `(max - min) / (2 sqrt(2) rms)` over one period (1 for one
    /// sine).
    pub fn relative_peak_factor(&self) -> f64 {
        let x = self.on_grid(self.grid());
        rpf(&x)
    }

    fn scale_to_peak(&mut self, amplitude: f64) {
        let x = self.on_grid(self.grid() * 4);
        let peak = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if peak > 0.0 {
            for a in &mut self.amplitudes {
                *a *= amplitude / peak;
            }
        }
    }

    /// Van der Ouderaa's clipping iteration from the current (Schroeder) phases; keeps the
    /// phases of the lowest relative peak factor seen.
    fn optimise_phases(&mut self) {
        let n = self.grid();
        let mut best = (rpf(&self.on_grid(n)), self.phases.clone());
        for _ in 0..PHASE_ITERATIONS {
            let x = self.on_grid(n);
            let peak = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let c = CLIP_FRACTION * peak;
            let clipped: Vec<f64> = x.iter().map(|v| v.clamp(-c, c)).collect();
            // The phase of each harmonic of the clipped signal (a DFT at that harmonic).
            for (p, &k) in self.phases.iter_mut().zip(&self.harmonics) {
                let (mut re, mut im) = (0.0, 0.0);
                for (i, v) in clipped.iter().enumerate() {
                    let th = TAU * k as f64 * i as f64 / n as f64;
                    re += v * th.cos();
                    im -= v * th.sin();
                }
                *p = im.atan2(re);
            }
            let r = rpf(&self.on_grid(n));
            if r < best.0 {
                best = (r, self.phases.clone());
            }
        }
        self.phases = best.1;
    }
}

fn rpf(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    (hi - lo) / (2.0 * std::f64::consts::SQRT_2 * rms)
}
