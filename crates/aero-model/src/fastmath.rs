//! Cheap replacements for the transcendental calls of the derivative evaluation.
//!
//! The equations of motion ([`crate::dynamics`]) are evaluated four times per RK4 step; libm's
//! `sincos` (twice: angle of attack and flight-path angle) and `pow` (ISA density) were about
//! 60 % of an evaluation's instructions (issue 19). Each function below has a domain on which
//! it is a short polynomial and falls back to the libm call outside it, so it is defined, and
//! as accurate as libm, everywhere.
//!
//! **[`sin_cos`]**, domain `|x| <= pi/4` (45 deg; the flight envelope's angles of attack and
//! flight-path angles are inside it, `check_state` stops a run at 1 rad): the fdlibm kernels
//! `__kernel_sin` / `__kernel_cos` (Sun Microsystems, 1993; also FreeBSD's and musl's),
//! with `z = x^2`,
//!
//! ```text
//! sin x = x + x z (S1 + z (S2 + z (S3 + z (S4 + z (S5 + z S6)))))
//! cos x = w + (((1 - w) - z/2) + z^2 (C1 + z (C2 + z (C3 + z (C4 + z (C5 + z C6)))))),  w = 1 - z/2
//! ```
//!
//! minimax polynomials whose approximation error is below 2^-58 relative on the domain, so the
//! result is within 1 ulp of the true value; the test
//! `fastmath::sin_cos_is_within_one_ulp_of_libm_and_falls_back_outside` asserts at most 1 ulp
//! from libm over the domain (a dense grid and 200 000 random points) and bit equality with
//! libm outside it. Most results equal libm's; the others differ in the last bit.
//!
//! **[`density`]**, domain `0 <= h <= 11 000 m` (the troposphere): ISA density
//! `rho(h) = rho0 theta^n`, `theta = 1 + L h / T0`, `n = -g/(L R) - 1 = 4.2559`, rewritten around
//! the nearest node `h_k = 500 k` m (23 nodes, `rho_k` computed once per process by the libm
//! form [`crate::atmosphere::density`]):
//!
//! ```text
//! rho(h) = rho_k (1 + u)^n,   u = L (h - h_k) / T_k,   T_k = T0 + L h_k,   |u| <= 0.0076
//! (1 + u)^n = sum_{j=0}^{8} binom(n, j) u^j + R,   |R| < |binom(n, 9)| u^9 < 1e-22
//! ```
//!
//! summed by Horner. The truncation is far below rounding. Against the exact value of the
//! formula (the f64 constants taken as exact; an mpmath check at 200 bits, 20 000 random
//! altitudes) the expansion is within 4.1 ulp, libm's form `rho0 * pow(theta, n)` within 7.0 ulp
//! (pow amplifies the rounding of `theta` n times), and the two differ by at most 9 ulp
//! (2e-15 relative) over the test's 320 000 altitudes; about 80 % of the results differ. The test `fastmath::density_is_within_ten_ulp_of_libm_and_falls_back_outside`
//! asserts at most 10 ulp from libm's form over the domain and bit equality outside it
//! (below sea level and in the stratosphere the libm form is used).
//!
//! Both are pure functions of their argument (no state, no rounding-mode dependence), so runs
//! stay deterministic across threads and repetitions.
//!
//! **[`first_non_finite`]** is the one vectorised finite check of the data paths (the records'
//! columns in `ident-ls`, the regressions' columns, the validation responses): the same answer
//! as `position(|x| !x.is_finite())`, at about a quarter of its instructions.

use crate::atmosphere::{self, LAPSE_K_PER_M, T0_K, TROPOPAUSE_M};
use std::sync::LazyLock;

