//! The paper's linear model (eqs. 1-5): `x = [dV, dalpha, q, dtheta]`, `u = [d_elevator]`.
//!
//! The derivatives are the entries of `A` and `B` (row V: `X_V X_alpha X_q X_theta | X_de`,
//! row alpha: `Z_V Z_alpha 1+Z_q Z_theta | Z_de`, row q: `M_V M_alpha M_q M_theta | M_de`),
//! in SI units and radians; alphadot effects are folded in (eq. 9) because the
//! linearisation differentiates the explicit state derivative.

use crate::atmosphere::G0_MPS2;
use crate::dynamics::State;
use crate::error::AeroError;
use crate::matrix::{expm, Mat5};
use crate::trim::Trim;

/// Number of linear states.
pub const NX: usize = 4;
/// Number of linear outputs.
pub const NY: usize = 8;

/// The outputs of the linear model, in the order of the rows of `C`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Output {
    /// Airspeed, m/s.
    Airspeed = 0,
    /// Angle of attack, rad.
    Alpha = 1,
    /// Pitch rate, rad/s.
    Q = 2,
    /// Pitch attitude, rad.
    Theta = 3,
    /// Specific force along the flight path, m/s^2.
    Axk = 4,
    /// Body-z specific force, m/s^2.
    Az = 5,
    /// Body-x specific force, m/s^2.
    Ax = 6,
    /// Load factor, g.
    Nz = 7,
}

impl Output {
    /// All outputs in row order.
    pub const ALL: [Output; NY] = [
        Output::Airspeed,
        Output::Alpha,
        Output::Q,
        Output::Theta,
        Output::Axk,
        Output::Az,
        Output::Ax,
        Output::Nz,
    ];
    /// Row index in `C`.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Named entries of `A` and `B`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(missing_docs)]
pub struct Derivatives {
    pub x_v: f64,
    pub x_alpha: f64,
    pub x_q: f64,
    pub x_theta: f64,
    pub x_de: f64,
    pub z_v: f64,
    pub z_alpha: f64,
    /// `A[1][2] - 1`.
    pub z_q: f64,
    pub z_theta: f64,
    pub z_de: f64,
    pub m_v: f64,
    pub m_alpha: f64,
    pub m_q: f64,
    pub m_theta: f64,
    pub m_de: f64,
}

impl Derivatives {
    /// `(name, value)` pairs with the names the reports use (`X_V`, ..., `M_de`).
    pub fn named(&self) -> [(&'static str, f64); 15] {
        [
            ("X_V", self.x_v),
            ("X_alpha", self.x_alpha),
            ("X_q", self.x_q),
            ("X_theta", self.x_theta),
            ("X_de", self.x_de),
            ("Z_V", self.z_v),
            ("Z_alpha", self.z_alpha),
            ("Z_q", self.z_q),
            ("Z_theta", self.z_theta),
            ("Z_de", self.z_de),
            ("M_V", self.m_v),
            ("M_alpha", self.m_alpha),
            ("M_q", self.m_q),
            ("M_theta", self.m_theta),
            ("M_de", self.m_de),
        ]
    }
    /// Looks a derivative up by its report name.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.named()
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }
}

/// A continuous-time linear longitudinal model around a reference condition.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// State matrix.
    pub a: [[f64; NX]; NX],
    /// Input matrix (elevator, per rad).
    pub b: [f64; NX],
    /// Output matrix, rows in [`Output`] order.
    pub c: [[f64; NX]; NY],
    /// Feed-through, rows in [`Output`] order.
    pub d: [f64; NY],
    /// Output values at the reference condition (absolute output = reference + C x + D u).
    pub y_ref: [f64; NY],
    /// Reference airspeed V0, m/s.
    pub airspeed_ref_mps: f64,
}

impl LinearModel {
    /// The derivatives as named entries of `A` and `B`.
    pub fn derivatives(&self) -> Derivatives {
        let a = &self.a;
        let b = &self.b;
        Derivatives {
            x_v: a[0][0],
            x_alpha: a[0][1],
            x_q: a[0][2],
            x_theta: a[0][3],
            x_de: b[0],
            z_v: a[1][0],
            z_alpha: a[1][1],
            z_q: a[1][2] - 1.0,
            z_theta: a[1][3],
            z_de: b[1],
            m_v: a[2][0],
            m_alpha: a[2][1],
            m_q: a[2][2],
            m_theta: a[2][3],
            m_de: b[2],
        }
    }

