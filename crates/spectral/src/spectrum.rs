//! Amplitude spectra and finite Fourier transforms of sampled signals, in rad/s.
//!
//! # Scaling
//! Both transforms approximate the continuous Fourier transform of the record,
//! `F(omega) = integral x(t) e^{-i omega t} dt`, by the rectangle rule on the samples
//! `x_k = x(t_k)`, `t_k = k dt` (the first sample is at `t = 0`):
//!
//! ```text
//! F(omega) = dt * sum_{k=0}^{N-1} w_k x_k e^{-i omega t_k}
//! ```
//!
//! with `w_k` the window (1 for [`Window::Rectangular`]). `|F|` is in the signal's unit
//! times seconds (rad s for an elevator in rad), the quantity on the `|F|` axis of the
//! paper's Fig. 8 up to the paper's unstated units. A sine `A sin(w0 t)` recorded over `T`
//! seconds (a whole number of periods) has `|F(w0)| = A T / 2`.
//!
//! [`amplitude_spectrum`] evaluates `F` on the FFT bins `omega_m = 2 pi m / (N_fft dt)`,
//! `m = 0 ..= N_fft / 2` (one-sided), with `N_fft >= N` (zeros appended: zero padding refines
//! the grid, it adds no information). [`fourier_at`] evaluates the same sum at any
//! frequencies, by direct summation with a recursive rotation `e^{-i omega dt}` re-seeded
//! exactly every 512 samples; a 50 s record has FFT bins 0.126 rad/s apart, too coarse
//! for 0.1-10 rad/s on a log axis, so the design uses `fourier_at` on a [`log_grid`].
//!
//! # Parseval
//! For the full DFT, `sum_k |w_k x_k|^2 = (1 / N_fft) sum_{m=0}^{N_fft-1} |X_m|^2`. In the
//! scaling above (`F_m = dt X_m`, `d_omega = 2 pi / (N_fft dt)`) and on the one-sided bins,
//!
//! ```text
//! dt sum_k (w_k x_k)^2 = (d_omega / 2 pi) sum_{m=0}^{N_fft/2} c_m |F_m|^2,
//! ```
//!
//! `c_m = 1` for `m = 0` and (even `N_fft`) `m = N_fft/2`, else `c_m = 2`: the discrete form of
//! `integral x^2 dt = (1/pi) integral_0^inf |F|^2 d omega`. [`Spectrum::energy`] is the right
//! side, [`crate::energy`] the left.

use crate::complex::{cis, Complex64};
use crate::error::SpectralError;
use realfft::RealFftPlanner;
use std::f64::consts::PI;

/// Samples after which [`fourier_at`] recomputes the rotating phasor exactly.
pub(crate) const RESEED: usize = 512;

/// Data window applied to the samples before the transform (no gain correction).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Window {
    /// `w_k = 1`: right for transients (pulse, doublet, 3211, a sweep inside a quiet record)
    /// that start and end near zero, and the only window for which Parseval holds for the
    /// signal itself. The default.
    #[default]
    Rectangular,
    /// `w_k = 0.5 (1 - cos(2 pi k / (N - 1)))`: lower leakage for a signal cut mid-way.
    /// The spectrum is that of the windowed signal (coherent gain 0.5, not compensated).
    Hann,
}

impl Window {
    /// The weight of sample `k` of `n`.
    #[inline]
    pub fn weight(self, k: usize, n: usize) -> f64 {
        match self {
            Window::Rectangular => 1.0,
            Window::Hann => {
                if n < 2 {
                    1.0
                } else {
                    0.5 * (1.0 - (2.0 * PI * k as f64 / (n - 1) as f64).cos())
                }
            }
        }
    }
}

/// A one-sided amplitude spectrum on FFT bins.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Spectrum {
    /// Bin frequencies `2 pi m / (N_fft dt)`, rad/s, `m = 0 ..= N_fft / 2`.
    pub omega_rad_s: Vec<f64>,
    /// `|F(omega_m)|`, signal unit x s (see the module documentation).
    pub amplitude: Vec<f64>,
    /// Bin spacing, rad/s.
    pub d_omega_rad_s: f64,
    /// Transform length (samples plus padding zeros).
    pub n_fft: usize,
    /// Samples of the signal.
    pub n_samples: usize,
    /// Sample interval, s.
    pub dt_s: f64,
    /// The window used.
    pub window: Window,
}

