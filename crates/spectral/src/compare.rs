//! How much a control law changes a loaded signal: the loaded ("origin") signal against the
//! final deflection, in the frequency domain (what the paper's Figs. 7-8 show by eye).
//!
//! With `L` the loaded signal and `D` the final deflection (both deviations from trim, same
//! samples), the metrics are:
//!
//! - **shape correlation**: the cosine similarity of the two amplitude spectra `|F_L|`,
//!   `|F_D|` evaluated by [`crate::fourier_at`] on a log-spaced grid (default 0.1-10 rad/s,
//!   200 points, so each decade weighs the same):
//!   `rho = sum |F_L| |F_D| / sqrt(sum |F_L|^2 sum |F_D|^2)`. It is 1 exactly when the
//!   spectra are proportional (the law changed the amplitude, not the shape), and does not
//!   depend on the overall gain.
//! - **band energy kept**: `E_D(band) / E_L(band)`, the energy of the final deflection inside
//!   the band (default `omega_p .. 3 omega_sp`) over that of the loaded signal, from the
//!   zero-padded FFT spectra ([`crate::Spectrum::band_energy`]). This includes the overall
//!   gain of the law (a high-gain law keeps little of any signal).
//! - **in-band fractions**: `E_L(band) / E_L` and `E_D(band) / E_D`, each signal's share of
//!   its own energy inside the band; their ratio, folded to `min(r, 1/r)`, is the **band
//!   share retention** (1: the law left the share of energy in the band unchanged).
//! - **energy band**: the central band holding 90 % of each signal's energy
//!   ([`crate::Spectrum::energy_band`]) and the **width ratio** final/loaded (below 1: the
//!   law narrowed the band).
//!
//! The **score** used for ranking is `shape_correlation * band_share_retention`, in [0, 1]:
//! the two scale-free measures of how much the law reshaped the signal (the paper accepts
//! the sweep's loss of amplitude under the FBW law and objects only to the change of shape
//! and of frequency range, Section 4.1).

use crate::error::SpectralError;
use crate::spectrum::{amplitude_at, amplitude_spectrum_padded, log_grid, Window};

/// Options of [`compare_signals`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct CompareOptions {
    /// Low end of the energy band, rad/s.
    pub band_lo_rad_s: f64,
    /// High end of the energy band, rad/s.
    pub band_hi_rad_s: f64,
    /// Low end of the shape grid, rad/s.
    pub grid_lo_rad_s: f64,
    /// High end of the shape grid, rad/s.
    pub grid_hi_rad_s: f64,
    /// Points of the shape grid.
    pub grid_points: usize,
    /// Zero-padding factor of the FFT (`N_fft = pad_factor * N`).
    pub pad_factor: usize,
    /// Energy fraction of the energy band (0.9: the band holding 90 %).
    pub energy_fraction: f64,
}

impl Default for CompareOptions {
    /// Band 0.15-1.65 rad/s (omega_p .. 3 omega_sp of the research airliner; the design
    /// sets it from the model), grid 0.1-10 rad/s with 200 points, 4x padding, 90 %.
    fn default() -> Self {
        CompareOptions {
            band_lo_rad_s: 0.15,
            band_hi_rad_s: 1.65,
            grid_lo_rad_s: 0.1,
            grid_hi_rad_s: 10.0,
            grid_points: 200,
            pad_factor: 4,
            energy_fraction: 0.9,
        }
    }
}

/// The comparison of a loaded signal and the final deflection.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SpectralComparison {
    /// Cosine similarity of the amplitude spectra on the log grid.
    pub shape_correlation: f64,
    /// `E_final(band) / E_loaded(band)`.
    pub band_energy_kept: f64,
    /// `E_loaded(band) / E_loaded`.
    pub band_fraction_loaded: f64,
    /// `E_final(band) / E_final`.
    pub band_fraction_final: f64,
    /// `min(r, 1/r)` with `r = band_fraction_final / band_fraction_loaded`.
    pub band_share_retention: f64,
    /// `E_final / E_loaded` (whole spectrum).
    pub energy_ratio: f64,
    /// Central band holding `energy_fraction` of the loaded signal's energy, rad/s.
    pub energy_band_loaded_rad_s: [f64; 2],
    /// The same for the final deflection, rad/s.
    pub energy_band_final_rad_s: [f64; 2],
    /// Width of the final energy band over that of the loaded one.
    pub band_width_ratio: f64,
    /// `shape_correlation * band_share_retention`.
    pub score: f64,
}

