//! Simulation of the model and, alongside, of its forward sensitivities by 4th-order
//! Runge-Kutta (Jategaonkar 2015, sec. 3.6 and 4.6): `x_(k+1) = x_k + h/6 (k1 + 2 k2 + 2 k3 +
//! k4)`, `k_i = A x + B u` at the stages, the input `u_k` at the start of a step, the step
//! average `(u_k + u_(k+1)) / 2` at mid-step and `u_(k+1)` at the end
//! ([`InputInterpolation::Linear`], FVSysID's convention), the average over all four stages
//! ([`InputInterpolation::StepAverage`]) or `u_k` over the whole step
//! ([`InputInterpolation::Hold`], a zero-order hold). The sensitivities `S = dx/dtheta` obey
//! `dS/dt = A S + df/dtheta` and go through the same stages, which makes them the exact
//! derivative of the discrete simulation.

use super::problem::{Model, Record, Source};
use super::InputInterpolation;

/// Derivative of the augmented state at one Runge-Kutta stage: `dx = A x + B u`, and when
/// `np > 0` the sensitivities `dS_j = A S_j + e_row(j) src_j` (`S` is `nx x np` row-major by
/// state; initial-state parameters have no forcing).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn deriv(
    model: &Model,
    a: &[f64],
    b: &[f64],
    x: &[f64],
    s: &[f64],
    u: &[f64],
    np: usize,
    dx: &mut [f64],
    ds: &mut [f64],
) {
    let (nx, nu) = (model.nx, model.nu);
    for i in 0..nx {
        let arow = &a[i * nx..(i + 1) * nx];
        let brow = &b[i * nu..(i + 1) * nu];
        let mut v = 0.0;
        for j in 0..nx {
            v += arow[j] * x[j];
        }
        for c in 0..nu {
            v += brow[c] * u[c];
        }
        dx[i] = v;
    }
    if np == 0 {
        return;
    }
    for i in 0..nx {
        let arow = &a[i * nx..(i + 1) * nx];
        let out = &mut ds[i * np..(i + 1) * np];
        out.iter_mut().for_each(|v| *v = 0.0);
        for (j, aij) in arow.iter().enumerate() {
            if *aij != 0.0 {
                let sj = &s[j * np..(j + 1) * np];
                for p in 0..np {
                    out[p] += aij * sj[p];
                }
            }
        }
    }
    for (p, t) in model.terms.iter().enumerate() {
        ds[t.row * np + p] += match t.source {
            Source::State(c) => x[c],
            Source::Input(c) => u[c],
        };
    }
}

/// Reusable buffers of [`integrate`].
pub(super) struct Work {
    pub(super) a: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) kx: [Vec<f64>; 4],
    pub(super) ks: [Vec<f64>; 4],
    pub(super) xt: Vec<f64>,
    pub(super) st: Vec<f64>,
    pub(super) us: [Vec<f64>; 3],
}

impl Work {
    pub(super) fn new(model: &Model, np: usize) -> Self {
        let (nx, nu) = (model.nx, model.nu);
        let v = |k: usize| vec![0.0; k];
        Work {
            a: v(nx * nx),
            b: v(nx * nu),
            kx: [v(nx), v(nx), v(nx), v(nx)],
            ks: [v(nx * np), v(nx * np), v(nx * np), v(nx * np)],
            xt: v(nx),
            st: v(nx * np),
            us: [v(nu), v(nu), v(nu)],
        }
    }
}

/// Simulates `rec` from `x0` with the matrices in `work.a`, `work.b` (RK4); writes the states
/// (n x nx row-major) to `xs` and, when `np > 0`, the sensitivities (n x nx x np) to `ss`;
/// `x0_params`: the last `nx` of the `np` parameters are the initial state.
#[allow(clippy::too_many_arguments)]
pub(super) fn integrate(
    model: &Model,
    rec: &Record,
    x0: &[f64],
    interp: InputInterpolation,
    np: usize,
    x0_params: bool,
    work: &mut Work,
    xs: &mut [f64],
    ss: &mut [f64],
) {
    let (nx, nu, n, h) = (model.nx, model.nu, rec.n, rec.dt);
    let dim = nx * np;
    xs[..nx].copy_from_slice(x0);
    if np > 0 {
        ss[..dim].iter_mut().for_each(|v| *v = 0.0);
        if x0_params {
            let pm = np - nx;
            for r in 0..nx {
                ss[r * np + pm + r] = 1.0;
            }
        }
    }
    let Work {
        a,
        b,
        kx,
        ks,
        xt,
        st,
        us,
    } = work;
    for i in 0..n - 1 {
        let u0 = &rec.u[i * nu..(i + 1) * nu];
        let u1 = &rec.u[(i + 1) * nu..(i + 2) * nu];
        for c in 0..nu {
            let um = 0.5 * (u0[c] + u1[c]);
            us[1][c] = um;
            match interp {
                InputInterpolation::StepAverage => {
                    us[0][c] = um;
                    us[2][c] = um;
                }
                InputInterpolation::Linear => {
                    us[0][c] = u0[c];
                    us[2][c] = u1[c];
                }
                InputInterpolation::Hold => {
                    us[0][c] = u0[c];
                    us[1][c] = u0[c];
                    us[2][c] = u0[c];
                }
            }
        }
        let (prev_x, next_x) = xs.split_at_mut((i + 1) * nx);
        let x = &prev_x[i * nx..];
        let (prev_s, next_s) = if np > 0 {
            let (p, q) = ss.split_at_mut((i + 1) * dim);
            (&p[i * dim..], q)
        } else {
            (&[][..], &mut [][..])
        };
        // Stage 1.
        {
            let (k, kk) = (&mut kx[0], &mut ks[0]);
            deriv(model, a, b, x, prev_s, &us[0], np, k, kk);
        }
        for (stage, (c, ui)) in [(0.5 * h, 1usize), (0.5 * h, 1), (h, 2)].iter().enumerate() {
            for r in 0..nx {
                xt[r] = x[r] + c * kx[stage][r];
            }
            for r in 0..dim {
                st[r] = prev_s[r] + c * ks[stage][r];
            }
            let (lo, hi) = kx.split_at_mut(stage + 1);
            let (los, his) = ks.split_at_mut(stage + 1);
            let _ = (lo, los);
            deriv(model, a, b, xt, st, &us[*ui], np, &mut hi[0], &mut his[0]);
        }
        for r in 0..nx {
            next_x[r] = x[r] + h / 6.0 * (kx[0][r] + 2.0 * kx[1][r] + 2.0 * kx[2][r] + kx[3][r]);
        }
        for r in 0..dim {
            next_s[r] =
                prev_s[r] + h / 6.0 * (ks[0][r] + 2.0 * ks[1][r] + 2.0 * ks[2][r] + ks[3][r]);
        }
    }
}
