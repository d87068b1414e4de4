//! Frequency responses against the closed form of a short-period-only model, and eq. 10
//! against the closed form of a first-order lag.

use aero_model::{linearise, Derivatives, LinearModel};
use spectral::{
    fall_from, fall_of, log_grid, state_response, term_responses, Complex64, Equation,
    FallReference, FallScale,
};

/// A real number as a complex one.
fn real(re: f64) -> Complex64 {
    Complex64::new(re, 0.0)
}

/// A short-period-only model: V and theta decoupled (all X, Z_V, M_V zero).
fn short_period_model() -> (LinearModel, Derivatives) {
    let d = Derivatives {
        z_alpha: -0.45,
        z_q: -0.02,
        z_de: -0.02,
        m_alpha: -0.11,
        m_q: -0.37,
        m_de: -0.27,
        ..Derivatives::default()
    };
    (LinearModel::from_derivatives(&d, 68.0), d)
}

#[test]
fn short_period_terms_match_the_closed_form() {
    let (lin, d) = short_period_model();
    let grid = log_grid(0.1, 10.0, 41).unwrap();
    let r = term_responses(&lin, &grid).unwrap();
    // only the non-zero derivatives give terms
    let names: Vec<&str> = r.terms.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["Z_alpha", "Z_q", "Z_de", "M_alpha", "M_q", "M_de"]);
    for (i, &w) in grid.iter().enumerate() {
        let s = Complex64::new(0.0, w);
        // Delta = (s - Za)(s - Mq) - (1 + Zq) Ma
        let delta = (s - real(d.z_alpha)) * (s - real(d.m_q)) - real((1.0 + d.z_q) * d.m_alpha);
        let alpha = (s.scale(d.z_de) + real((1.0 + d.z_q) * d.m_de - d.z_de * d.m_q)) / delta;
        let q = (s.scale(d.m_de) + real(d.m_alpha * d.z_de - d.z_alpha * d.m_de)) / delta;
        let g = r.states[i];
        assert!((g[1] - alpha).norm() < 1e-12 * alpha.norm());
        assert!((g[2] - q).norm() < 1e-12 * q.norm());
        assert!(g[0].norm() < 1e-15, "V is decoupled");
        // theta = q / s
        assert!((g[3] - q / s).norm() < 1e-12 * (q / s).norm());
        let amp = |n: &str| r.term(n).unwrap().amplitude[i];
        assert!((amp("M_alpha") - d.m_alpha.abs() * alpha.norm()).abs() < 1e-12);
        assert!((amp("M_q") - d.m_q.abs() * q.norm()).abs() < 1e-12);
        assert!((amp("Z_alpha") - d.z_alpha.abs() * alpha.norm()).abs() < 1e-12);
        assert!((amp("Z_q") - d.z_q.abs() * q.norm()).abs() < 1e-12);
        assert_eq!(amp("M_de"), d.m_de.abs());
        // the left side qdot/de = |s q/de| = |M_alpha alpha + M_q q + M_de|
        let sum = alpha.scale(d.m_alpha) + q.scale(d.m_q) + real(d.m_de);
        let lhs = r.lhs_amplitude(Equation::M)[i];
        assert!((lhs - (s * q).norm()).abs() < 1e-12 * lhs);
        assert!((lhs - sum.norm()).abs() < 1e-12 * lhs);
    }
}

#[test]
fn airliner_responses_solve_the_linear_system() {
    let t = aero_model::research_trim().unwrap();
    let lin = linearise(&t).unwrap();
    for w in [0.1, 0.153, 0.548, 1.37, 10.0] {
        let g = state_response(&lin.a, &lin.b, w).unwrap();
        let norm = g.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for i in 0..4 {
            // (i w I - A) g - b = 0
            let mut r = Complex64::new(0.0, w) * g[i] - real(lin.b[i]);
            for j in 0..4 {
                r -= g[j].scale(lin.a[i][j]);
            }
            assert!(r.norm() < 1e-10 * (1.0 + w) * norm, "row {i} at {w}: {r:?}");
        }
    }
    // a pole on the imaginary axis is an error
    let a = [
        [0.0, 1.0, 0.0, 0.0],
        [-4.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0],
        [0.0, 0.0, 0.0, -1.0],
    ];
    assert!(state_response(&a, &[0.0, 1.0, 0.0, 0.0], 2.0).is_err());
}

