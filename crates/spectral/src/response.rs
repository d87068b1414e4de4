//! Frequency responses of the linear model per unit elevator, and the contribution of each
//! term of the X, Z and M equations (the paper's Fig. 9 and eqs. 10-13).
//!
//! The state response is `G(i omega) = (i omega I - A)^{-1} B` of the open-loop linear model
//! `x = [dV, dalpha, q, dtheta]`, solved per frequency by complex Gaussian elimination with
//! partial pivoting. The equations of the model (rows of `A`, `B`) are
//!
//! ```text
//! X:  Vdot     = X_V V + X_alpha alpha + X_q q + X_theta theta + X_de de
//! Z:  alphadot = Z_V V + Z_alpha alpha + (1 + Z_q) q + Z_theta theta + Z_de de
//! M:  qdot     = M_V V + M_alpha alpha + M_q q + M_theta theta + M_de de
//! ```
//!
//! (alphadot effects folded in, the primed derivatives of the paper's eq. 9). The *term*
//! `M_alpha alpha/de` is the complex response `M_alpha G_alpha(i omega)`; its amplitude is what
//! Fig. 9 plots. The kinematic `1 q` in the Z equation is not a derivative and is not a term;
//! the `Z_q q` term is. Terms whose derivative is exactly zero are omitted.

use crate::complex::{div, real, Complex64};
use crate::error::SpectralError;
use aero_model::{LinearModel, NX};

/// One of the three force/moment equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Equation {
    /// Along the flight path (drag): `Vdot`.
    X,
    /// Normal to the flight path (lift): `alphadot`.
    Z,
    /// Pitch moment: `qdot`.
    M,
}

impl Equation {
    /// All three, in the order X, Z, M.
    pub const ALL: [Equation; 3] = [Equation::X, Equation::Z, Equation::M];
    /// `"X"`, `"Z"` or `"M"`.
    pub fn name(self) -> &'static str {
        match self {
            Equation::X => "X",
            Equation::Z => "Z",
            Equation::M => "M",
        }
    }
    /// Row of `A` and `B`.
    pub fn row(self) -> usize {
        match self {
            Equation::X => 0,
            Equation::Z => 1,
            Equation::M => 2,
        }
    }
    /// The left side (`Vdot/de`, ...), as plot labels spell it.
    pub fn lhs_name(self) -> &'static str {
        match self {
            Equation::X => "Vdot/de",
            Equation::Z => "alphadot/de",
            Equation::M => "qdot/de",
        }
    }
}

/// State names in `x` order.
pub const STATE_NAMES: [&str; NX] = ["V", "alpha", "q", "theta"];

/// The amplitude response of one term of one equation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TermResponse {
    /// Derivative name (`M_V`, `M_alpha`, `M_q`, `M_theta`, `M_de`, ...).
    pub name: String,
    /// The equation it belongs to.
    pub equation: Equation,
    /// The state it multiplies (`None` for the elevator term).
    pub state: Option<usize>,
    /// The derivative's value (SI, per rad).
    pub coefficient: f64,
    /// `|coefficient * G_state(i omega)|` (or `|coefficient|` for the elevator term) on the grid.
    pub amplitude: Vec<f64>,
}

impl TermResponse {
    /// True for the elevator term (flat amplitude: no fall, no omega_high).
    pub fn is_control(&self) -> bool {
        self.state.is_none()
    }
}

/// Frequency responses of a linear model per unit elevator on a frequency grid.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct FrequencyResponses {
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// `G(i omega)` per grid point, state order `[V, alpha, q, theta]` (units per rad).
    #[cfg_attr(
        feature = "serde",
        serde(serialize_with = "crate::complex::serialize_states")
    )]
    pub states: Vec<[Complex64; NX]>,
    /// Every non-zero term of the X, Z and M equations, in equation order X, Z, M and state
    /// order V, alpha, q, theta, then the elevator term.
    pub terms: Vec<TermResponse>,
}

impl FrequencyResponses {
    /// `|G_state(i omega)|` on the grid (e.g. `state = 2` for `q/de`).
    pub fn state_amplitude(&self, state: usize) -> Vec<f64> {
        self.states.iter().map(|g| g[state].norm()).collect()
    }

    /// The left side of `eq` per unit elevator, `|i omega G_row|` (`qdot/de` for M), which
    /// equals the amplitude of the complex sum of the equation's terms.
    pub fn lhs_amplitude(&self, eq: Equation) -> Vec<f64> {
        let state = eq.row();
        self.omega_rad_s
            .iter()
            .zip(&self.states)
            .map(|(&w, g)| (Complex64::new(0.0, w) * g[state]).norm())
            .collect()
    }

