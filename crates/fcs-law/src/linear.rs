//! The closed loop of a linear airframe model: state matrix, modes, frequency response.
//!
//! States `[dV, dalpha, q, dtheta, I, de]` (I the C* integrator, de the actuator position
//! deviation, a first-order lag without limits). Input: the loaded excitation.

use crate::law::ControlLaw;
use aero_model::{LinearModel, Mode, Output};
use faer::Mat;

/// Number of closed-loop states.
pub const NCL: usize = 6;

/// The linear closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopLinear {
    /// State matrix.
    pub a: [[f64; NCL]; NCL],
    /// Input vector of the loaded excitation.
    pub b: [f64; NCL],
}

impl ClosedLoopLinear {
    /// Closes `law` around `model` with an actuator of time constant `tau_s`.
    pub fn new(model: &LinearModel, law: &ControlLaw, tau_s: f64) -> Self {
        let mut a = [[0.0; NCL]; NCL];
        for i in 0..4 {
            for j in 0..4 {
                a[i][j] = model.a[i][j];
            }
            a[i][5] = model.b[i];
        }
        // Feedback gains on the measured deviations: alpha, q, nz (nz = C_nz x + D_nz de).
        let (ka, kq, knz, ki, kq1) = match law {
            ControlLaw::OpenLoop => (0.0, 0.0, 0.0, 0.0, 0.0),
            ControlLaw::Simple(g) => (g.k_alpha, g.k_q, 0.0, 0.0, 0.0),
            ControlLaw::Fbw(g) => (g.k_alpha, g.k_q, g.k_nz, g.k_nz1, g.k_q1),
        };
        let cnz = model.c[Output::Nz.index()];
        let dnz = model.d[Output::Nz.index()];
        // integrator: Idot = nz + kq1 q
        a[4][..4].copy_from_slice(&cnz);
        a[4][2] += kq1;
        a[4][5] = dnz;
        // actuator: de_dot = (cmd - de) / tau, cmd = ka alpha + kq q + knz nz + ki I + loaded
        let inv = 1.0 / tau_s;
        for j in 0..4 {
            a[5][j] = inv * knz * cnz[j];
        }
        a[5][1] += inv * ka;
        a[5][2] += inv * kq;
        a[5][4] = inv * ki;
        a[5][5] = inv * (knz * dnz - 1.0);
        let mut b = [0.0; NCL];
        b[5] = inv;
        ClosedLoopLinear { a, b }
    }

    /// Eigenvalues as `(re, im)`, sorted by modulus (descending).
    pub fn eigenvalues(&self) -> Vec<(f64, f64)> {
        let m = Mat::<f64>::from_fn(NCL, NCL, |i, j| self.a[i][j]);
        let mut ev: Vec<(f64, f64)> = m
            .eigenvalues()
            .map(|v| v.iter().map(|z| (z.re, z.im)).collect())
            .unwrap_or_default();
        ev.sort_by(|x, y| {
            y.0.hypot(y.1)
                .total_cmp(&x.0.hypot(x.1))
                .then(y.1.total_cmp(&x.1))
        });
        ev
    }

    /// The closed-loop short period: the oscillatory pair of highest frequency below 10 rad/s.
    pub fn short_period(&self) -> Option<Mode> {
        let ev = self.eigenvalues();
        ev.iter()
            .filter(|z| z.1 > 1e-9 && z.0.hypot(z.1) < 10.0)
            .max_by(|x, y| x.0.hypot(x.1).total_cmp(&y.0.hypot(y.1)))
            .map(|&(re, im)| {
                let w = re.hypot(im);
                Mode {
                    omega_rad_s: w,
                    damping: -re / w,
                    oscillatory: true,
                    regular: true,
                    eigenvalues: [(re, im), (re, -im)],
                }
            })
    }
}