/// Amplitude spectra of the two signals on the comparison's log grid (for plots).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SpectraOnGrid {
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// `|F|` of the loaded signal.
    pub loaded: Vec<f64>,
    /// `|F|` of the final deflection.
    pub final_: Vec<f64>,
}

fn check(o: &CompareOptions) -> Result<(), SpectralError> {
    let bad = |key, value, reason| Err(SpectralError::InvalidParameter { key, value, reason });
    if !(o.band_lo_rad_s.is_finite() && o.band_lo_rad_s >= 0.0) {
        return bad("band_lo_rad_s", o.band_lo_rad_s, "must be finite and >= 0");
    }
    if !(o.band_hi_rad_s.is_finite() && o.band_hi_rad_s > o.band_lo_rad_s) {
        return bad(
            "band_hi_rad_s",
            o.band_hi_rad_s,
            "must be finite and above band_lo_rad_s",
        );
    }
    if o.pad_factor == 0 || o.pad_factor > 64 {
        return bad("pad_factor", o.pad_factor as f64, "must lie in 1..=64");
    }
    if !(o.energy_fraction > 0.0 && o.energy_fraction < 1.0) {
        return bad("energy_fraction", o.energy_fraction, "must lie in (0, 1)");
    }
    Ok(())
}

/// The spectra of both signals on the log grid of `options`.
pub fn spectra_on_grid(
    loaded: &[f64],
    final_: &[f64],
    dt_s: f64,
    options: &CompareOptions,
) -> Result<SpectraOnGrid, SpectralError> {
    let grid = log_grid(
        options.grid_lo_rad_s,
        options.grid_hi_rad_s,
        options.grid_points,
    )?;
    Ok(SpectraOnGrid {
        loaded: amplitude_at(loaded, dt_s, &grid)?,
        final_: amplitude_at(final_, dt_s, &grid)?,
        omega_rad_s: grid,
    })
}

/// Compares the loaded signal with the final deflection (both deviations from trim, sampled
/// at `dt_s`). See the module documentation for the definitions.
pub fn compare_signals(
    loaded: &[f64],
    final_: &[f64],
    dt_s: f64,
    options: &CompareOptions,
) -> Result<SpectralComparison, SpectralError> {
    check(options)?;
    if loaded.len() != final_.len() {
        return Err(SpectralError::LengthMismatch {
            a: "loaded",
            len_a: loaded.len(),
            b: "final",
            len_b: final_.len(),
        });
    }
    let g = spectra_on_grid(loaded, final_, dt_s, options)?;
    let dot: f64 = g.loaded.iter().zip(&g.final_).map(|(a, b)| a * b).sum();
    let nl: f64 = g.loaded.iter().map(|a| a * a).sum();
    let nf: f64 = g.final_.iter().map(|a| a * a).sum();
    if nl.is_nan() || nl <= 0.0 {
        return Err(SpectralError::InvalidParameter {
            key: "loaded",
            value: 0.0,
            reason: "the loaded signal has no energy in the comparison grid",
        });
    }
    let shape_correlation = if nf > 0.0 {
        dot / (nl * nf).sqrt()
    } else {
        0.0
    };
    let n_fft = options.pad_factor * loaded.len();
    let sl = amplitude_spectrum_padded(loaded, dt_s, Window::Rectangular, n_fft)?;
    let sf = amplitude_spectrum_padded(final_, dt_s, Window::Rectangular, n_fft)?;
    let (lo, hi) = (options.band_lo_rad_s, options.band_hi_rad_s);
    let (el, ef) = (sl.energy(), sf.energy());
    let (elb, efb) = (sl.band_energy(lo, hi), sf.band_energy(lo, hi));
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    let band_fraction_loaded = ratio(elb, el);
    let band_fraction_final = ratio(efb, ef);
    let r = ratio(band_fraction_final, band_fraction_loaded);
    let band_share_retention = if r > 0.0 { r.min(1.0 / r) } else { 0.0 };
    let f = options.energy_fraction;
    let bl = sl.energy_band(f).unwrap_or((0.0, 0.0));
    let bf = sf.energy_band(f).unwrap_or((0.0, 0.0));
    Ok(SpectralComparison {
        shape_correlation,
        band_energy_kept: ratio(efb, elb),
        band_fraction_loaded,
        band_fraction_final,
        band_share_retention,
        energy_ratio: ratio(ef, el),
        energy_band_loaded_rad_s: [bl.0, bl.1],
        energy_band_final_rad_s: [bf.0, bf.1],
        band_width_ratio: ratio(bf.1 - bf.0, bl.1 - bl.0),
        score: shape_correlation * band_share_retention,
    })
}