    /// Builds `A` and `B` from named derivatives (the kinematic row `thetadot = q` is added).
    /// `C`, `D` get the state outputs (V, alpha, q, theta) only; the acceleration rows are zero
    /// unless set by the caller.
    pub fn from_derivatives(d: &Derivatives, airspeed_ref_mps: f64) -> Self {
        let a = [
            [d.x_v, d.x_alpha, d.x_q, d.x_theta],
            [d.z_v, d.z_alpha, 1.0 + d.z_q, d.z_theta],
            [d.m_v, d.m_alpha, d.m_q, d.m_theta],
            [0.0, 0.0, 1.0, 0.0],
        ];
        let mut c = [[0.0; NX]; NY];
        for (i, row) in c.iter_mut().enumerate().take(NX) {
            row[i] = 1.0;
        }
        let mut y_ref = [0.0; NY];
        y_ref[Output::Airspeed.index()] = airspeed_ref_mps;
        LinearModel {
            a,
            b: [d.x_de, d.z_de, d.m_de, 0.0],
            c,
            d: [0.0; NY],
            y_ref,
            airspeed_ref_mps,
        }
    }

    /// Exact zero-order-hold discretisation at step `dt_s` (matrix exponential).
    pub fn discretise(&self, dt_s: f64) -> DiscreteModel {
        let mut m: Mat5 = [[0.0; 5]; 5];
        for i in 0..NX {
            for j in 0..NX {
                m[i][j] = self.a[i][j] * dt_s;
            }
            m[i][NX] = self.b[i] * dt_s;
        }
        let e = expm(&m);
        let mut phi = [[0.0; NX]; NX];
        let mut gamma = [0.0; NX];
        for i in 0..NX {
            phi[i].copy_from_slice(&e[i][..NX]);
            gamma[i] = e[i][NX];
        }
        DiscreteModel { phi, gamma }
    }

    /// Outputs (deviations from `y_ref`) for state `x` and input `u`.
    #[inline]
    pub fn output(&self, x: &[f64; NX], u: f64) -> [f64; NY] {
        let mut y = [0.0; NY];
        for (i, yi) in y.iter_mut().enumerate() {
            let c = &self.c[i];
            *yi = c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + c[3] * x[3] + self.d[i] * u;
        }
        y
    }

    /// Simulates the response to the elevator deviations `du_rad` (one per sample, held over
    /// each step) from initial state deviation `x0`, by the exact discretisation.
    /// Returns the state deviations and output deviations at each sample.
    pub fn simulate(&self, dt_s: f64, x0: [f64; NX], du_rad: &[f64]) -> LinearResponse {
        let dm = self.discretise(dt_s);
        let mut states = Vec::with_capacity(du_rad.len());
        let mut outputs = Vec::with_capacity(du_rad.len());
        let mut x = x0;
        for &u in du_rad {
            states.push(x);
            outputs.push(self.output(&x, u));
            x = dm.step(&x, u);
        }
        LinearResponse { states, outputs }
    }
}

/// A discrete-time model `x[k+1] = phi x[k] + gamma u[k]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteModel {
    /// State transition matrix.
    pub phi: [[f64; NX]; NX],
    /// Input vector.
    pub gamma: [f64; NX],
}

impl DiscreteModel {
    /// One step.
    #[inline]
    pub fn step(&self, x: &[f64; NX], u: f64) -> [f64; NX] {
        let mut o = [0.0; NX];
        for (i, oi) in o.iter_mut().enumerate() {
            let p = &self.phi[i];
            *oi = p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[3] * x[3] + self.gamma[i] * u;
        }
        o
    }
}

/// `L` discrete models stepped side by side with one input: entry `(i, j)` of lane `l`'s
/// transition matrix is `phi[i][j][l]`, the state `x[i][l]`. [`DiscreteLanes::step`] does the
/// operations of [`DiscreteModel::step`] lane by lane, so each lane is bit for bit its model
/// stepped alone; a step of one model is a chain of dependent additions, and the lanes' chains
/// run in the same time (the CCAR-60 validation of a campaign's models, issue 19).
///
/// ```
/// use aero_model::{linearise, research_trim, DiscreteLanes};
/// let l = linearise(&research_trim()?)?;
/// let mut other = l.clone();
/// other.a[0][0] *= 2.0;
/// let (a, b) = (l.discretise(0.01), other.discretise(0.01));
/// let lanes = DiscreteLanes::new([&a, &b]);
/// let x0 = [0.1, 0.01, 0.0, 0.02];
/// let x = lanes.step(&x0.map(|v| [v; 2]), 0.003);
/// assert_eq!(x.map(|v| v[0]), a.step(&x0, 0.003));
/// assert_eq!(x.map(|v| v[1]), b.step(&x0, 0.003));
/// # Ok::<(), aero_model::AeroError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteLanes<const L: usize> {
    /// Transition matrices, `phi[i][j][l]`.
    pub phi: [[[f64; L]; NX]; NX],
    /// Input vectors, `gamma[i][l]`.
    pub gamma: [[f64; L]; NX],
}