/// Index of the first non-finite value of `v` (NaN or infinite), `None` when all are finite.
///
/// The same answer as `v.iter().position(|x| !x.is_finite())`, by a pass the compiler
/// vectorises: `x * 0` is zero for a finite `x` and NaN otherwise, and a NaN in a sum stays
/// NaN, so a block of 64 values is scanned element by element only when its sum of `x * 0`
/// is NaN. The data checks of a record (every column of every record) ran at about four
/// instructions per value the scalar way (issue 19).
///
/// ```
/// use aero_model::fastmath::first_non_finite;
/// let mut v = vec![1.0; 300];
/// assert_eq!(first_non_finite(&v), None);
/// v[200] = f64::INFINITY;
/// v[250] = f64::NAN;
/// assert_eq!(first_non_finite(&v), Some(200));
/// ```
pub fn first_non_finite(v: &[f64]) -> Option<usize> {
    const BLOCK: usize = 64;
    for (b, chunk) in v.chunks(BLOCK).enumerate() {
        let mut acc = [0.0f64; 8];
        let mut lanes = chunk.chunks_exact(8);
        for c in &mut lanes {
            for (a, x) in acc.iter_mut().zip(c) {
                *a += x * 0.0;
            }
        }
        let mut s = acc.iter().sum::<f64>();
        for x in lanes.remainder() {
            s += x * 0.0;
        }
        if s.is_nan() {
            return chunk
                .iter()
                .position(|x| !x.is_finite())
                .map(|i| b * BLOCK + i);
        }
    }
    None
}

/// Upper end of [`sin_cos`]'s polynomial domain, rad (pi/4).
pub const SIN_COS_DOMAIN_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// 2^-27: below it `x^3/6 < ulp(x)/2`.
const TINY: f64 = 7.450_580_596_923_828e-9;

// The coefficients as fdlibm publishes them (21 digits; each is the f64 it rounds to).
#[allow(clippy::excessive_precision)]
const S1: f64 = -1.666_666_666_666_663_243_48e-1;
#[allow(clippy::excessive_precision)]
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
#[allow(clippy::excessive_precision)]
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
#[allow(clippy::excessive_precision)]
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
#[allow(clippy::excessive_precision)]
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
#[allow(clippy::excessive_precision)]
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

