//! Instrumental variables with the loaded excitation: equation error that the closed loop
//! does not bias.
//!
//! In closed loop the elevator carries back the sensor noise of the fed-back signals, so the
//! measured regressors (alpha, q, elevator) are correlated with their own errors and equation
//! error is biased. The loaded excitation (the signal the flight-test system injects) is
//! known exactly and uncorrelated with that noise; so are its lagged copies. They are the
//! instruments: `Z = [1, u(t), u(t - d), u(t - 2d), ..., u(t - L)]` (one lag block per instrument signal), stacked over manoeuvres
//! (samples before a record's start take its first value). `u` is a signal of each
//! manoeuvre like any other, chosen by [`IvOptions::instruments`] (several signals give one lag block each; by default
//! [`Signal::Loaded`], the loaded excitation). This is two-stage least squares (Morelli &
//! Klein, *Aircraft System Identification*, sec. 5.5):
//!
//! 1. project the regressors onto the instrument space, `H_hat = Q Q' H` with `Q` the thin
//!    QR factor of (the column-scaled) `Z`: the part of every regressor that the excitation
//!    explains (its response through the closed loop, fitted as an FIR model);
//! 2. solve `z = H_hat theta` by QR ([`crate::least_squares_segments`]); no normal equations.
//!
//! Residuals are `z - H theta` with the measured `H`, and the statistics are the shared tail
//! of [`crate::solve`] applied to them; `std_error` is
//! `sqrt(diag(s^2 (H_hat' H_hat)^-1))` and `std_error_colored` Morelli's coloured-residual
//! form `(H_hat'H_hat)^-1 [sum_i sum_j h_hat_i R(i-j) h_hat_j'] (H_hat'H_hat)^-1` (same lag
//! rule as [`crate::solve`]). The condition number, VIFs and correlations reported are those
//! of `H_hat`: the excitation must move the regressors independently.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{build_regression, EquationFit, Estimates, EstimationSpec};
use crate::solve::{finish, qr_solve, residuals_of, stats, LsSolution, ResidualModel};
use crate::units::Signal;
use faer::Mat;

/// Options of [`estimate_iv`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct IvOptions {
    /// The signals of each manoeuvre (by name: canonical or the user's own, such as a pilot
    /// input `pilot`) whose lagged copies are the instruments; empty: the loaded excitation,
    /// [`Signal::Loaded`] (the default).
    pub instruments: Vec<String>,
    /// Longest instrument lag, s.
    pub max_lag_s: f64,
    /// Spacing of the instrument lags, s (rounded to whole samples, at least one).
    pub lag_step_s: f64,
}

impl Default for IvOptions {
    fn default() -> Self {
        IvOptions {
            instruments: Vec::new(),
            max_lag_s: 3.0,
            lag_step_s: 0.1,
        }
    }
}

/// The instrument matrix of one manoeuvre (`n x (1 + k lags)` for `k` instrument signals),
/// see the module documentation.
pub(crate) fn instruments(
    signals: &[&[f64]],
    dt_s: f64,
    opts: &IvOptions,
) -> Result<Mat<f64>, IdentError> {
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
    let n = signals.first().map_or(0, |s| s.len());
    let nl = lags.len();
    Ok(Mat::<f64>::from_fn(n, 1 + nl * signals.len(), |i, c| {
        if c == 0 {
            1.0
        } else {
            let (k, l) = ((c - 1) / nl, lags[(c - 1) % nl]);
            signals[k][i.saturating_sub(l)]
        }
    }))
}

