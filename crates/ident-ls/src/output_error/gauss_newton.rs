//! The Gauss-Newton step of output error (Jategaonkar 2015, sec. 4.5): with `R` fixed,
//! `delta = argmin |J delta - r|^2`, `J` the whitened sensitivities and `r` the whitened
//! residuals, solved by QR of the column-scaled `J` (never the normal equations), rank checked
//! by its condition number; the Cramer-Rao covariance `(J'J)^-1` from the same kind of QR
//! (`R^-1 R^-T`, unscaled).

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::noise::{det, whitening};
use super::sensitivities::{Eval, Solver};
use crate::error::IdentError;
use crate::solve::stats;
use faer::linalg::solvers::SolveLstsq;
use faer::Mat;

/// Where the relaxation stopped.
pub(super) struct Relaxed {
    /// Parameters (model, then initial states).
    pub(super) theta: Vec<f64>,
    /// Simulation and residuals at `theta`.
    pub(super) ev: Eval,
    /// Output-error covariance `R` at `theta` (row-major `nx x nx`).
    pub(super) r: Vec<f64>,
    /// `det(R)`.
    pub(super) det_r: f64,
    /// Gauss-Newton iterations taken.
    pub(super) iterations: usize,
    /// True when the tolerance was met (or no descent was left).
    pub(super) converged: bool,
}

/// The relaxation from `theta`: one Gauss-Newton step with `R` fixed ([`line_search`] on the
/// weighted cost), then `R` from the new residuals, until the relative change of `det(R)`
/// is below the tolerance or the iteration limit is reached.
pub(super) fn relax(
    solver: &mut Solver<'_>,
    mut theta: Vec<f64>,
    names: &[String],
) -> Result<Relaxed, IdentError> {
    let nx = solver.p.model.nx;
    let opts = solver.opts;
    let mut ev = solver.run(&theta, None);
    if !finite(&ev) {
        return Err(IdentError::Numerical(
            "output error: the simulation with the start values diverges".into(),
        ));
    }
    let mut r = solver.covariance(&ev.e);
    let mut det_r = det(&r, nx);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < opts.max_iterations {
        iterations += 1;
        let w = whitening(&r, nx)?;
        let s = solver.sensitivities(&theta);
        let (jm, rw) = solver.whitened(&s, &ev.e, &w);
        let (step, _) = gn_step(&jm, &rw, names)?;
        let Some((th_new, ev_new)) = line_search(solver, &theta, &step, &ev, &w) else {
            // No descent along the Gauss-Newton direction: at the minimum to rounding.
            converged = true;
            break;
        };
        theta = th_new;
        ev = ev_new;
        r = solver.covariance(&ev.e);
        let det_new = det(&r, nx);
        let rel = (det_r - det_new).abs() / det_r.abs().max(f64::MIN_POSITIVE);
        det_r = det_new;
        if rel < opts.tolerance {
            converged = true;
            break;
        }
    }
    Ok(Relaxed {
        theta,
        ev,
        r,
        det_r,
        iterations,
        converged,
    })
}

fn finite(e: &Eval) -> bool {
    e.e.iter().all(|v| v.is_finite())
}

/// Step halving: the first of `theta + lambda step`, `lambda = 1, 1/2, ..., 1/2^11`, whose
/// simulation is finite and whose weighted cost (whitening `w`) does not exceed that at
/// `theta`; `None` when there is none.
fn line_search(
    solver: &mut Solver<'_>,
    theta: &[f64],
    step: &[f64],
    ev: &Eval,
    w: &[f64],
) -> Option<(Vec<f64>, Eval)> {
    let c0 = solver.weighted_cost(&ev.e, w);
    let mut lambda = 1.0;
    for _ in 0..12 {
        let trial: Vec<f64> = theta
            .iter()
            .zip(step)
            .map(|(t, d)| t + lambda * d)
            .collect();
        let e_t = solver.run(&trial, None);
        if finite(&e_t) && solver.weighted_cost(&e_t.e, w) <= c0 {
            return Some((trial, e_t));
        }
        lambda *= 0.5;
    }
    None
}

/// Column norms of `j` (zero columns are an error naming the parameter).
pub(super) fn column_norms(j: &Mat<f64>, names: &[String]) -> Result<Vec<f64>, IdentError> {
    (0..j.ncols())
        .map(|c| {
            let col = j.col(c);
            let s: f64 = (0..j.nrows()).map(|i| col[i] * col[i]).sum::<f64>().sqrt();
            if s > 0.0 && s.is_finite() {
                Ok(s)
            } else {
                Err(IdentError::Collinear {
                    equation: "output error".into(),
                    regressors: vec![names[c].clone()],
                    condition_number: f64::INFINITY,
                })
            }
        })
        .collect()
}

/// Gauss-Newton step `lstsq(J, r)` by QR of the column-scaled `J`, with the scaled condition
/// number.
pub(super) fn gn_step(
    j: &Mat<f64>,
    r: &[f64],
    names: &[String],
) -> Result<(Vec<f64>, f64), IdentError> {
    let (m, p) = (j.nrows(), j.ncols());
    if m <= p {
        return Err(IdentError::TooFewSamples {
            equation: "output error".into(),
            samples: m,
            regressors: names.to_vec(),
        });
    }
    let norms = column_norms(j, names)?;
    let js = Mat::<f64>::from_fn(m, p, |i, c| j[(i, c)] / norms[c]);
    let qr = js.qr();
    let rr = qr.thin_R().to_owned();
    let cond = condition(&rr);
    if !(cond <= crate::solve::COLLINEAR_CONDITION) {
        return Err(IdentError::Collinear {
            equation: "output error".into(),
            regressors: names.to_vec(),
            condition_number: cond,
        });
    }
    let rc = Mat::<f64>::from_fn(m, 1, |i, _| r[i]);
    let d = qr.solve_lstsq(&rc);
    Ok(((0..p).map(|c| d[(c, 0)] / norms[c]).collect(), cond))
}

pub(super) fn condition(r: &Mat<f64>) -> f64 {
    match r.singular_values() {
        Ok(s) => {
            let smax = s.iter().copied().fold(0.0, f64::max);
            let smin = s.iter().copied().fold(f64::INFINITY, f64::min);
            if smin > 0.0 {
                smax / smin
            } else {
                f64::INFINITY
            }
        }
        Err(_) => f64::INFINITY,
    }
}

/// `(J'J)^-1` by QR of the column-scaled `J` (`R^-1 R^-T`, unscaled; [`stats`]).
pub(super) fn inverse_information(j: &Mat<f64>, names: &[String]) -> Result<Mat<f64>, IdentError> {
    let (m, p) = (j.nrows(), j.ncols());
    let norms = column_norms(j, names)?;
    let js = Mat::<f64>::from_fn(m, p, |i, c| j[(i, c)] / norms[c]);
    let qr = js.qr();
    let r_inv = stats::upper_triangular_inverse(qr.thin_R());
    Ok(stats::information_inverse(&r_inv, &norms).1)
}