#[test]
fn eq10_on_a_first_order_lag_matches_the_closed_form() {
    // |T| = 1 / sqrt(1 + w^2): L(w) = -10 log10(1 + w^2), maximum at the low end.
    let grid = log_grid(0.1, 10.0, 4001).unwrap();
    let amp: Vec<f64> = grid.iter().map(|w| 1.0 / (1.0 + w * w).sqrt()).collect();
    let level = |w: f64| -10.0 * (1.0 + w * w).log10();
    for k in [0.6, 0.65, 0.7] {
        let f = fall_of(&grid, &amp, k, FallScale::Decibel).unwrap();
        let a2 = level(0.1) - level(10.0);
        assert!((f.max_fall - a2).abs() < 1e-9);
        assert_eq!(f.peak_rad_s, 0.1);
        let target = level(0.1) - k * a2;
        let w = (10f64.powf(-target / 10.0) - 1.0).sqrt();
        let got = f.omega_high_rad_s.unwrap();
        assert!((got / w - 1.0).abs() < 1e-4, "k {k}: {got} vs {w}");
        // same answer from the low end (the maximum is there)
        let g = fall_from(&grid, &amp, k, FallScale::Decibel, FallReference::LowEnd).unwrap();
        assert_eq!(g.omega_high_rad_s, f.omega_high_rad_s);
        // linear: |T| = 1 - k (1 - |T(10)|) relative to |T(0.1)|
        let l = fall_of(&grid, &amp, k, FallScale::Linear).unwrap();
        let (a0, a1) = (amp[0], amp[amp.len() - 1]);
        let t = a0 - k * (a0 - a1);
        let wl = (1.0 / (t * t) - 1.0).sqrt();
        assert!((l.omega_high_rad_s.unwrap() / wl - 1.0).abs() < 1e-4);
    }
}

#[test]
fn eq10_peak_reference_measures_from_a_resonance() {
    // A resonance at 1 rad/s: the fall counts from the peak, not from the low end.
    let grid = log_grid(0.1, 10.0, 2001).unwrap();
    let amp: Vec<f64> = grid
        .iter()
        .map(|&w| (Complex64::ONE / Complex64::new(1.0 - w * w, 0.2 * w)).norm())
        .collect();
    let f = fall_of(&grid, &amp, 0.65, FallScale::Decibel).unwrap();
    assert!((f.peak_rad_s - (1.0f64 - 2.0 * 0.01).sqrt()).abs() < 0.01);
    assert!(f.omega_high_rad_s.unwrap() > f.peak_rad_s);
    let low = fall_from(&grid, &amp, 0.65, FallScale::Decibel, FallReference::LowEnd).unwrap();
    // from the low end (0 dB) the same fraction is reached later: the curve first rises
    assert!(low.omega_high_rad_s.unwrap() > f.omega_high_rad_s.unwrap());
}

#[test]
fn flat_terms_have_no_omega_high_and_bad_k_is_rejected() {
    let grid = log_grid(0.1, 10.0, 11).unwrap();
    let flat = vec![0.27; 11];
    assert_eq!(
        fall_of(&grid, &flat, 0.65, FallScale::Decibel)
            .unwrap()
            .omega_high_rad_s,
        None
    );
    assert!(fall_of(&grid, &flat, 1.0, FallScale::Decibel).is_err());
    assert!(fall_of(&grid, &flat[..5], 0.65, FallScale::Decibel).is_err());
}
