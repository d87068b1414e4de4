//! The estimation: relaxation with a diagonal `R`, Gauss-Newton by QR of the whitened,
//! column-scaled central-difference sensitivities (the linear engine's [`gn_step`]), step
//! halving, projection on the bounds; then the Cramer-Rao and coloured-residual covariances
//! ([`inverse_information`], [`colored_middle`], [`stats`]).

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::model::{Compiled, RecordData};
use super::simulate::{simulate, Work};
use super::{NlFit, NlInitialStates, NlOptions, NlParameter};
use crate::error::IdentError;
use crate::output_error::gauss_newton::{gn_step, inverse_information};
use crate::output_error::noise::colored_middle;
use crate::solve::stats;
use faer::Mat;

/// The smallest noise variance used for whitening (a noise-free output would otherwise make
/// the cost degenerate).
const MIN_VARIANCE: f64 = 1e-300;

/// The estimation problem: model, records, which parameters are free.
pub(super) struct Problem<'a> {
    c: &'a Compiled,
    recs: &'a [RecordData],
    /// Indices (into the model parameters) of the free ones.
    free: Vec<usize>,
    x0_estimated: bool,
    /// Names of the fitted parameters: free model parameters, then `x0_<state>[<record>]`.
    names: Vec<String>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    ny: usize,
    nt: usize,
    /// Measured outputs, all records stacked (nt x ny).
    y: Vec<f64>,
    work: Work,
    /// The full parameter vector (fixed ones included), rewritten per simulation.
    theta: Vec<f64>,
}

/// The errors of the shared QR helpers, labelled as this engine's.
fn relabel(e: IdentError) -> IdentError {
    let label = || "nonlinear output error".to_string();
    match e {
        IdentError::Collinear {
            regressors,
            condition_number,
            ..
        } => IdentError::Collinear {
            equation: label(),
            regressors,
            condition_number,
        },
        IdentError::TooFewSamples {
            samples,
            regressors,
            ..
        } => IdentError::TooFewSamples {
            equation: label(),
            samples,
            regressors,
        },
        other => other,
    }
}

/// A simulation that is not finite: record index and time.
struct Diverged(usize, f64);

impl<'a> Problem<'a> {
    pub(super) fn new(c: &'a Compiled, recs: &'a [RecordData], opts: &NlOptions) -> Self {
        let free: Vec<usize> = (0..c.params.len())
            .filter(|&i| c.params[i].fixed.is_none())
            .collect();
        let x0_estimated = matches!(opts.initial_states, NlInitialStates::Estimated);
        let mut names: Vec<String> = free.iter().map(|&i| c.params[i].name.clone()).collect();
        let mut lo: Vec<f64> = free
            .iter()
            .map(|&i| c.params[i].bounds.map_or(f64::NEG_INFINITY, |b| b.0))
            .collect();
        let mut hi: Vec<f64> = free
            .iter()
            .map(|&i| c.params[i].bounds.map_or(f64::INFINITY, |b| b.1))
            .collect();
        if x0_estimated {
            for r in 0..recs.len() {
                for s in &c.states {
                    names.push(format!("x0_{s}[{}]", r + 1));
                    lo.push(f64::NEG_INFINITY);
                    hi.push(f64::INFINITY);
                }
            }
        }
        let ny = c.outputs.len();
        let nt = recs.iter().map(|r| r.n).sum();
        let mut y = Vec::with_capacity(nt * ny);
        for rec in recs {
            y.extend_from_slice(&rec.y);
        }
        Problem {
            c,
            recs,
            free,
            x0_estimated,
            names,
            lo,
            hi,
            ny,
            nt,
            y,
            work: Work::new(c),
            theta: c.params.iter().map(|p| p.start).collect(),
        }
    }

    /// The start: free parameters at their start values, estimated initial states at the
    /// first measured sample.
    pub(super) fn start(&self) -> Vec<f64> {
        let mut phi: Vec<f64> = self.free.iter().map(|&i| self.c.params[i].start).collect();
        if self.x0_estimated {
            for rec in self.recs {
                phi.extend_from_slice(&rec.x0);
            }
        }
        phi
    }

