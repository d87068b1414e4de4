//! Spectra and finite Fourier transforms against closed forms and against each other.

use proptest::prelude::*;
use spectral::{
    amplitude_at, amplitude_spectrum, amplitude_spectrum_padded, energy, fourier_at, log_grid,
    SpectralError, Window,
};
use std::f64::consts::PI;

fn sine(a: f64, w: f64, dt: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| a * (w * k as f64 * dt).sin()).collect()
}

#[test]
fn sine_on_a_bin_peaks_there_with_amplitude_a_t_over_2() {
    // 40 s at 100 Hz: bins 2 pi / 40 apart; put the sine on bin 8 (whole number of periods).
    let (dt, n) = (0.01, 4000);
    let d_omega = 2.0 * PI / (n as f64 * dt);
    let w0 = 8.0 * d_omega;
    let a = 0.3;
    let s = amplitude_spectrum(&sine(a, w0, dt, n), dt, Window::Rectangular).unwrap();
    assert_eq!(s.omega_rad_s.len(), n / 2 + 1);
    assert!((s.d_omega_rad_s - d_omega).abs() < 1e-15);
    let (w_peak, f_peak) = s.peak(0.0).unwrap();
    assert!((w_peak - w0).abs() < 1e-12);
    // discrete orthogonality: exactly A N dt / 2
    let t = n as f64 * dt;
    assert!((f_peak - a * t / 2.0).abs() < 1e-9 * a * t);
    // every other bin is (numerically) empty
    for (m, &f) in s.amplitude.iter().enumerate() {
        if m != 8 {
            assert!(f < 1e-9 * f_peak, "bin {m}: {f}");
        }
    }
    // the chosen-frequency transform agrees at the bin
    let f = fourier_at(&sine(a, w0, dt, n), dt, &[w0]).unwrap()[0];
    assert!((f.norm() - a * t / 2.0).abs() < 1e-9 * a * t);
    // and its phase: sum sin(w t) e^{-iwt} = -i N/2
    assert!((f.arg() + PI / 2.0).abs() < 1e-9);
}

#[test]
fn sine_off_the_bins_peaks_at_its_frequency_in_both_transforms() {
    let (dt, n) = (0.01, 5000); // 50 s: bins 0.126 rad/s apart
    let w0 = 0.9;
    let x = sine(1.0, w0, dt, n);
    // zero-padded FFT: peak within one (fine) bin
    let s = amplitude_spectrum_padded(&x, dt, Window::Hann, 16 * n).unwrap();
    let (wp, _) = s.peak(0.05).unwrap();
    assert!((wp - w0).abs() <= s.d_omega_rad_s, "FFT peak {wp}");
    // chosen frequencies on a fine log grid: peak within one grid step
    let grid = log_grid(0.1, 10.0, 2001).unwrap();
    let amp = amplitude_at(&x, dt, &grid).unwrap();
    let i = (0..grid.len())
        .max_by(|&a, &b| amp[a].total_cmp(&amp[b]))
        .unwrap();
    let step = grid[i] * ((10f64 / 0.1).ln() / 2000.0);
    assert!((grid[i] - w0).abs() <= 1.01 * step, "grid peak {}", grid[i]);
    // near the peak |F| ~ T/2 (a sine over 45 whole periods)
    assert!((amp[i] / 25.0 - 1.0).abs() < 0.05);
}

#[test]
fn fourier_at_equals_the_fft_on_its_bins() {
    let (dt, n) = (0.02, 3001); // odd length
    let x: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            (0.7 * t).sin() * (-0.02 * t).exp() + 0.3 * (3.1 * t + 0.4).cos() + 0.1
        })
        .collect();
    let s = amplitude_spectrum(&x, dt, Window::Rectangular).unwrap();
    let bins: Vec<f64> = s.omega_rad_s[..200].to_vec();
    let f = amplitude_at(&x, dt, &bins).unwrap();
    let scale = s.amplitude.iter().cloned().fold(0.0, f64::max);
    for (m, (a, b)) in f.iter().zip(&s.amplitude).enumerate() {
        assert!((a - b).abs() < 1e-9 * scale, "bin {m}: {a} vs {b}");
    }
}

#[test]
fn sine_energy_band_is_narrow_around_it_and_band_energy_adds_up() {
    let (dt, n) = (0.01, 6000);
    let x = sine(1.0, 2.0, dt, n);
    let s = amplitude_spectrum_padded(&x, dt, Window::Rectangular, 4 * n).unwrap();
    let (lo, hi) = s.energy_band(0.9).unwrap();
    assert!(lo < 2.0 && hi > 2.0 && hi - lo < 0.5, "{lo}..{hi}");
    let total = s.energy();
    let split = s.band_energy(0.0, 2.0) + s.band_energy(2.0 + 1e-12, f64::INFINITY);
    assert!((split - total).abs() < 1e-12 * total);
}

#[test]
fn log_grid_is_geometric_with_exact_ends() {
    let g = log_grid(0.1, 10.0, 5).unwrap();
    assert_eq!(g[0], 0.1);
    assert_eq!(g[4], 10.0);
    for w in g.windows(2) {
        assert!((w[1] / w[0] - 10f64.sqrt()).abs() < 1e-12);
    }
    assert!(log_grid(0.0, 1.0, 5).is_err());
    assert!(log_grid(1.0, 1.0, 5).is_err());
    assert!(log_grid(0.1, 1.0, 1).is_err());
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    assert!(matches!(
        amplitude_spectrum(&[1.0], 0.01, Window::Rectangular),
        Err(SpectralError::TooShort { .. })
    ));
    assert!(matches!(
        amplitude_spectrum(&[1.0, f64::NAN, 2.0], 0.01, Window::Rectangular),
        Err(SpectralError::NonFinite { index: 1, .. })
    ));
    assert!(amplitude_spectrum(&[1.0, 2.0], 0.0, Window::Rectangular).is_err());
    assert!(amplitude_spectrum_padded(&[1.0, 2.0, 3.0], 0.1, Window::Rectangular, 2).is_err());
    assert!(fourier_at(&[], 0.1, &[1.0]).is_err());
    assert!(fourier_at(&[1.0], 0.1, &[f64::INFINITY]).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Parseval, one-sided: dt sum (w_k x_k)^2 = (d_omega / 2 pi) sum c_m |F_m|^2.
    #[test]
    fn parseval_holds(
        x in prop::collection::vec(-10.0f64..10.0, 2..700),
        dt in 0.001f64..0.5,
        pad in 1usize..4,
        extra in 0usize..3,
        hann in any::<bool>(),
    ) {
        let window = if hann { Window::Hann } else { Window::Rectangular };
        let n_fft = pad * x.len() + extra; // odd and even lengths
        let s = amplitude_spectrum_padded(&x, dt, window, n_fft).unwrap();
        let xw: Vec<f64> = x.iter().enumerate().map(|(k, v)| v * window.weight(k, x.len())).collect();
        let e_time = energy(&xw, dt);
        let e_freq = s.energy();
        prop_assert!((e_time - e_freq).abs() <= 1e-9 * e_time.max(1e-300), "{} vs {}", e_time, e_freq);
    }
}