/// Instrumental-variable estimation of every equation of `spec`, the instruments built from
/// the signals `opts.instruments` of every manoeuvre (by default the loaded excitation,
/// [`Signal::Loaded`], rad).
///
/// Errors: a manoeuvre without the instrument signal, or with a constant one; too few
/// samples for the instruments; fewer instruments than parameters; manoeuvres with
/// different sample intervals; and the errors of [`crate::least_squares_segments`] on `H_hat`.
///
/// ```
/// use ident_ls::iv::{estimate_iv, IvOptions};
/// use ident_ls::{EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
/// use std::collections::BTreeMap;
///
/// // qdot = -4 alpha - 6 de with alpha and de driven by the loaded excitation u (here
/// // open loop and noise-free, so IV recovers the derivatives exactly).
/// let t: Vec<f64> = (0..600).map(|i| i as f64 * 0.02).collect();
/// let u: Vec<f64> = t.iter().map(|t| 0.02 * ((0.8 * t).sin() + (2.1 * t).sin())).collect();
/// let alpha: Vec<f64> = (0..u.len()).map(|i| 0.5 * u[i.saturating_sub(10)]).collect();
/// let qdot: Vec<f64> = alpha.iter().zip(&u).map(|(a, d)| -4.0 * a - 6.0 * d).collect();
/// let signals = BTreeMap::from([
///     (Signal::Alpha, alpha),
///     (Signal::Elevator, u.clone()),
///     (Signal::Qdot, qdot),
///     (Signal::Loaded, u),
/// ]);
/// let m = Manoeuvre::new("example", t, signals)?;
/// let spec = EstimationSpec {
///     equations: vec![EquationSpec {
///         name: "M".into(),
///         output: OutputKind::Qdot,
///         regressors: vec![Regressor::Alpha, Regressor::Elevator, Regressor::Bias],
///     }],
///     airspeed_ref_mps: None,
///     aircraft: None,
///     differentiation: Default::default(),
///     ..Default::default()
/// };
/// let est = estimate_iv(&[m], &spec, &IvOptions::default())?;
/// assert!((est.get("M_alpha").unwrap().estimate + 4.0).abs() < 1e-6);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
pub fn estimate_iv(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &IvOptions,
) -> Result<Estimates, IdentError> {
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to estimate from".into()));
    }
    crate::model::check_spec(spec)?;
    let manoeuvres = &*crate::data::equation_error_records(manoeuvres, spec)?;
    let names: Vec<String> = if opts.instruments.is_empty() {
        vec![Signal::Loaded.name().to_string()]
    } else {
        opts.instruments.clone()
    };
    let mut per: Vec<Vec<&[f64]>> = vec![Vec::new(); manoeuvres.len()];
    for name in &names {
        for (k, l) in instrument_signals(manoeuvres, name)?
            .into_iter()
            .enumerate()
        {
            per[k].push(l);
        }
    }
    // Instruments, stacked.
    let blocks: Vec<Mat<f64>> = manoeuvres
        .iter()
        .zip(&per)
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
        let free = build_regression(manoeuvres, spec, eq)?.without_fixed(&spec.parameters.fixed);
        let reg = &free.regression;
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
        let sol = two_stage(&hhat, &reg.h, &reg.z, &reg.names, &reg.segments, &eq.name)?;
        let n = sol.samples;
        let max_lag = sol.max_lag;
        parameters.extend(free.parameters(&eq.name, &sol));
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
        band_rad_s: None,
        eigenvalues: Vec::new(),
        structure: Vec::new(),
        derivatives: Vec::new(),
        output_fits: Vec::new(),
    })
}

/// The second stage: `z = H_hat theta` solved by QR, then the shared statistics tail with the
/// residuals `z - H theta` of the measured regressors (the coloured sum about `H_hat`).
fn two_stage(
    hhat: &Mat<f64>,
    h: &Mat<f64>,
    z: &[f64],
    names: &[String],
    segments: &[usize],
    equation: &str,
) -> Result<LsSolution, IdentError> {
    let qr = qr_solve(hhat.as_ref(), z, names, segments, equation)?;
    let measured: Vec<Vec<f64>> = (0..h.ncols())
        .map(|c| (0..h.nrows()).map(|r| h[(r, c)]).collect())
        .collect();
    let e = residuals_of(z, &measured, &qr.theta);
    let rss = stats::sum_of_squares(&e);
    Ok(finish(
        names,
        z,
        qr,
        e,
        rss,
        segments,
        ResidualModel::ColoredUnscaled,
    ))
}

/// The instrument signal of every manoeuvre, checked: present, finite and not constant.
fn instrument_signals<'a>(
    manoeuvres: &'a [Manoeuvre],
    column: &str,
) -> Result<Vec<&'a [f64]>, IdentError> {
    let mut out = Vec::with_capacity(manoeuvres.len());
    for m in manoeuvres {
        let l = m.column(column).ok_or_else(|| {
            IdentError::data(
                &m.name,
                Some(column),
                None,
                None,
                format!("IV needs the instrument signal `{column}` (the loaded excitation by default), which the manoeuvre does not have"),
            )
        })?;
        if l.len() != m.len() {
            return Err(IdentError::data(
                &m.name,
                Some(column),
                None,
                None,
                format!(
                    "the instrument has {} samples, the manoeuvre {}",
                    l.len(),
                    m.len()
                ),
            ));
        }
        if let Some(i) = l.iter().position(|v| !v.is_finite()) {
            return Err(IdentError::data(
                &m.name,
                Some(column),
                Some(i + 1),
                None,
                "instrument value is not a finite number",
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
                Some(column),
                None,
                None,
                "the instrument is constant: it cannot serve as an instrument",
            ));
        }
        out.push(l);
    }
    Ok(out)
}
