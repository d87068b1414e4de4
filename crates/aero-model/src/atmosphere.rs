//! International Standard Atmosphere (ISO 2533), troposphere and lower stratosphere.

/// Standard gravitational acceleration, m/s^2.
pub const G0_MPS2: f64 = 9.80665;
/// Sea-level standard temperature, K.
pub const T0_K: f64 = 288.15;
/// Sea-level standard pressure, Pa.
pub const P0_PA: f64 = 101_325.0;
/// Specific gas constant of dry air, J/(kg K).
pub const R_AIR: f64 = 287.052_87;
/// Temperature lapse rate in the troposphere, K/m.
pub const LAPSE_K_PER_M: f64 = -0.0065;
/// Tropopause altitude, m.
pub const TROPOPAUSE_M: f64 = 11_000.0;
/// Highest altitude the model accepts, m.
pub const MAX_ALTITUDE_M: f64 = 20_000.0;

/// Atmospheric state at one geopotential altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Atmosphere {
    /// Temperature, K.
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s.
    pub speed_of_sound_mps: f64,
}

/// ISA at geopotential altitude `altitude_m` (clamped to 0..20 km is the caller's job;
/// values outside are extrapolated with the nearest layer's law).
pub fn isa(altitude_m: f64) -> Atmosphere {
    let (t, p) = if altitude_m <= TROPOPAUSE_M {
        let t = T0_K + LAPSE_K_PER_M * altitude_m;
        let p = P0_PA * (t / T0_K).powf(-G0_MPS2 / (LAPSE_K_PER_M * R_AIR));
        (t, p)
    } else {
        let t11 = T0_K + LAPSE_K_PER_M * TROPOPAUSE_M;
        let p11 = P0_PA * (t11 / T0_K).powf(-G0_MPS2 / (LAPSE_K_PER_M * R_AIR));
        let p = p11 * (-G0_MPS2 * (altitude_m - TROPOPAUSE_M) / (R_AIR * t11)).exp();
        (t11, p)
    };
    Atmosphere {
        temperature_k: t,
        pressure_pa: p,
        density_kg_m3: p / (R_AIR * t),
        speed_of_sound_mps: (1.4 * R_AIR * t).sqrt(),
    }
}

/// ISA density at `altitude_m`, kg/m^3 (the density of [`isa`], computed without the
/// pressure and speed of sound: it is evaluated in every step of a simulation).
#[inline]
pub fn density(altitude_m: f64) -> f64 {
    if altitude_m <= TROPOPAUSE_M {
        let theta = (T0_K + LAPSE_K_PER_M * altitude_m) / T0_K;
        P0_PA / (R_AIR * T0_K) * theta.powf(-G0_MPS2 / (LAPSE_K_PER_M * R_AIR) - 1.0)
    } else {
        isa(altitude_m).density_kg_m3
    }
}