impl Spectrum {
    /// Parseval weight of bin `m`: 1 at DC and (even `N_fft`) at Nyquist, else 2.
    #[inline]
    fn weight(&self, m: usize) -> f64 {
        if m == 0 || (self.n_fft.is_multiple_of(2) && m == self.n_fft / 2) {
            1.0
        } else {
            2.0
        }
    }

    /// Energy from the spectrum, `(d_omega / 2 pi) sum_m c_m |F_m|^2`; equals
    /// `dt sum (w_k x_k)^2` (Parseval, see the module documentation).
    pub fn energy(&self) -> f64 {
        self.band_energy(f64::NEG_INFINITY, f64::INFINITY)
    }

    /// The part of [`Spectrum::energy`] on the bins with `lo <= omega_m <= hi` (rad/s).
    pub fn band_energy(&self, lo_rad_s: f64, hi_rad_s: f64) -> f64 {
        let mut s = 0.0;
        for (m, (&w, &a)) in self.omega_rad_s.iter().zip(&self.amplitude).enumerate() {
            if w >= lo_rad_s && w <= hi_rad_s {
                s += self.weight(m) * a * a;
            }
        }
        s * self.d_omega_rad_s / (2.0 * PI)
    }

    /// The bin of largest amplitude above `min_rad_s`: `(omega, |F|)`.
    pub fn peak(&self, min_rad_s: f64) -> Option<(f64, f64)> {
        self.omega_rad_s
            .iter()
            .zip(&self.amplitude)
            .filter(|(w, _)| **w >= min_rad_s)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(w, a)| (*w, *a))
    }

    /// The central band holding `fraction` of the energy: the frequencies (rad/s) at which
    /// the cumulative one-sided energy first reaches `(1 - fraction) / 2` and
    /// `(1 + fraction) / 2` of the total, interpolated linearly inside the bin. `None` for a
    /// zero signal or a fraction outside (0, 1).
    pub fn energy_band(&self, fraction: f64) -> Option<(f64, f64)> {
        if !(fraction > 0.0 && fraction < 1.0) {
            return None;
        }
        let per_bin: Vec<f64> = (0..self.amplitude.len())
            .map(|m| self.weight(m) * self.amplitude[m] * self.amplitude[m])
            .collect();
        let total: f64 = per_bin.iter().sum();
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        let lo = cumulative_crossing(&per_bin, total * (1.0 - fraction) / 2.0);
        let hi = cumulative_crossing(&per_bin, total * (1.0 + fraction) / 2.0);
        // bin m covers [omega_m - d/2, omega_m + d/2] (DC from 0)
        let to_omega = |pos: f64| (pos * self.d_omega_rad_s).max(0.0);
        Some((to_omega(lo), to_omega(hi)))
    }
}

/// Position (in bins, bin `m` spanning `[m - 1/2, m + 1/2]`, DC `[0, 1/2]`) where the running
/// sum of `per_bin` reaches `target`.
fn cumulative_crossing(per_bin: &[f64], target: f64) -> f64 {
    let mut acc = 0.0;
    for (m, &e) in per_bin.iter().enumerate() {
        if acc + e >= target && e > 0.0 {
            let (left, width) = if m == 0 {
                (0.0, 0.5)
            } else {
                (m as f64 - 0.5, 1.0)
            };
            return left + width * ((target - acc) / e).clamp(0.0, 1.0);
        }
        acc += e;
    }
    per_bin.len() as f64 - 0.5
}

fn check_signal(name: &'static str, x: &[f64], min: usize) -> Result<(), SpectralError> {
    if x.len() < min {
        return Err(SpectralError::TooShort {
            name,
            len: x.len(),
            min,
        });
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(SpectralError::NonFinite { name, index });
    }
    Ok(())
}

fn check_dt(dt_s: f64) -> Result<(), SpectralError> {
    if dt_s.is_finite() && dt_s > 0.0 {
        Ok(())
    } else {
        Err(SpectralError::InvalidParameter {
            key: "dt_s",
            value: dt_s,
            reason: "the sample interval must be finite and positive",
        })
    }
}

/// The amplitude spectrum of `x` sampled at `dt_s`, on the FFT bins of its own length
/// (no zero padding). See the module documentation for the scaling.
pub fn amplitude_spectrum(x: &[f64], dt_s: f64, window: Window) -> Result<Spectrum, SpectralError> {
    amplitude_spectrum_padded(x, dt_s, window, x.len())
}