    fn x0_of<'b>(&'b self, phi: &'b [f64], r: usize) -> &'b [f64] {
        if self.x0_estimated {
            let (base, nx) = (self.free.len(), self.c.nx);
            &phi[base + r * nx..base + (r + 1) * nx]
        } else {
            &self.recs[r].x0
        }
    }

    /// Simulated outputs of every record, stacked (nt x ny).
    fn run(&mut self, phi: &[f64], ysim: &mut [f64]) -> Result<(), Diverged> {
        for (k, &i) in self.free.iter().enumerate() {
            self.theta[i] = phi[k];
        }
        let mut off = 0;
        for r in 0..self.recs.len() {
            let rec = &self.recs[r];
            let x0 = self.x0_of(phi, r).to_vec();
            let out = &mut ysim[off * self.ny..(off + rec.n) * self.ny];
            simulate(self.c, rec, &self.theta, &x0, &mut self.work, out)
                .map_err(|t| Diverged(r, t))?;
            off += rec.n;
        }
        Ok(())
    }

    fn diverged(&self, d: Diverged, when: &str) -> IdentError {
        IdentError::Numerical(format!(
            "nonlinear output error: the simulation of record `{}` diverges at t = {:.4} s (a state or output is not finite) {when}",
            self.recs[d.0].name, d.1
        ))
    }

    /// Central-difference output sensitivities (nt*ny x np): `(y(phi + d e_j) - y(phi - d
    /// e_j)) / 2d`, `d = 1e-6 max(|phi_j|, 1e-3)` (the linear engine's
    /// [`super::super::Sensitivities::CentralDifference`]).
    fn sensitivities(&mut self, phi: &[f64]) -> Result<Mat<f64>, IdentError> {
        let m = self.nt * self.ny;
        let np = phi.len();
        let mut s = Mat::<f64>::zeros(m, np);
        let (mut yp, mut ym) = (vec![0.0; m], vec![0.0; m]);
        let mut th = phi.to_vec();
        for j in 0..np {
            let d = 1e-6 * phi[j].abs().max(1e-3);
            th[j] = phi[j] + d;
            let a = self.run(&th, &mut yp);
            th[j] = phi[j] - d;
            let b = self.run(&th, &mut ym);
            th[j] = phi[j];
            if let Err(e) = a.and(b) {
                let when = format!("with `{}` perturbed by {d:e}", self.names[j]);
                return Err(self.diverged(e, &when));
            }
            for k in 0..m {
                s[(k, j)] = (yp[k] - ym[k]) / (2.0 * d);
            }
        }
        Ok(s)
    }

    fn residuals(&self, ysim: &[f64]) -> Vec<f64> {
        self.y.iter().zip(ysim).map(|(a, b)| a - b).collect()
    }

    /// Diagonal of `R = (1/N) sum e e'` (floored at [`MIN_VARIANCE`]).
    fn covariance(&self, e: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; self.ny];
        for ek in e.chunks_exact(self.ny) {
            for (ri, v) in r.iter_mut().zip(ek) {
                *ri += v * v;
            }
        }
        r.iter()
            .map(|v| (v / self.nt as f64).max(MIN_VARIANCE))
            .collect()
    }

    fn weighted_cost(&self, e: &[f64], w: &[f64]) -> f64 {
        e.chunks_exact(self.ny)
            .map(|ek| {
                ek.iter()
                    .zip(w)
                    .map(|(v, wi)| (v * wi).powi(2))
                    .sum::<f64>()
            })
            .sum()
    }

    /// Whitened sensitivities and residuals, `w = 1/sqrt(diag R)`.
    fn whitened(&self, s: &Mat<f64>, e: &[f64], w: &[f64]) -> (Mat<f64>, Vec<f64>) {
        let ny = self.ny;
        let jm = Mat::<f64>::from_fn(s.nrows(), s.ncols(), |i, j| s[(i, j)] * w[i % ny]);
        let rw = e.iter().enumerate().map(|(i, v)| v * w[i % ny]).collect();
        (jm, rw)
    }

    fn project(&self, phi: &mut [f64]) {
        for ((p, lo), hi) in phi.iter_mut().zip(&self.lo).zip(&self.hi) {
            *p = p.clamp(*lo, *hi);
        }
    }
}