#[allow(clippy::excessive_precision)]
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
#[allow(clippy::excessive_precision)]
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
#[allow(clippy::excessive_precision)]
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
#[allow(clippy::excessive_precision)]
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
#[allow(clippy::excessive_precision)]
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
#[allow(clippy::excessive_precision)]
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)`: the fdlibm polynomial kernels for `|x| <= pi/4`, libm's `sin_cos`
/// otherwise (and for NaN). Within 1 ulp of libm (module docs).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax < TINY {
        // sin x = x and cos x = 1 to double precision (and sin(-0) = -0)
        (x, 1.0)
    } else if ax <= SIN_COS_DOMAIN_RAD {
        let z = x * x;
        let v = z * x;
        let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        let s = x + v * (S1 + z * r);
        let rc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        let c = w + (((1.0 - w) - hz) + z * rc);
        (s, c)
    } else {
        x.sin_cos()
    }
}

/// [`sin_cos`] of each of `L` lanes, bit for bit: the same operations lane by lane, written
/// over arrays so that the compiler runs the lanes in vector instructions (a batch of
/// simulations, [`crate::Airframe::derivative_lanes`]). When every lane is in the polynomial
/// domain the kernels run on all lanes and a lane below `TINY` takes `(x, 1)` afterwards, as
/// the scalar form's first branch; otherwise each lane goes through [`sin_cos`].
#[inline(always)]
pub fn sin_cos_lanes<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    // `<=` is false for NaN, so a NaN lane takes the scalar form (libm) as well
    if !x.iter().all(|v| v.abs() <= SIN_COS_DOMAIN_RAD) {
        let mut s = [0.0; L];
        let mut c = [0.0; L];
        for l in 0..L {
            (s[l], c[l]) = sin_cos(x[l]);
        }
        return (s, c);
    }
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    for l in 0..L {
        let x = x[l];
        let z = x * x;
        let v = z * x;
        let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        s[l] = x + v * (S1 + z * r);
        let rc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        c[l] = w + (((1.0 - w) - hz) + z * rc);
    }
    for l in 0..L {
        if x[l].abs() < TINY {
            s[l] = x[l];
            c[l] = 1.0;
        }
    }
    (s, c)
}

/// Spacing of [`density`]'s nodes, m.
pub const DENSITY_NODE_SPACING_M: f64 = 500.0;
const N_NODES: usize = 23; // 0, 500, ..., 11 000 m
const N_TERMS: usize = 9; // binom(n, 0..=8)

struct DensityTable {
    /// `rho_k`, kg/m^3.
    rho: [f64; N_NODES],
    /// `L / T_k`, 1/m.
    lapse_over_t: [f64; N_NODES],
    /// `binom(n, j)`, highest first (Horner order).
    binom: [f64; N_TERMS],
}

static DENSITY_TABLE: LazyLock<DensityTable> = LazyLock::new(|| {
    let n = -atmosphere::G0_MPS2 / (LAPSE_K_PER_M * atmosphere::R_AIR) - 1.0;
    let mut rho = [0.0; N_NODES];
    let mut lapse_over_t = [0.0; N_NODES];
    for k in 0..N_NODES {
        let h = k as f64 * DENSITY_NODE_SPACING_M;
        rho[k] = atmosphere::density(h);
        lapse_over_t[k] = LAPSE_K_PER_M / (T0_K + LAPSE_K_PER_M * h);
    }
    let mut b = [0.0; N_TERMS];
    b[0] = 1.0;
    for j in 1..N_TERMS {
        b[j] = b[j - 1] * (n - (j - 1) as f64) / j as f64;
    }
    let mut binom = [0.0; N_TERMS];
    for j in 0..N_TERMS {
        binom[j] = b[N_TERMS - 1 - j];
    }
    DensityTable {
        rho,
        lapse_over_t,
        binom,
    }
});

/// ISA density at `altitude_m`, kg/m^3: the node expansion of the module docs on
/// `0..=11 000` m, [`crate::atmosphere::density`] (libm `pow`/`exp`) outside. Within 10 ulp of
/// the latter (module docs).
///
/// Always inlined (issue 19): as a call it cost the derivative evaluation a spill of every
/// live floating-point value (the x86-64 ABI saves no vector register across a call); the
/// libm fallback outside the nodes stays a call.
#[inline(always)]
pub fn density(altitude_m: f64) -> f64 {
    // `!(..)` so that NaN falls back as well
    if !(0.0..=TROPOPAUSE_M).contains(&altitude_m) {
        return density_outside(altitude_m);
    }
    let t = &*DENSITY_TABLE;
    // round to the nearest node (altitude_m >= 0, so truncation of x + 0.5 rounds); the value
    // is within 0.5..=22.5, where `as i32` truncates as `as usize` does, in fewer
    // instructions (its saturation needs no 64-bit unsigned fix-up)
    let k = ((altitude_m * (1.0 / DENSITY_NODE_SPACING_M) + 0.5) as i32 as usize).min(N_NODES - 1);
    let u = (altitude_m - k as f64 * DENSITY_NODE_SPACING_M) * t.lapse_over_t[k];
    let mut p = t.binom[0];
    for &b in &t.binom[1..] {
        p = p * u + b;
    }
    t.rho[k] * p
}

/// [`density`] of each of `L` lanes, bit for bit (the same operations lane by lane, as
/// [`sin_cos_lanes`]); when a lane is outside the nodes' range every lane goes through
/// [`density`].
#[inline(always)]
pub fn density_lanes<const L: usize>(altitude_m: [f64; L]) -> [f64; L] {
    if !altitude_m.iter().all(|h| (0.0..=TROPOPAUSE_M).contains(h)) {
        return altitude_m.map(density);
    }
    let t = &*DENSITY_TABLE;
    let mut u = [0.0; L];
    let mut rho = [0.0; L];
    for l in 0..L {
        let h = altitude_m[l];
        let k = ((h * (1.0 / DENSITY_NODE_SPACING_M) + 0.5) as i32 as usize).min(N_NODES - 1);
        u[l] = (h - k as f64 * DENSITY_NODE_SPACING_M) * t.lapse_over_t[k];
        rho[l] = t.rho[k];
    }
    let mut p = [t.binom[0]; L];
    for &b in &t.binom[1..] {
        for l in 0..L {
            p[l] = p[l] * u[l] + b;
        }
    }
    for l in 0..L {
        p[l] *= rho[l];
    }
    p
}

/// [`density`] outside `0..=11 000` m (and for NaN): libm's form.
#[cold]
#[inline(never)]
fn density_outside(altitude_m: f64) -> f64 {
    atmosphere::density(altitude_m)
}
