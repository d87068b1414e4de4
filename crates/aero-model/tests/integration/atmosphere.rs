//! The ISA atmosphere against published table values (moved from the unit tests).

use aero_model::{density, isa};
use approx::assert_relative_eq;

#[test]
fn sea_level_values() {
    let a = isa(0.0);
    assert_relative_eq!(a.density_kg_m3, 1.225, epsilon = 1e-3);
    assert_relative_eq!(a.speed_of_sound_mps, 340.294, epsilon = 1e-2);
}

#[test]
fn published_points() {
    // ISA tables (geopotential altitude): 5000 m -> 0.7364 kg/m^3, 11000 m -> 0.3639, 15000 m -> 0.19367.
    assert_relative_eq!(density(5000.0), 0.7364, epsilon = 5e-4);
    assert_relative_eq!(density(11_000.0), 0.3639, epsilon = 5e-4);
    assert_relative_eq!(density(15_000.0), 0.19367, epsilon = 5e-4);
}

#[test]
fn fast_density_is_the_isa_density() {
    for k in 0..45 {
        let h = -500.0 + k as f64 * 500.0;
        assert_relative_eq!(density(h), isa(h).density_kg_m3, max_relative = 1e-13);
    }
}

#[test]
fn density_decreases_with_altitude() {
    let mut last = f64::INFINITY;
    for k in 0..40 {
        let d = density(k as f64 * 500.0);
        assert!(d < last);
        last = d;
    }
}
