//! Instrumental variables with the loaded excitation: equation error that the closed loop
//! does not bias.
//!
//! In closed loop the elevator carries back the sensor noise of the fed-back signals, so the
//! measured regressors (alpha, q, elevator) are correlated with their own errors and equation
//! error is biased. The loaded excitation (the signal the flight-test system injects) is
//! known exactly and uncorrelated with that noise; so are its lagged copies. They are the
//! instruments: `Z = [1, u(t), u(t - d), u(t - 2d), ..., u(t - L)]`, stacked over manoeuvres
//! (samples before a record's start take its first value). This is two-stage least squares:
//!
//! 1. project the regressors onto the instrument space, `H_hat = Q Q' H` with `Q` the thin
//!    QR factor of (the column-scaled) `Z`: the part of every regressor that the excitation
//!    explains (its response through the closed loop, fitted as an FIR model);
//! 2. solve `z = H_hat theta` by QR ([`crate::least_squares_segments`]); no normal equations.
//!
//! Residuals are `z - H theta` with the measured `H`; `std_error` is
//! `sqrt(diag(s^2 (H_hat' H_hat)^-1))` and `std_error_colored` Morelli's coloured-residual
//! form `(H_hat'H_hat)^-1 [sum_i sum_j h_hat_i R(i-j) h_hat_j'] (H_hat'H_hat)^-1` (same lag
//! rule as [`crate::solve`]). The condition number, VIFs and correlations reported are those
//! of `H_hat`: the excitation must move the regressors independently.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{build_regression, EquationFit, Estimates, EstimationSpec, Parameter};
use crate::solve::{least_squares_segments, residual_autocovariance};
use faer::Mat;
use serde::Serialize;

/// Options of [`estimate_iv`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IvOptions {
    /// Longest instrument lag, s.
    pub max_lag_s: f64,
    /// Spacing of the instrument lags, s (rounded to whole samples, at least one).
    pub lag_step_s: f64,
}

impl Default for IvOptions {
    fn default() -> Self {
        IvOptions {
            max_lag_s: 3.0,
            lag_step_s: 0.1,
        }
    }
}

/// The instrument matrix of one manoeuvre (`n x (1 + lags)`), see the module documentation.
pub fn instruments(loaded: &[f64], dt_s: f64, opts: &IvOptions) -> Result<Mat<f64>, IdentError> {
    if !(opts.max_lag_s.is_finite()
        && opts.max_lag_s >= 0.0
        && opts.lag_step_s.is_finite()
        && opts.lag_step_s > 0.0)
    {
        return Err(IdentError::Spec(format!(
            "IV: max_lag_s = {} must be >= 0 and lag_step_s = {} > 0",
            opts.max_lag_s, opts.lag_step_s
        )));
    }
    let step = ((opts.lag_step_s / dt_s).round() as usize).max(1);
    let max = (opts.max_lag_s / dt_s).round() as usize;
    let lags: Vec<usize> = (0..=max).step_by(step).collect();
    let n = loaded.len();
    Ok(Mat::<f64>::from_fn(n, 1 + lags.len(), |i, c| {
        if c == 0 {
            1.0
        } else {
            let l = lags[c - 1];
            loaded[i.saturating_sub(l)]
        }
    }))
}