    /// The terms of one equation.
    pub fn terms_of(&self, eq: Equation) -> impl Iterator<Item = &TermResponse> {
        self.terms.iter().filter(move |t| t.equation == eq)
    }

    /// A term by name (`M_alpha`).
    pub fn term(&self, name: &str) -> Option<&TermResponse> {
        self.terms.iter().find(|t| t.name == name)
    }
}

/// Solves `(i omega I - A) g = b` for one frequency (complex Gaussian elimination with
/// partial pivoting).
pub fn state_response(
    a: &[[f64; NX]; NX],
    b: &[f64; NX],
    omega_rad_s: f64,
) -> Result<[Complex64; NX], SpectralError> {
    let mut m = [[Complex64::ZERO; NX + 1]; NX];
    for i in 0..NX {
        for j in 0..NX {
            m[i][j] = real(-a[i][j]);
        }
        m[i][i] += Complex64::new(0.0, omega_rad_s);
        m[i][NX] = real(b[i]);
    }
    let scale = a
        .iter()
        .flatten()
        .fold(omega_rad_s.abs(), |s, v| s.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for col in 0..NX {
        let p = (col..NX)
            .max_by(|&x, &y| m[x][col].norm().total_cmp(&m[y][col].norm()))
            .unwrap_or(col);
        let pivot = m[p][col].norm();
        if pivot.is_nan() || pivot <= 1e-13 * scale {
            return Err(SpectralError::Singular { omega_rad_s });
        }
        m.swap(col, p);
        for row in col + 1..NX {
            let f = div(m[row][col], m[col][col]);
            for k in col..=NX {
                m[row][k] -= f * m[col][k];
            }
        }
    }
    let mut g = [Complex64::ZERO; NX];
    for i in (0..NX).rev() {
        let mut s = m[i][NX];
        for k in i + 1..NX {
            s -= m[i][k] * g[k];
        }
        g[i] = div(s, m[i][i]);
    }
    if g.iter().all(|z| z.is_finite()) {
        Ok(g)
    } else {
        Err(SpectralError::Singular { omega_rad_s })
    }
}

/// The coefficient of state `j` in equation `eq`, as a derivative (the kinematic 1 of the Z
/// equation's q column removed).
fn derivative(lin: &LinearModel, eq: Equation, j: usize) -> f64 {
    let v = lin.a[eq.row()][j];
    if eq == Equation::Z && j == 2 {
        v - 1.0
    } else {
        v
    }
}

/// State and term responses of `lin` per unit elevator at `omegas_rad_s` (each finite and
/// positive).
pub fn term_responses(
    lin: &LinearModel,
    omegas_rad_s: &[f64],
) -> Result<FrequencyResponses, SpectralError> {
    if let Some(&w) = omegas_rad_s.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(SpectralError::InvalidParameter {
            key: "omega_rad_s",
            value: w,
            reason: "response frequencies must be finite and positive",
        });
    }
    let states = omegas_rad_s
        .iter()
        .map(|&w| state_response(&lin.a, &lin.b, w))
        .collect::<Result<Vec<_>, _>>()?;
    let mut terms = Vec::new();
    for eq in Equation::ALL {
        for j in 0..NX {
            let c = derivative(lin, eq, j);
            if c == 0.0 {
                continue;
            }
            terms.push(TermResponse {
                name: format!("{}_{}", eq.name(), STATE_NAMES[j]),
                equation: eq,
                state: Some(j),
                coefficient: c,
                amplitude: states.iter().map(|g| g[j].norm() * c.abs()).collect(),
            });
        }
        let c = lin.b[eq.row()];
        if c != 0.0 {
            terms.push(TermResponse {
                name: format!("{}_de", eq.name()),
                equation: eq,
                state: None,
                coefficient: c,
                amplitude: vec![c.abs(); omegas_rad_s.len()],
            });
        }
    }
    Ok(FrequencyResponses {
        omega_rad_s: omegas_rad_s.to_vec(),
        states,
        terms,
    })
}

/// How the fall of an amplitude curve is measured in eq. 10.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum FallScale {
    /// In decibels, `20 log10 |T|`, as on a Bode diagram (the default).
    #[default]
    Decibel,
    /// In the amplitude itself.
    Linear,
}

