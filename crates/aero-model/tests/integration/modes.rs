//! Mode extraction on block-diagonal state matrices (moved from the unit tests).

use aero_model::modes;

#[test]
fn block_diagonal_modes() {
    // Two decoupled second-order systems: s^2 + 2 z w s + w^2.
    let (w1, z1, w2, z2) = (2.0, 0.6, 0.2, 0.05);
    let a = [
        [0.0, 1.0, 0.0, 0.0],
        [-w1 * w1, -2.0 * z1 * w1, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, -w2 * w2, -2.0 * z2 * w2],
    ];
    let m = modes(&a).unwrap();
    assert!((m.short_period.omega_rad_s - w1).abs() < 1e-10);
    assert!((m.short_period.damping - z1).abs() < 1e-10);
    assert!((m.phugoid.omega_rad_s - w2).abs() < 1e-10);
    assert!((m.phugoid.damping - z2).abs() < 1e-10);
    assert!(m.phugoid.oscillatory);
}

#[test]
fn unstable_real_split_is_flagged() {
    let a = [
        [-0.01, 0.0, 0.0, 0.0],
        [0.0, -0.02, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0],
        [0.0, 0.0, 0.0, -1.5],
    ];
    let m = modes(&a).unwrap();
    assert!(!m.short_period.regular);
    assert!(m.short_period.omega_rad_s.is_finite());
}
