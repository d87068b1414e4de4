//! The steady-state Kalman filter of the filter-error method: the discrete model of one
//! Runge-Kutta step, the discrete algebraic Riccati equation by its recursion, and the
//! innovations of every record.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::super::problem::Problem;
use super::super::InputInterpolation;

/// Largest number of Riccati recursions before giving up.
const RICCATI_MAX_ITERATIONS: usize = 50_000;
/// Convergence of the Riccati recursion: largest change relative to the largest entry.
const RICCATI_TOLERANCE: f64 = 1e-13;

/// The discrete model `x_(k+1) = Phi x_k + G0 u_k + G1 u_(k+1)` of one RK4 step of the
/// output-error engine (exact for its discrete simulation), all row-major.
pub(super) struct Discrete {
    pub(super) phi: Vec<f64>,
    pub(super) g0: Vec<f64>,
    pub(super) g1: Vec<f64>,
}

/// One RK4 step of `xdot = A x + B u` with the stage inputs of [`InputInterpolation`].
#[allow(clippy::too_many_arguments)]
fn rk4(
    a: &[f64],
    b: &[f64],
    nx: usize,
    nu: usize,
    h: f64,
    interp: InputInterpolation,
    x: &[f64],
    u0: &[f64],
    u1: &[f64],
) -> Vec<f64> {
    let mut um: Vec<f64> = u0.iter().zip(u1).map(|(p, q)| 0.5 * (p + q)).collect();
    let (us, ue) = match interp {
        InputInterpolation::Linear => (u0.to_vec(), u1.to_vec()),
        InputInterpolation::StepAverage => (um.clone(), um.clone()),
        InputInterpolation::Hold => {
            um = u0.to_vec();
            (u0.to_vec(), u0.to_vec())
        }
    };
    let f = |x: &[f64], u: &[f64]| -> Vec<f64> {
        (0..nx)
            .map(|i| {
                let mut v = 0.0;
                for j in 0..nx {
                    v += a[i * nx + j] * x[j];
                }
                for c in 0..nu {
                    v += b[i * nu + c] * u[c];
                }
                v
            })
            .collect()
    };
    let add = |x: &[f64], k: &[f64], c: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(p, q)| p + c * q).collect()
    };
    let k1 = f(x, &us);
    let k2 = f(&add(x, &k1, 0.5 * h), &um);
    let k3 = f(&add(x, &k2, 0.5 * h), &um);
    let k4 = f(&add(x, &k3, h), &ue);
    (0..nx)
        .map(|r| x[r] + h / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]))
        .collect()
}

/// The discrete model of one RK4 step of length `h` at `theta` (the step applied to unit
/// vectors: it is linear in the state and the two inputs).
pub(super) fn discretise(
    prob: &Problem,
    theta: &[f64],
    h: f64,
    interp: InputInterpolation,
) -> Discrete {
    let (nx, nu) = (prob.model.nx, prob.model.nu);
    let mut a = vec![0.0; nx * nx];
    let mut b = vec![0.0; nx * nu];
    prob.model.matrices(theta, &mut a, &mut b);
    let zx = vec![0.0; nx];
    let zu = vec![0.0; nu];
    let mut phi = vec![0.0; nx * nx];
    let mut g0 = vec![0.0; nx * nu];
    let mut g1 = vec![0.0; nx * nu];
    for j in 0..nx {
        let mut e = zx.clone();
        e[j] = 1.0;
        let c = rk4(&a, &b, nx, nu, h, interp, &e, &zu, &zu);
        for i in 0..nx {
            phi[i * nx + j] = c[i];
        }
    }
    for j in 0..nu {
        let mut e = zu.clone();
        e[j] = 1.0;
        let c0 = rk4(&a, &b, nx, nu, h, interp, &zx, &e, &zu);
        let c1 = rk4(&a, &b, nx, nu, h, interp, &zx, &zu, &e);
        for i in 0..nx {
            g0[i * nu + j] = c0[i];
            g1[i * nu + j] = c1[i];
        }
    }
    Discrete { phi, g0, g1 }
}

/// `a b` for square row-major `n x n` matrices.
fn mul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik != 0.0 {
                for j in 0..n {
                    c[i * n + j] += aik * b[k * n + j];
                }
            }
        }
    }
    c
}

fn transpose(a: &[f64], n: usize) -> Vec<f64> {
    let mut t = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            t[j * n + i] = a[i * n + j];
        }
    }
    t
}