/// The relaxation result.
struct Relaxed {
    phi: Vec<f64>,
    ysim: Vec<f64>,
    e: Vec<f64>,
    r: Vec<f64>,
    det_r: f64,
    iterations: usize,
    converged: bool,
}

fn relax(p: &mut Problem<'_>, opts: &NlOptions) -> Result<Relaxed, IdentError> {
    let mut phi = p.start();
    let mut ysim = vec![0.0; p.nt * p.ny];
    p.run(&phi, &mut ysim)
        .map_err(|d| p.diverged(d, "with the start values"))?;
    let mut e = p.residuals(&ysim);
    let mut r = p.covariance(&e);
    let mut det_r: f64 = r.iter().product();
    let (mut iterations, mut converged) = (0, false);
    let mut trial_y = vec![0.0; ysim.len()];
    while iterations < opts.max_iterations {
        iterations += 1;
        let w: Vec<f64> = r.iter().map(|v| 1.0 / v.sqrt()).collect();
        let s = p.sensitivities(&phi)?;
        let (jm, rw) = p.whitened(&s, &e, &w);
        let step = bounded_step(p, &phi, &jm, &rw)?;
        // Step halving on the weighted cost with R fixed, each trial projected on the box.
        let c0 = p.weighted_cost(&e, &w);
        let mut accepted = None;
        let mut lambda = 1.0;
        for _ in 0..12 {
            let mut trial: Vec<f64> = phi.iter().zip(&step).map(|(t, d)| t + lambda * d).collect();
            p.project(&mut trial);
            if p.run(&trial, &mut trial_y).is_ok() {
                let e_t = p.residuals(&trial_y);
                if p.weighted_cost(&e_t, &w) <= c0 {
                    accepted = Some((trial, e_t));
                    break;
                }
            }
            lambda *= 0.5;
        }
        let Some((trial, e_t)) = accepted else {
            // No descent along the (projected) Gauss-Newton direction: at the minimum.
            converged = true;
            break;
        };
        let stuck = trial == phi;
        phi = trial;
        e = e_t;
        std::mem::swap(&mut ysim, &mut trial_y);
        r = p.covariance(&e);
        let det_new: f64 = r.iter().product();
        let rel = (det_r - det_new).abs() / det_r.abs().max(f64::MIN_POSITIVE);
        det_r = det_new;
        if rel < opts.tolerance || stuck {
            converged = true;
            break;
        }
    }
    Ok(Relaxed {
        phi,
        ysim,
        e,
        r,
        det_r,
        iterations,
        converged,
    })
}

/// The Gauss-Newton step with the parameters held that sit at a bound and whose
/// unconstrained step points out of the box (their columns are dropped and the step solved
/// again for the others); the result is then projected by the line search.
fn bounded_step(
    p: &Problem<'_>,
    phi: &[f64],
    jm: &Mat<f64>,
    rw: &[f64],
) -> Result<Vec<f64>, IdentError> {
    let (step, _) = gn_step(jm, rw, &p.names).map_err(relabel)?;
    let np = phi.len();
    let outward =
        |j: usize| (phi[j] <= p.lo[j] && step[j] < 0.0) || (phi[j] >= p.hi[j] && step[j] > 0.0);
    let keep: Vec<usize> = (0..np).filter(|&j| !outward(j)).collect();
    if keep.len() == np {
        return Ok(step);
    }
    let mut full = vec![0.0; np];
    if keep.is_empty() {
        return Ok(full);
    }
    let jr = Mat::<f64>::from_fn(jm.nrows(), keep.len(), |i, c| jm[(i, keep[c])]);
    let names: Vec<String> = keep.iter().map(|&j| p.names[j].clone()).collect();
    let (reduced, _) = gn_step(&jr, rw, &names).map_err(relabel)?;
    for (c, &j) in keep.iter().enumerate() {
        full[j] = reduced[c];
    }
    Ok(full)
}

