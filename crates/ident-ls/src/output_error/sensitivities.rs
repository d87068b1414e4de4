//! The simulated outputs and their sensitivities `dy/dtheta` at one parameter vector
//! (Jategaonkar 2015, sec. 4.6): analytic (forward sensitivity equations integrated with the
//! model, [`Sensitivities::Analytic`]) or central differences
//! `(y(theta + d e_j) - y(theta - d e_j)) / 2d`, `d = 1e-6 max(|theta_j|, 1e-3)`
//! ([`Sensitivities::CentralDifference`]). With estimated initial states the last `nx`
//! parameters of each record are its `x0` (sensitivity the identity at the first sample).

use super::integrate::{integrate, Work};
use super::problem::Problem;
use super::{InitialState, OutputErrorOptions, Sensitivities};

/// The state of the estimation at one parameter vector.
pub(super) struct Eval {
    /// Simulated outputs, all records stacked (N x nx).
    pub(super) ysim: Vec<f64>,
    /// Residuals y - ysim.
    pub(super) e: Vec<f64>,
}

pub(super) struct Solver<'a> {
    pub(super) p: &'a Problem,
    pub(super) opts: &'a OutputErrorOptions,
    pub(super) pm: usize,
    pub(super) np: usize,
    pub(super) work: Work,
    pub(super) nt: usize,
    pub(super) y: Vec<f64>,
}

impl<'a> Solver<'a> {
    /// The solver of `prob` for `np` parameters (model and initial states).
    pub(super) fn new(
        prob: &'a Problem,
        opts: &'a OutputErrorOptions,
        np: usize,
    ) -> Result<Self, crate::error::IdentError> {
        let nx = prob.model.nx;
        let pm = prob.names.len();
        let nt: usize = prob.records.iter().map(|r| r.n).sum();
        let mut y = Vec::with_capacity(nt * nx);
        for rec in &prob.records {
            y.extend_from_slice(&rec.y);
        }
        let lp = if opts.initial_state == InitialState::Estimated {
            pm + nx
        } else {
            pm
        };
        Ok(Solver {
            p: prob,
            opts,
            pm,
            np,
            work: Work::new(&prob.model, lp),
            nt,
            y,
        })
    }

    pub(super) fn x0_estimated(&self) -> bool {
        self.opts.initial_state == InitialState::Estimated
    }

    pub(super) fn x0_of(&self, theta: &[f64], r: usize) -> Vec<f64> {
        let nx = self.p.model.nx;
        if self.x0_estimated() {
            theta[self.pm + r * nx..self.pm + (r + 1) * nx].to_vec()
        } else {
            self.p.records[r].y[..nx].to_vec()
        }
    }

    /// Simulates every record; with `sens`, also fills the output sensitivities
    /// (N*nx x np, row-major) analytically.
    pub(super) fn run(&mut self, theta: &[f64], sens: Option<&mut Vec<f64>>) -> Eval {
        let nx = self.p.model.nx;
        let model = &self.p.model;
        model.matrices(&theta[..self.pm], &mut self.work.a, &mut self.work.b);
        let mut ysim = vec![0.0; self.nt * nx];
        let mut off = 0;
        let want = sens.is_some();
        let mut sens_out = sens;
        let lp = if self.x0_estimated() {
            self.pm + nx
        } else {
            self.pm
        };
        let mut local = Vec::new();
        for (r, rec) in self.p.records.iter().enumerate() {
            let x0 = self.x0_of(theta, r);
            let xs = &mut ysim[off * nx..(off + rec.n) * nx];
            if want {
                local.resize(rec.n * nx * lp, 0.0);
                if self.work.st.len() != nx * lp {
                    self.work = Work::new(model, lp);
                    model.matrices(&theta[..self.pm], &mut self.work.a, &mut self.work.b);
                }
                integrate(
                    model,
                    rec,
                    &x0,
                    self.opts.input_interpolation,
                    lp,
                    self.x0_estimated(),
                    &mut self.work,
                    xs,
                    &mut local,
                );
                let s = sens_out.as_deref_mut().expect("sensitivity buffer");
                for k in 0..rec.n * nx {
                    let row = &mut s[(off * nx + k) * self.np..(off * nx + k + 1) * self.np];
                    row.iter_mut().for_each(|v| *v = 0.0);
                    let src = &local[k * lp..(k + 1) * lp];
                    row[..self.pm].copy_from_slice(&src[..self.pm]);
                    if self.x0_estimated() {
                        row[self.pm + r * nx..self.pm + (r + 1) * nx]
                            .copy_from_slice(&src[self.pm..]);
                    }
                }
            } else {
                integrate(
                    model,
                    rec,
                    &x0,
                    self.opts.input_interpolation,
                    0,
                    false,
                    &mut self.work,
                    xs,
                    &mut [],
                );
            }
            off += rec.n;
        }
        let e = self.y.iter().zip(&ysim).map(|(a, b)| a - b).collect();
        Eval { ysim, e }
    }

    /// Output sensitivities (N*nx x np, row-major) at `theta`.
    pub(super) fn sensitivities(&mut self, theta: &[f64]) -> Vec<f64> {
        let n = self.nt * self.p.model.nx;
        let mut s = vec![0.0; n * self.np];
        match self.opts.sensitivities {
            Sensitivities::Analytic => {
                self.run(theta, Some(&mut s));
            }
            Sensitivities::CentralDifference => {
                let mut th = theta.to_vec();
                for j in 0..self.np {
                    let d = 1e-6 * theta[j].abs().max(1e-3);
                    th[j] = theta[j] + d;
                    let yp = self.run(&th, None).ysim;
                    th[j] = theta[j] - d;
                    let ym = self.run(&th, None).ysim;
                    th[j] = theta[j];
                    for k in 0..n {
                        s[k * self.np + j] = (yp[k] - ym[k]) / (2.0 * d);
                    }
                }
            }
        }
        s
    }
}