impl<const L: usize> DiscreteLanes<L> {
    /// The lanes of `models`, in order.
    pub fn new(models: [&DiscreteModel; L]) -> Self {
        DiscreteLanes {
            phi: std::array::from_fn(|i| {
                std::array::from_fn(|j| std::array::from_fn(|l| models[l].phi[i][j]))
            }),
            gamma: std::array::from_fn(|i| std::array::from_fn(|l| models[l].gamma[i])),
        }
    }

    /// One step of every lane with the input `u`: [`DiscreteModel::step`], lane by lane.
    #[inline]
    pub fn step(&self, x: &[[f64; L]; NX], u: f64) -> [[f64; L]; NX] {
        let mut o = [[0.0; L]; NX];
        for (i, oi) in o.iter_mut().enumerate() {
            let p = &self.phi[i];
            for l in 0..L {
                oi[l] = p[0][l] * x[0][l]
                    + p[1][l] * x[1][l]
                    + p[2][l] * x[2][l]
                    + p[3][l] * x[3][l]
                    + self.gamma[i][l] * u;
            }
        }
        o
    }
}

/// Time histories of a linear simulation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinearResponse {
    /// State deviations per sample.
    pub states: Vec<[f64; NX]>,
    /// Output deviations per sample, in [`Output`] order.
    pub outputs: Vec<[f64; NY]>,
}

impl LinearResponse {
    /// One output channel as a vector.
    pub fn channel(&self, out: Output) -> Vec<f64> {
        self.outputs.iter().map(|y| y[out.index()]).collect()
    }
}

fn outputs_of(trim: &Trim, x: &State, de: f64) -> ([f64; NX], [f64; NY]) {
    let e = trim.airframe.evaluate(x, de);
    let xd = [e.xdot[0], e.xdot[1], e.xdot[2], e.xdot[3]];
    let y = [
        x.airspeed_mps,
        x.alpha_rad,
        x.q_rad_s,
        x.theta_rad,
        e.axk_mps2,
        e.az_mps2,
        e.ax_mps2,
        -e.az_mps2 / G0_MPS2,
    ];
    (xd, y)
}

/// Linearises the nonlinear model at `trim` by central differences (altitude held).
///
/// ```
/// use aero_model::{linearise, research_trim};
///
/// let lin = linearise(&research_trim()?)?;
/// let d = lin.derivatives();
/// // statically stable in pitch, pitch damping, nose-down elevator effectiveness
/// assert!(d.m_alpha < 0.0 && d.m_q < 0.0 && d.m_de < 0.0);
/// // the kinematic 1 of alphadot = ... + (1 + Z_q) q
/// assert!((lin.a[1][2] - (1.0 + d.z_q)).abs() < 1e-12);
/// # Ok::<(), aero_model::AeroError>(())
/// ```
pub fn linearise(trim: &Trim) -> Result<LinearModel, AeroError> {
    let x0 = trim.state;
    let de0 = trim.elevator_rad;
    let steps = [1e-4 * x0.airspeed_mps.max(1.0), 1e-5, 1e-5, 1e-5];
    let mut a = [[0.0; NX]; NX];
    let mut c = [[0.0; NX]; NY];
    for j in 0..NX {
        let mut xp = x0.to_array();
        let mut xm = x0.to_array();
        xp[j] += steps[j];
        xm[j] -= steps[j];
        let (fp, yp) = outputs_of(trim, &State::from_array(xp), de0);
        let (fm, ym) = outputs_of(trim, &State::from_array(xm), de0);
        for i in 0..NX {
            a[i][j] = (fp[i] - fm[i]) / (2.0 * steps[j]);
        }
        for i in 0..NY {
            c[i][j] = (yp[i] - ym[i]) / (2.0 * steps[j]);
        }
    }
    let h = 1e-5;
    let (fp, yp) = outputs_of(trim, &x0, de0 + h);
    let (fm, ym) = outputs_of(trim, &x0, de0 - h);
    let mut b = [0.0; NX];
    for i in 0..NX {
        b[i] = (fp[i] - fm[i]) / (2.0 * h);
    }
    let mut d = [0.0; NY];
    for i in 0..NY {
        d[i] = (yp[i] - ym[i]) / (2.0 * h);
    }
    let (_, y_ref) = outputs_of(trim, &x0, de0);
    let all = a
        .iter()
        .flatten()
        .chain(b.iter())
        .chain(c.iter().flatten())
        .chain(d.iter());
    if all.into_iter().any(|v| !v.is_finite()) {
        return Err(AeroError::Modes(
            "linearisation produced non-finite entries".into(),
        ));
    }
    Ok(LinearModel {
        a,
        b,
        c,
        d,
        y_ref,
        airspeed_ref_mps: x0.airspeed_mps,
    })
}