/// The steady-state predicted covariance `P` (a priori) and gain `K = P C' B^-1` of
/// `x_(k+1) = Phi x_k + .. + F w_k`, `y_k = x_k + v_k` (`C = I`), `Q = diag(f^2)`, with the
/// innovation covariance `B = C P C' + R` held at the diagonal `b` (FVSysID's form, `R`
/// follows as `B - C P C'`): the recursion `P <- Phi (P - P B^-1 P) Phi' + Q` from `P = Q`
/// until the largest change is below `1e-13` of the largest entry. Errors: no convergence,
/// or a covariance that grows beyond `1e6 B` (the process noise too large for `B`).
pub(super) fn riccati(phi: &[f64], f: &[f64], b: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
    let n = f.len();
    let phit = transpose(phi, n);
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * n + i] = f[i] * f[i];
    }
    let gain = |p: &[f64]| -> Vec<f64> {
        let mut k = p.to_vec();
        for i in 0..n {
            for j in 0..n {
                k[i * n + j] /= b[j];
            }
        }
        k
    };
    let mut p = q.clone();
    for _ in 0..RICCATI_MAX_ITERATIONS {
        let k = gain(&p);
        let kp = mul(&k, &p, n);
        let pc: Vec<f64> = p.iter().zip(&kp).map(|(a, b)| a - b).collect();
        let mut pn = mul(&mul(phi, &pc, n), &phit, n);
        for (v, qv) in pn.iter_mut().zip(&q) {
            *v += qv;
        }
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (pn[i * n + j] + pn[j * n + i]);
                pn[i * n + j] = m;
                pn[j * n + i] = m;
            }
        }
        if !pn.iter().all(|v| v.is_finite()) || (0..n).any(|i| !(pn[i * n + i].abs() <= 1e6 * b[i]))
        {
            return Err(format!(
                "the Riccati equation has no solution: the recursion diverged (process noise F {f:?} too large for the innovation covariance B {b:?})"
            ));
        }
        let scale = pn.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let change = pn
            .iter()
            .zip(&p)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        p = pn;
        if change <= RICCATI_TOLERANCE * scale {
            let k = gain(&p);
            return Ok((p, k));
        }
    }
    Err(format!(
        "the Riccati recursion did not converge in {RICCATI_MAX_ITERATIONS} steps (process noise F {f:?}, innovation covariance B {b:?})"
    ))
}

/// The filter at one parameter vector.
pub(super) struct Run {
    /// Innovations `y_k - x_k|k-1`, every record from its second sample, stacked (N x nx).
    pub(super) e: Vec<f64>,
    /// Steady-state predicted covariance (row-major nx x nx).
    pub(super) p: Vec<f64>,
    /// Kalman gain (row-major nx x nx).
    pub(super) k: Vec<f64>,
}

/// The steady-state Kalman filter over every record at model parameters `theta`, process
/// noise `f` and innovation covariance `b` (diagonal); each record starts at its first measured
/// sample. Errors: the Riccati equation, or innovations that are not finite.
pub(super) fn run(
    prob: &Problem,
    theta: &[f64],
    f: &[f64],
    b: &[f64],
    interp: InputInterpolation,
) -> Result<Run, String> {
    let (nx, nu) = (prob.model.nx, prob.model.nu);
    let dt = prob.records[0].dt;
    let d = discretise(prob, theta, dt, interp);
    let (p, k) = riccati(&d.phi, f, b)?;
    let mut e = Vec::with_capacity(prob.records.iter().map(|r| (r.n - 1) * nx).sum());
    let mut xc = vec![0.0; nx];
    let mut xp = vec![0.0; nx];
    let mut inn = vec![0.0; nx];
    for rec in &prob.records {
        xc.copy_from_slice(&rec.y[..nx]);
        for i in 1..rec.n {
            let u0 = &rec.u[(i - 1) * nu..i * nu];
            let u1 = &rec.u[i * nu..(i + 1) * nu];
            for row in 0..nx {
                let mut v = 0.0;
                for j in 0..nx {
                    v += d.phi[row * nx + j] * xc[j];
                }
                for c in 0..nu {
                    v += d.g0[row * nu + c] * u0[c] + d.g1[row * nu + c] * u1[c];
                }
                xp[row] = v;
            }
            for row in 0..nx {
                inn[row] = rec.y[i * nx + row] - xp[row];
            }
            for row in 0..nx {
                let mut v = xp[row];
                for j in 0..nx {
                    v += k[row * nx + j] * inn[j];
                }
                xc[row] = v;
            }
            e.extend_from_slice(&inn);
        }
    }
    if !e.iter().all(|v| v.is_finite()) {
        return Err("the Kalman filter diverged (non-finite innovations)".into());
    }
    Ok(Run { e, p, k })
}