/// Instrumental-variable estimation of every equation of `spec`; `loaded[k]` is the loaded
/// excitation of `manoeuvres[k]` (rad, one value per sample).
pub fn estimate_iv(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    loaded: &[&[f64]],
    opts: &IvOptions,
) -> Result<Estimates, IdentError> {
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to estimate from".into()));
    }
    if loaded.len() != manoeuvres.len() {
        return Err(IdentError::Spec(format!(
            "IV needs the loaded excitation of every manoeuvre: {} manoeuvres, {} loaded signals",
            manoeuvres.len(),
            loaded.len()
        )));
    }
    for (m, l) in manoeuvres.iter().zip(loaded) {
        if l.len() != m.len() {
            return Err(IdentError::data(
                &m.name,
                Some("loaded"),
                None,
                None,
                format!(
                    "the loaded excitation has {} samples, the manoeuvre {}",
                    l.len(),
                    m.len()
                ),
            ));
        }
        if let Some(i) = l.iter().position(|v| !v.is_finite()) {
            return Err(IdentError::data(
                &m.name,
                Some("loaded"),
                Some(i + 1),
                None,
                "loaded excitation value is not a finite number",
            ));
        }
        let (lo, hi) = l
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        if !(hi > lo) {
            return Err(IdentError::data(
                &m.name,
                Some("loaded"),
                None,
                None,
                "the loaded excitation is constant: it cannot serve as an instrument",
            ));
        }
    }
    // Instruments, stacked.
    let blocks: Vec<Mat<f64>> = manoeuvres
        .iter()
        .zip(loaded)
        .map(|(m, l)| instruments(l, m.dt_s(), opts))
        .collect::<Result<_, _>>()?;
    let nz = blocks[0].ncols();
    if blocks.iter().any(|b| b.ncols() != nz) {
        return Err(IdentError::Spec(
            "IV: manoeuvres with different sample intervals give different instrument sets; use one sample interval".into(),
        ));
    }
    let rows: usize = blocks.iter().map(|b| b.nrows()).sum();
    let mut zmat = Mat::<f64>::zeros(rows, nz);
    let mut off = 0;
    for b in &blocks {
        for i in 0..b.nrows() {
            for c in 0..nz {
                zmat[(off + i, c)] = b[(i, c)];
            }
        }
        off += b.nrows();
    }
    if rows <= nz {
        return Err(IdentError::Spec(format!(
            "IV: {rows} samples are too few for {nz} instruments"
        )));
    }
    let znorm: Vec<f64> = (0..nz)
        .map(|c| (0..rows).map(|i| zmat[(i, c)].powi(2)).sum::<f64>().sqrt())
        .collect();
    let zs = Mat::<f64>::from_fn(rows, nz, |i, c| zmat[(i, c)] / znorm[c].max(1e-300));
    let q = zs.qr().compute_thin_Q();
    let v0 = crate::model::reference_airspeed(manoeuvres, spec);
    let mut parameters = Vec::new();
    let mut equations = Vec::new();
    let mut warnings = Vec::new();
    let mut solutions = Vec::new();
    for eq in &spec.equations {
        let reg = build_regression(manoeuvres, spec, eq)?;
        let p = reg.names.len();
        if nz < p {
            return Err(IdentError::Spec(format!(
                "IV: equation `{}` has {p} parameters but only {nz} instruments; raise max_lag_s",
                eq.name
            )));
        }
        // H_hat = Q (Q' H).
        let qth = q.transpose() * &reg.h;
        let hhat = &q * &qth;
        let mut sol =
            least_squares_segments(hhat.as_ref(), &reg.z, &reg.names, &reg.segments, &eq.name)?;
        // Residuals with the measured regressors.
        let mut e = reg.z.clone();
        for (j, t) in sol.theta.iter().enumerate() {
            for (i, ei) in e.iter_mut().enumerate() {
                *ei -= reg.h[(i, j)] * t;
            }
        }
        let n = e.len();
        let rss: f64 = e.iter().map(|v| v * v).sum();
        let dof = (n - p) as f64;
        let s2 = rss / dof;
        let pmat = Mat::<f64>::from_fn(p, p, |a, b| sol.hth_inv[a][b]);
        let (acov, max_lag, truncated) = residual_autocovariance(&e, &reg.segments, dof);
        let hhat_cols: Vec<Vec<f64>> = (0..p)
            .map(|c| (0..hhat.nrows()).map(|r| hhat[(r, c)]).collect())
            .collect();
        let mid = crate::solve::colored_middle(&hhat_cols, &acov, &reg.segments);
        let cov_c = &pmat * &mid * &pmat;
        sol.residual_variance = s2;
        sol.residual_rms = (rss / n as f64).sqrt();
        let zmean = reg.z.iter().sum::<f64>() / n as f64;
        let sst: f64 = reg.z.iter().map(|v| (v - zmean).powi(2)).sum();
        sol.r_squared = if sst > 0.0 { 1.0 - rss / sst } else { f64::NAN };
        sol.covariance = (0..p)
            .map(|a| (0..p).map(|b| s2 * pmat[(a, b)]).collect())
            .collect();
        sol.covariance_colored = (0..p)
            .map(|a| (0..p).map(|b| cov_c[(a, b)]).collect())
            .collect();
        sol.std_error = (0..p)
            .map(|j| sol.covariance[j][j].max(0.0).sqrt())
            .collect();
        sol.colored_fallback.clear();
        sol.std_error_colored = (0..p)
            .map(|j| {
                let v = cov_c[(j, j)];
                if v >= 0.0 {
                    v.sqrt()
                } else {
                    sol.colored_fallback.push(reg.names[j].clone());
                    sol.std_error[j]
                }
            })
            .collect();
        sol.residuals = e;
        sol.max_lag = max_lag;
        sol.lag_truncated = truncated;
        for (j, name) in reg.names.iter().enumerate() {
            parameters.push(Parameter {
                name: name.clone(),
                equation: eq.name.clone(),
                estimate: sol.theta[j],
                std_error: sol.std_error[j],
                std_error_colored: sol.std_error_colored[j],
            });
        }
        warnings.extend(sol.collinearity_warnings(&eq.name));
        equations.push(EquationFit::from_solution(eq, &sol, n, max_lag));
        solutions.push(sol);
    }
    Ok(Estimates {
        parameters,
        equations,
        warnings,
        airspeed_ref_mps: v0.unwrap_or(f64::NAN),
        solutions,
    })
}