/// Where the fall of eq. 10 is measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum FallReference {
    /// From the curve's maximum over the range (the default): `|A2|` is the fall from the
    /// maximum to the lowest point above it.
    #[default]
    Peak,
    /// From the value at the low end of the range (0.1 rad/s): `|A2|` is the fall from there
    /// to the lowest point of the range.
    LowEnd,
}

/// Eq. 10 applied to one amplitude curve.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Fall {
    /// Frequency the fall is measured from (the curve's maximum on the grid, or the low end
    /// of the range for [`FallReference::LowEnd`]), rad/s.
    pub peak_rad_s: f64,
    /// `|A2|`: the largest fall from the maximum to the lowest point above it (dB or amplitude
    /// units, per [`FallScale`]).
    pub max_fall: f64,
    /// The first frequency above the peak where the fall reaches `k |A2|` (log-linear
    /// interpolation between grid points), rad/s; `None` for a flat curve.
    pub omega_high_rad_s: Option<f64>,
}

/// Eq. 10 on one curve: with `L` the level (dB or amplitude), `p` the grid maximum of `L`,
/// `|A2| = L(p) - min_{omega >= omega_p} L`, and `omega_high` the first frequency above `p`
/// where `L(p) - L(omega) = k |A2|`. A curve whose `|A2|` is below 1e-9 of its level (a
/// flat term, e.g. `M_de`) has no `omega_high`.
pub fn fall_of(
    omega_rad_s: &[f64],
    amplitude: &[f64],
    k: f64,
    scale: FallScale,
) -> Result<Fall, SpectralError> {
    fall_from(omega_rad_s, amplitude, k, scale, FallReference::Peak)
}

/// [`fall_of`] with a choice of reference: with [`FallReference::LowEnd`] the level at the
/// first grid point replaces the maximum (and `p` is the first point).
pub fn fall_from(
    omega_rad_s: &[f64],
    amplitude: &[f64],
    k: f64,
    scale: FallScale,
    reference: FallReference,
) -> Result<Fall, SpectralError> {
    if !(k.is_finite() && k > 0.0 && k < 1.0) {
        return Err(SpectralError::InvalidParameter {
            key: "k",
            value: k,
            reason: "the fall fraction of eq. 10 must lie in (0, 1)",
        });
    }
    if omega_rad_s.len() != amplitude.len() {
        return Err(SpectralError::LengthMismatch {
            a: "omega_rad_s",
            len_a: omega_rad_s.len(),
            b: "amplitude",
            len_b: amplitude.len(),
        });
    }
    if omega_rad_s.len() < 2 {
        return Err(SpectralError::TooShort {
            name: "omega_rad_s",
            len: omega_rad_s.len(),
            min: 2,
        });
    }
    let level: Vec<f64> = amplitude
        .iter()
        .map(|&a| match scale {
            FallScale::Decibel => 20.0 * a.max(1e-300).log10(),
            FallScale::Linear => a,
        })
        .collect();
    if let Some(index) = level.iter().position(|v| !v.is_finite()) {
        return Err(SpectralError::NonFinite {
            name: "amplitude",
            index,
        });
    }
    let p = match reference {
        FallReference::Peak => (0..level.len())
            .max_by(|&x, &y| level[x].total_cmp(&level[y]).then(y.cmp(&x)))
            .unwrap_or(0),
        FallReference::LowEnd => 0,
    };
    let top = level[p];
    let low = level[p..].iter().copied().fold(f64::INFINITY, f64::min);
    let max_fall = top - low;
    let flat = match scale {
        FallScale::Decibel => max_fall < 1e-9,
        FallScale::Linear => max_fall <= 1e-9 * top.abs(),
    };
    if flat {
        return Ok(Fall {
            peak_rad_s: omega_rad_s[p],
            max_fall: 0.0,
            omega_high_rad_s: None,
        });
    }
    let threshold = top - k * max_fall;
    let mut omega_high = None;
    for i in p + 1..level.len() {
        if level[i] <= threshold {
            let (l0, l1) = (level[i - 1], level[i]);
            let f = if l0 > l1 {
                (l0 - threshold) / (l0 - l1)
            } else {
                1.0
            };
            let (w0, w1) = (omega_rad_s[i - 1].ln(), omega_rad_s[i].ln());
            omega_high = Some((w0 + f.clamp(0.0, 1.0) * (w1 - w0)).exp());
            break;
        }
    }
    Ok(Fall {
        peak_rad_s: omega_rad_s[p],
        max_fall,
        omega_high_rad_s: omega_high,
    })
}
