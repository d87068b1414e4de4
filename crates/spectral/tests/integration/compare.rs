//! Loaded-versus-final comparison metrics on signals whose answer is known.

use spectral::{compare_signals, CompareOptions};

fn two_tone(dt: f64, n: usize, a_lo: f64, a_hi: f64) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            a_lo * (0.5 * t).sin() + a_hi * (4.0 * t).sin()
        })
        .collect()
}

#[test]
fn an_unchanged_signal_scores_one() {
    let (dt, n) = (0.02, 3000);
    let x = two_tone(dt, n, 1.0, 0.5);
    let c = compare_signals(&x, &x, dt, &CompareOptions::default()).unwrap();
    assert!((c.shape_correlation - 1.0).abs() < 1e-12);
    assert!((c.band_energy_kept - 1.0).abs() < 1e-12);
    assert!((c.band_share_retention - 1.0).abs() < 1e-12);
    assert!((c.band_width_ratio - 1.0).abs() < 1e-12);
    assert!((c.score - 1.0).abs() < 1e-12);
}

#[test]
fn a_pure_gain_changes_energy_not_shape() {
    let (dt, n) = (0.02, 3000);
    let x = two_tone(dt, n, 1.0, 0.5);
    let y: Vec<f64> = x.iter().map(|v| -0.3 * v).collect();
    let c = compare_signals(&x, &y, dt, &CompareOptions::default()).unwrap();
    assert!((c.shape_correlation - 1.0).abs() < 1e-12);
    assert!((c.band_energy_kept - 0.09).abs() < 1e-12);
    assert!((c.energy_ratio - 0.09).abs() < 1e-12);
    assert!((c.score - 1.0).abs() < 1e-12);
}

#[test]
fn removing_the_out_of_band_tone_narrows_the_band_and_changes_the_shape() {
    let (dt, n) = (0.02, 3000);
    let loaded = two_tone(dt, n, 1.0, 1.0); // 0.5 rad/s in band, 4 rad/s outside
    let final_ = two_tone(dt, n, 1.0, 0.0);
    let c = compare_signals(&loaded, &final_, dt, &CompareOptions::default()).unwrap();
    assert!(c.shape_correlation < 0.95);
    // the in-band tone is untouched
    assert!((c.band_energy_kept - 1.0).abs() < 0.02);
    // the loaded signal has about half its energy in band, the final nearly all of it
    assert!((c.band_fraction_loaded - 0.5).abs() < 0.05);
    assert!(c.band_fraction_final > 0.95);
    assert!(c.band_share_retention < 0.6);
    assert!(c.band_width_ratio < 0.2);
    assert!(c.energy_band_final_rad_s[1] < 1.0 && c.energy_band_loaded_rad_s[1] > 3.5);
}

#[test]
fn mismatched_or_empty_signals_are_errors() {
    let o = CompareOptions::default();
    assert!(compare_signals(&[1.0, 2.0, 3.0], &[1.0, 2.0], 0.1, &o).is_err());
    assert!(compare_signals(&[0.0; 100], &[0.0; 100], 0.1, &o).is_err());
    let bad = CompareOptions {
        band_hi_rad_s: 0.1,
        ..o
    };
    assert!(compare_signals(&[1.0; 100], &[1.0; 100], 0.1, &bad).is_err());
}