/// The amplitude spectrum of `x` zero-padded to `n_fft` samples (`n_fft >= x.len()`; pass
/// e.g. `4 * x.len()` for a 4x finer grid).
pub fn amplitude_spectrum_padded(
    x: &[f64],
    dt_s: f64,
    window: Window,
    n_fft: usize,
) -> Result<Spectrum, SpectralError> {
    check_signal("x", x, 2)?;
    check_dt(dt_s)?;
    if n_fft < x.len() {
        return Err(SpectralError::InvalidParameter {
            key: "n_fft",
            value: n_fft as f64,
            reason: "the transform length must be at least the number of samples",
        });
    }
    let n = x.len();
    let mut planner = RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(n_fft);
    let mut input = r2c.make_input_vec();
    for (k, (i, &v)) in input.iter_mut().zip(x).enumerate() {
        *i = v * window.weight(k, n);
    }
    let mut out = r2c.make_output_vec();
    r2c.process(&mut input, &mut out)
        .map_err(|_| SpectralError::InvalidParameter {
            key: "n_fft",
            value: n_fft as f64,
            reason: "the FFT rejected the buffer lengths",
        })?;
    let d_omega = 2.0 * PI / (n_fft as f64 * dt_s);
    let omega_rad_s = (0..out.len()).map(|m| m as f64 * d_omega).collect();
    let amplitude = out.iter().map(|z| dt_s * z.norm()).collect();
    Ok(Spectrum {
        omega_rad_s,
        amplitude,
        d_omega_rad_s: d_omega,
        n_fft,
        n_samples: n,
        dt_s,
        window,
    })
}

/// The finite Fourier transform `F(omega) = dt sum_k x_k e^{-i omega k dt}` at each of
/// `omegas_rad_s` (rectangular window), by direct sums with a rotating phasor.
pub fn fourier_at(
    x: &[f64],
    dt_s: f64,
    omegas_rad_s: &[f64],
) -> Result<Vec<Complex64>, SpectralError> {
    check_signal("x", x, 1)?;
    check_dt(dt_s)?;
    if let Some(&w) = omegas_rad_s.iter().find(|w| !w.is_finite()) {
        return Err(SpectralError::InvalidParameter {
            key: "omega_rad_s",
            value: w,
            reason: "frequencies must be finite",
        });
    }
    Ok(omegas_rad_s
        .iter()
        .map(|&w| {
            let rot = cis(-w * dt_s);
            let mut acc = Complex64::ZERO;
            let mut p = Complex64::ONE;
            for (k, &v) in x.iter().enumerate() {
                if k % RESEED == 0 {
                    p = cis(-w * dt_s * k as f64);
                }
                acc += p.scale(v);
                p *= rot;
            }
            acc.scale(dt_s)
        })
        .collect())
}

/// `|F(omega)|` of [`fourier_at`].
pub fn amplitude_at(x: &[f64], dt_s: f64, omegas_rad_s: &[f64]) -> Result<Vec<f64>, SpectralError> {
    Ok(fourier_at(x, dt_s, omegas_rad_s)?
        .into_iter()
        .map(Complex64::norm)
        .collect())
}

/// `n >= 2` frequencies from `lo` to `hi` (both included, rad/s), equally spaced in log.
pub fn log_grid(lo_rad_s: f64, hi_rad_s: f64, n: usize) -> Result<Vec<f64>, SpectralError> {
    if !(lo_rad_s.is_finite() && lo_rad_s > 0.0) {
        return Err(SpectralError::InvalidParameter {
            key: "lo_rad_s",
            value: lo_rad_s,
            reason: "the low end of a log grid must be finite and positive",
        });
    }
    if !(hi_rad_s.is_finite() && hi_rad_s > lo_rad_s) {
        return Err(SpectralError::InvalidParameter {
            key: "hi_rad_s",
            value: hi_rad_s,
            reason: "the high end of a log grid must be finite and above the low end",
        });
    }
    if n < 2 {
        return Err(SpectralError::InvalidParameter {
            key: "n",
            value: n as f64,
            reason: "a grid needs at least 2 points",
        });
    }
    let (l0, l1) = (lo_rad_s.ln(), hi_rad_s.ln());
    Ok((0..n)
        .map(|i| {
            if i == 0 {
                lo_rad_s
            } else if i == n - 1 {
                hi_rad_s
            } else {
                (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp()
            }
        })
        .collect())
}
