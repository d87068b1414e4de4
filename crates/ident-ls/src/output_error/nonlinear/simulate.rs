//! Simulation of the compiled model by 4th-order Runge-Kutta, the input linear between
//! samples: `u_k` at the start of a step, `(u_k + u_k+1) / 2` at both mid-step stages,
//! `u_k+1` at the end (the linear engine's [`super::super::InputInterpolation::Linear`]).
//! One slot vector `[states | inputs | auxiliaries | equations]` is filled at each stage:
//! states and inputs, then the auxiliaries in order, then each equation `sum theta_k
//! regressor_k`, then the state derivatives; the outputs at sample k use the same slots as the
//! first stage of the step from k.

use super::model::{Compiled, OutputSource, RecordData};

/// Reusable buffers of [`simulate`] (no allocation per sample).
pub(super) struct Work {
    slots: Vec<f64>,
    x: Vec<f64>,
    xt: Vec<f64>,
    um: Vec<f64>,
    k: [Vec<f64>; 4],
}

impl Work {
    pub(super) fn new(c: &Compiled) -> Self {
        let v = |n: usize| vec![0.0; n];
        Work {
            slots: v(c.nslots),
            x: v(c.nx),
            xt: v(c.nx),
            um: v(c.nu),
            k: [v(c.nx), v(c.nx), v(c.nx), v(c.nx)],
        }
    }
}

impl Compiled {
    /// Fills the auxiliary and equation slots from the state and input slots.
    fn algebraic(&self, theta: &[f64], slots: &mut [f64]) {
        let base = self.nx + self.nu;
        for (i, p) in self.auxiliaries.iter().enumerate() {
            slots[base + i] = p.eval_scalar(slots);
        }
        let base = base + self.auxiliaries.len();
        for (i, terms) in self.equations.iter().enumerate() {
            let mut v = 0.0;
            for t in terms {
                let r = match t.constant {
                    Some(c) => c,
                    None => t.program.eval_scalar(slots),
                };
                v += theta[t.param] * r;
            }
            slots[base + i] = v;
        }
    }

    /// The state derivatives at the filled slots.
    fn derivatives_at(&self, slots: &[f64], dx: &mut [f64]) {
        for (d, p) in dx.iter_mut().zip(&self.derivatives) {
            *d = p.eval_scalar(slots);
        }
    }

    /// `slots[..nx] = x`, `slots[nx..nx+nu] = u`, then the algebraic slots.
    fn fill(&self, theta: &[f64], x: &[f64], u: &[f64], slots: &mut [f64]) {
        slots[..self.nx].copy_from_slice(x);
        slots[self.nx..self.nx + self.nu].copy_from_slice(u);
        self.algebraic(theta, slots);
    }
}

/// Simulates `rec` from `x0` with the parameters `theta` (all of them, fixed included); writes
/// the outputs (n x ny row-major) to `ysim`. `Err(t)`: a state or an output is not finite at
/// time `t` (s from the record's start).
pub(super) fn simulate(
    c: &Compiled,
    rec: &RecordData,
    theta: &[f64],
    x0: &[f64],
    work: &mut Work,
    ysim: &mut [f64],
) -> Result<(), f64> {
    let (nx, nu, ny, h) = (c.nx, c.nu, c.outputs.len(), rec.dt);
    let Work {
        slots,
        x,
        xt,
        um,
        k,
    } = work;
    x.copy_from_slice(x0);
    for i in 0..rec.n {
        let u0 = &rec.u[i * nu..(i + 1) * nu];
        c.fill(theta, x, u0, slots);
        let y = &mut ysim[i * ny..(i + 1) * ny];
        for (yo, src) in y.iter_mut().zip(&c.outputs) {
            *yo = match src {
                OutputSource::Slot(s) => slots[*s],
                OutputSource::Observation(p) => p.eval_scalar(slots),
            };
        }
        if !(x.iter().all(|v| v.is_finite()) && y.iter().all(|v| v.is_finite())) {
            return Err(i as f64 * h);
        }
        if i + 1 == rec.n {
            break;
        }
        let u1 = &rec.u[(i + 1) * nu..(i + 2) * nu];
        for ((m, a), b) in um.iter_mut().zip(u0).zip(u1) {
            *m = 0.5 * (a + b);
        }
        c.derivatives_at(slots, &mut k[0]);
        for (stage, (step, u)) in [(0.5 * h, &um[..]), (0.5 * h, &um[..]), (h, u1)]
            .into_iter()
            .enumerate()
        {
            for r in 0..nx {
                xt[r] = x[r] + step * k[stage][r];
            }
            c.fill(theta, xt, u, slots);
            c.derivatives_at(slots, &mut k[stage + 1]);
        }
        for r in 0..nx {
            x[r] += h / 6.0 * (k[0][r] + 2.0 * k[1][r] + 2.0 * k[2][r] + k[3][r]);
        }
    }
    Ok(())
}
