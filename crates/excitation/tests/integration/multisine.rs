//! Multisines: the harmonics of the band, orthogonal inputs, the peak at the amplitude, a
//! relative peak factor well below Schroeder's start, deterministic.

use excitation::multisine::{Multisine, Spectrum};

#[test]
fn the_harmonics_are_those_of_one_over_the_period_inside_the_band() {
    let m = Multisine::design(0.15, 2.5, 50.0, 1.0, 1, &Spectrum::Flat)
        .unwrap()
        .remove(0);
    let w0 = std::f64::consts::TAU / 50.0;
    assert_eq!(m.harmonics, (2..=19).collect::<Vec<u32>>());
    for w in m.frequencies_rad_s() {
        assert!((0.15..=2.5).contains(&w), "{w}");
    }
    assert!(m.frequencies_rad_s()[0] - 2.0 * w0 == 0.0);
}

#[test]
fn orthogonal_inputs_have_disjoint_harmonics_and_zero_inner_product_over_the_period() {
    let ms = Multisine::design(0.3, 6.0, 40.0, 0.05, 3, &Spectrum::Flat).unwrap();
    assert_eq!(ms.len(), 3);
    for i in 0..3 {
        for j in 0..3 {
            if i != j {
                assert!(ms[i].harmonics.iter().all(|k| !ms[j].harmonics.contains(k)));
            }
        }
    }
    // Sampled over one period (an integer number of samples), the inner products vanish.
    let (rate, n) = (50.0, 2000);
    let x: Vec<Vec<f64>> = ms.iter().map(|m| m.sample(rate, n)).collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let norm = dot(&x[0], &x[0]);
    assert!(dot(&x[0], &x[1]).abs() < 1e-9 * norm);
    assert!(dot(&x[1], &x[2]).abs() < 1e-9 * norm);
}

#[test]
fn the_peak_is_the_amplitude_and_the_optimised_peak_factor_beats_schroeder() {
    let m = Multisine::design(0.15, 2.5, 50.0, 0.35, 1, &Spectrum::Flat)
        .unwrap()
        .remove(0);
    let x = m.sample(200.0, 10000);
    let peak = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!((peak - 0.35).abs() < 0.01 * 0.35, "{peak}");
    // Schroeder's phases for the same harmonics.
    let n = m.harmonics.len() as f64;
    let schroeder = Multisine {
        phases: (1..=m.harmonics.len())
            .map(|k| -std::f64::consts::PI * (k * k) as f64 / n)
            .collect(),
        ..m.clone()
    };
    let (opt, sch) = (m.relative_peak_factor(), schroeder.relative_peak_factor());
    assert!(opt < sch, "optimised {opt} vs Schroeder {sch}");
    // Morelli (SIDPAC `mkmsswp`; Morelli & Klein 2006, sec. 9.3) reports relative peak
    // factors of about 1.0-1.1 for optimised phases: within 10 % of that range.
    assert!((0.9..=1.21).contains(&opt), "{opt}");
    // Deterministic.
    assert_eq!(
        m,
        Multisine::design(0.15, 2.5, 50.0, 0.35, 1, &Spectrum::Flat)
            .unwrap()
            .remove(0)
    );
}

#[test]
fn the_relative_peak_factor_is_within_ten_percent_of_morellis_for_many_harmonic_counts() {
    // Bands over 50 s giving 5 to 38 harmonics (1.06-1.16 measured); Morelli's optimised designs are at about
    // 1.0-1.1, so every one must lie in 0.9-1.21.
    for high in [0.8, 1.17, 1.74, 2.5, 5.0] {
        let m = Multisine::design(0.15, high, 50.0, 1.0, 1, &Spectrum::Flat)
            .unwrap()
            .remove(0);
        let pf = m.relative_peak_factor();
        eprintln!(
            "{} harmonics: relative peak factor {pf:.3}",
            m.harmonics.len()
        );
        assert!(
            (0.9..=1.21).contains(&pf),
            "{} harmonics: {pf}",
            m.harmonics.len()
        );
    }
}

#[test]
fn a_band_without_a_harmonic_per_input_is_refused_naming_the_band() {
    let e = Multisine::design(0.15, 0.2, 10.0, 1.0, 1, &Spectrum::Flat).unwrap_err();
    assert_eq!(e.field(), "band_rad_s");
    let e =
        Multisine::design(0.15, 2.5, 50.0, 1.0, 1, &Spectrum::Weights(vec![1.0; 3])).unwrap_err();
    assert_eq!(e.field(), "spectrum");
}
