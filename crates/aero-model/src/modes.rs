//! Short-period and phugoid modes from the eigenvalues of `A`.

use crate::error::AeroError;
use crate::linear::NX;
use faer::Mat;

/// One second-order mode (a pair of eigenvalues).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Natural frequency `sqrt(|l1 l2|)`, rad/s.
    pub omega_rad_s: f64,
    /// Damping ratio `-(l1 + l2) / (2 omega)` (above 1 for a real stable pair; negative unstable).
    pub damping: f64,
    /// True when the pair is complex (an oscillation).
    pub oscillatory: bool,
    /// True when the pair has a positive real product, i.e. is not a divergence/convergence split.
    pub regular: bool,
    /// The two eigenvalues as `(re, im)`.
    pub eigenvalues: [(f64, f64); 2],
}

impl Mode {
    fn from_pair(l1: (f64, f64), l2: (f64, f64)) -> Mode {
        // For a complex-conjugate pair or two real roots: product and sum are real.
        let prod = l1.0 * l2.0 - l1.1 * l2.1;
        let sum = l1.0 + l2.0;
        let omega = prod.abs().sqrt();
        let damping = if omega > 0.0 {
            -sum / (2.0 * omega)
        } else {
            0.0
        };
        Mode {
            omega_rad_s: omega,
            damping,
            oscillatory: l1.1.abs() > 1e-12,
            regular: prod > 0.0,
            eigenvalues: [l1, l2],
        }
    }

    /// Damped period `2 pi / (omega sqrt(1 - zeta^2))` for an oscillatory mode, s.
    pub fn period_s(&self) -> Option<f64> {
        let wd = self.eigenvalues[0].1.abs();
        (self.oscillatory && wd > 0.0).then(|| 2.0 * std::f64::consts::PI / wd)
    }
}

/// A mode as reports show it: natural frequency, damping ratio and damped period.
///
/// Serialised (feature `serde`) as `{ omega_rad_s, damping_ratio, period_s }`, `period_s`
/// `null` for a real pair.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ModeSummary {
    /// Natural frequency, rad/s.
    pub omega_rad_s: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Damped period, s (`None` when the pair is real).
    pub period_s: Option<f64>,
}

impl ModeSummary {
    /// The summary of `m` ([`Mode::period_s`] as the period).
    pub fn of(m: &Mode) -> Self {
        ModeSummary {
            omega_rad_s: m.omega_rad_s,
            damping_ratio: m.damping,
            period_s: m.period_s(),
        }
    }

    /// The damped period, or `2 pi / omega` for a non-oscillatory pair, s.
    pub fn period_or_cycle_s(&self) -> f64 {
        self.period_s
            .unwrap_or(2.0 * std::f64::consts::PI / self.omega_rad_s)
    }
}

/// The two longitudinal modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongitudinalModes {
    /// The faster pair.
    pub short_period: Mode,
    /// The slower pair.
    pub phugoid: Mode,
}

/// Eigenvalues of a 4x4 state matrix as `(re, im)`, sorted by modulus (descending), with
/// complex pairs kept next to each other.
pub fn eigenvalues(a: &[[f64; NX]; NX]) -> Result<[(f64, f64); NX], AeroError> {
    let m = Mat::<f64>::from_fn(NX, NX, |i, j| a[i][j]);
    let ev = m
        .eigenvalues()
        .map_err(|e| AeroError::Modes(format!("eigenvalue solver failed: {e:?}")))?;
    if ev.len() != NX || ev.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
        return Err(AeroError::Modes("non-finite eigenvalues".into()));
    }
    let mut out: Vec<(f64, f64)> = ev.iter().map(|z| (z.re, z.im)).collect();
    out.sort_by(|x, y| {
        let mx = x.0.hypot(x.1);
        let my = y.0.hypot(y.1);
        my.total_cmp(&mx).then(y.1.total_cmp(&x.1))
    });
    Ok([out[0], out[1], out[2], out[3]])
}

/// Splits the eigenvalues of `a` into short period (the larger-modulus pair) and phugoid.
pub fn modes(a: &[[f64; NX]; NX]) -> Result<LongitudinalModes, AeroError> {
    let ev = eigenvalues(a)?;
    // Pair complex conjugates first; otherwise pair by modulus.
    let mut used = [false; NX];
    let mut pairs: Vec<((f64, f64), (f64, f64))> = Vec::with_capacity(2);
    for i in 0..NX {
        if used[i] || ev[i].1.abs() <= 1e-12 {
            continue;
        }
        if let Some(j) = (0..NX).find(|&j| {
            j != i
                && !used[j]
                && (ev[j].0 - ev[i].0).abs() < 1e-9 * (1.0 + ev[i].0.abs())
                && (ev[j].1 + ev[i].1).abs() < 1e-9 * (1.0 + ev[i].1.abs())
        }) {
            used[i] = true;
            used[j] = true;
            pairs.push((ev[i], ev[j]));
        }
    }
    let rest: Vec<(f64, f64)> = (0..NX).filter(|&i| !used[i]).map(|i| ev[i]).collect();
    for ch in rest.chunks(2) {
        if ch.len() == 2 {
            pairs.push((ch[0], ch[1]));
        }
    }
    if pairs.len() != 2 {
        return Err(AeroError::Modes(
            "could not pair the eigenvalues into two modes".into(),
        ));
    }
    let m0 = Mode::from_pair(pairs[0].0, pairs[0].1);
    let m1 = Mode::from_pair(pairs[1].0, pairs[1].1);
    let (sp, ph) = if m0.omega_rad_s >= m1.omega_rad_s {
        (m0, m1)
    } else {
        (m1, m0)
    };
    Ok(LongitudinalModes {
        short_period: sp,
        phugoid: ph,
    })
}