/// Runs the estimation and assembles the [`NlFit`].
pub(super) fn fit(p: &mut Problem<'_>, opts: &NlOptions) -> Result<NlFit, IdentError> {
    let (ny, nt, nx) = (p.ny, p.nt, p.c.nx);
    if nt * ny <= p.names.len() {
        return Err(IdentError::TooFewSamples {
            equation: "nonlinear output error".into(),
            samples: nt * ny,
            regressors: p.names.clone(),
        });
    }
    let rx = relax(p, opts)?;
    // Uncertainty at the solution.
    let w: Vec<f64> = rx.r.iter().map(|v| 1.0 / v.sqrt()).collect();
    let s = p.sensitivities(&rx.phi)?;
    let (jm, rw) = p.whitened(&s, &rx.e, &w);
    let (_, condition_number) = gn_step(&jm, &rw, &p.names).map_err(relabel)?;
    let cov = inverse_information(&jm, &p.names).map_err(relabel)?;
    let segs: Vec<usize> = p.recs.iter().map(|r| r.n).collect();
    let (mid, _) = colored_middle(&jm, &rw, &segs, ny, p.names.len());
    let cov_c = stats::sandwich(&cov, &mid);
    let se = stats::standard_errors(cov.as_ref(), cov_c.as_ref(), &p.names);

    let mut warnings = Vec::new();
    if !rx.converged {
        warnings.push(format!(
            "nonlinear output error: not converged in {} iterations (relative change of det(R) above {:e})",
            opts.max_iterations, opts.tolerance
        ));
    }
    if !se.fallback.is_empty() {
        warnings.push(format!(
            "nonlinear output error: coloured-residual variance of {} came out negative (truncated lag sum); the Cramer-Rao bound is reported there",
            se.fallback.join(", ")
        ));
    }
    let mut parameters = Vec::with_capacity(p.c.params.len());
    for (i, par) in p.c.params.iter().enumerate() {
        let (estimate, std_error, std_error_colored) = match p.free.iter().position(|&f| f == i) {
            Some(k) => {
                let v = rx.phi[k];
                if v == p.lo[k] || v == p.hi[k] {
                    warnings.push(format!(
                        "nonlinear output error: parameter `{}` ended at its bound {v} (bounds [{}, {}])",
                        par.name, p.lo[k], p.hi[k]
                    ));
                }
                (v, se.ordinary[k], se.colored[k])
            }
            None => (par.start, f64::NAN, f64::NAN),
        };
        parameters.push(NlParameter {
            name: par.name.clone(),
            equation: par.equation.clone(),
            estimate,
            std_error,
            std_error_colored,
            fixed: par.fixed.is_some(),
        });
    }
    let mut r_squared = Vec::with_capacity(ny);
    let mut residual_rms = Vec::with_capacity(ny);
    for o in 0..ny {
        let (mut sse, mut sy, mut syy) = (0.0, 0.0, 0.0);
        for k in 0..nt {
            let (e, y) = (rx.e[k * ny + o], p.y[k * ny + o]);
            sse += e * e;
            sy += y;
            syy += y * y;
        }
        let sst = syy - sy * sy / nt as f64;
        r_squared.push(if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN });
        residual_rms.push((sse / nt as f64).sqrt());
    }
    let mut initial_states = Vec::with_capacity(p.recs.len());
    let mut initial_state_std_errors = Vec::new();
    let mut simulated = Vec::with_capacity(p.recs.len());
    let mut measured = Vec::with_capacity(p.recs.len());
    let mut off = 0;
    for (r, rec) in p.recs.iter().enumerate() {
        initial_states.push(p.x0_of(&rx.phi, r).to_vec());
        if p.x0_estimated {
            let base = p.free.len() + r * nx;
            initial_state_std_errors.push(se.ordinary[base..base + nx].to_vec());
        }
        simulated.push(
            (0..rec.n)
                .map(|k| rx.ysim[(off + k) * ny..(off + k + 1) * ny].to_vec())
                .collect(),
        );
        measured.push(
            (0..rec.n)
                .map(|k| p.y[(off + k) * ny..(off + k + 1) * ny].to_vec())
                .collect(),
        );
        off += rec.n;
    }
    Ok(NlFit {
        parameters,
        outputs: p.c.output_names.clone(),
        r_squared,
        residual_rms,
        noise_covariance: rx.r,
        iterations: rx.iterations,
        converged: rx.converged,
        det_r: rx.det_r,
        initial_states,
        initial_state_std_errors,
        simulated,
        measured,
        condition_number,
        warnings,
    })
}
