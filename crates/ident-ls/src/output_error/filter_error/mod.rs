//! Filter error: maximum likelihood with process and measurement noise (Jategaonkar 2015,
//! ch. 5; DLR FVSysID `ml_fem`; Maine and Iliff 1985, NASA RP-1168).
//!
//! Output error assumes that all the misfit is measurement noise; in turbulence the states
//! themselves are driven by a random input and the simulated states drift away from the
//! measured ones, which biases the output-error estimates. Filter error replaces the
//! simulation by a Kalman filter, so the model is corrected towards the measurements at every
//! sample and the residuals are the one-step prediction errors (innovations).
//!
//! # Model
//! The same [`EstimationSpec`] as the linear output error ([`output_error()`](super::output_error()):
//! equations for `alphadot`, `qdot`, `vdot`, the same parameters with the same names and
//! order), `xdot = A(theta) x + B(theta) u`, discretised by the output-error engine's own
//! 4th-order Runge-Kutta step (the input linear between samples by default,
//! [`InputInterpolation`]), which is linear in the state and the two inputs:
//!
//! `x_(k+1) = Phi x_k + G0 u_k + G1 u_(k+1) + F w_k`, `y_k = x_k + v_k` (`C = I`),
//!
//! `w_k`, `v_k` white with unit and `R` covariance, `F` and `R` diagonal (one entry per
//! state). `F` is the standard deviation of the state disturbance *per sample* (a white
//! derivative disturbance of spectral density `s` gives about `sqrt(s dt)`); `R` holds
//! variances. With `F = 0` the filter is the output-error simulation, and filter error is
//! output error with the initial state fixed to the first sample.
//!
//! # Algorithm
//! * Steady-state Kalman filter in FVSysID's form, the innovation covariance
//!   `B = C P C' + R` held: the predicted (a priori) covariance `P` from the discrete
//!   algebraic Riccati equation `P = Phi (P - P C' B^-1 C P) Phi' + F F'` by its recursion
//!   started at `F F'` until the largest change is below `1e-13` of the largest entry (an
//!   error when it does not converge or grows beyond `1e6 B`: the process noise too large),
//!   the gain `K = P C' B^-1`, and `R = B - C P C'` follows. The filter starts each record at
//!   its first measured sample, `x_k|k-1 = Phi x_(k-1) + G0 u_(k-1) + G1 u_k`,
//!   `e_k = y_k - x_k|k-1`, `x_k = x_k|k-1 + K e_k`. All records need one sample interval.
//! * Cost `J = (1/2) sum e' B^-1 e + (N/2) ln det B`, minimised by relaxation (FVSysID):
//!   1. `B = diag((1/N) sum e e')` from the innovations, the filter recomputed with it, `J`;
//!      stop when the relative change of `J` from the previous iteration is below
//!      [`FilterErrorOptions::tolerance`] (not right after an F halving, below);
//!   2. one Gauss-Newton step on the model parameters and the `F` entries with `B` fixed:
//!      sensitivities of the innovations by central differences (so they include the
//!      dependence of the gain on the parameters through the Riccati equation), QR of the
//!      `B^-1/2`-whitened sensitivity matrix (column-scaled, never the normal equations), the
//!      step halved (up to 11 times) until the weighted cost `sum e' B^-1 e` does not rise
//!      (a trial whose Riccati equation fails counts as a rise); no descent left ends the
//!      iteration as converged;
//!   3. `R = diag(B - C P C')` must stay positive. *F compensation*: where
//!      `B_ii - P_ii < 1e-3 B_ii`, `F_i` is scaled by `sqrt((1 - 2e-3) B_ii / P_ii)` (about
//!      the reduction that puts `R_ii` back at `2e-3 B_ii`: the estimate then lies on that
//!      boundary, and a converged fit may stop there); and when the Riccati equation has no
//!      solution with a new `B` (at the start, or after step 1 shrank `B`), every `F` entry
//!      is halved until it has one (at most 40 times; the iteration does not stop on the
//!      tolerance right after such a halving). Both give a warning; the reported
//!      `R_ii` is never below `1e-3 B_ii`.
//! * Start: the output-error estimates ([`output_error()`](super::output_error()), default
//!   options, [`FilterErrorOptions::input_interpolation`]), `R` its residual variances and
//!   `F_i = 0.1 sqrt(R_ii)` unless [`FilterErrorOptions::process_noise_start`] is given.
//!
//! # Uncertainty
//! `std_error` is the Cramer-Rao bound `sqrt(diag(M^-1))` with `M = S' S`, `S` the whitened
//! innovation sensitivities at the solution (the information matrix of a last Gauss-Newton
//! step), over the model parameters and the `F` entries together. The innovations of a
//! correct filter are white, so no coloured-residual correction is made:
//! `std_error_colored` is the same number.
//!
//! Everything is deterministic (no threads, fixed orders). Fixed parameters are not
//! supported (an error; bounds are refused by the start output error). The returned [`Estimates`]
//! carry the equation fits of the innovations (R^2 and RMS of each state's innovations, the
//! condition number of the column-scaled whitened sensitivities; the regressor diagnostics of
//! output error) and the eigenvalues of the identified `A`.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod kalman;

use super::gauss_newton::{gn_step, inverse_information};
use super::problem::{build_problem, state_name, Problem};
use super::{model_eigenvalues, output_error, InputInterpolation, OutputErrorOptions};
use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{reference_airspeed, Estimates, EstimationSpec, Parameter};
use crate::solve::stats;
use faer::Mat;
use kalman::Run;

/// The floor of `R_ii` relative to `B_ii` below which F compensation halves `F_i`.
const R_FLOOR: f64 = 1e-3;

/// Options of [`filter_error`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FilterErrorOptions {
    /// Largest number of Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Convergence: relative change of the cost `J` between iterations.
    pub tolerance: f64,
    /// Input interpolation inside a Runge-Kutta step (of the start output error too).
    pub input_interpolation: InputInterpolation,
    /// Start values of the `F` diagonal, one per state in model order (default
    /// `0.1 sqrt(R_ii)` of the output-error residual variances).
    pub process_noise_start: Option<Vec<f64>>,
}

impl Default for FilterErrorOptions {
    fn default() -> Self {
        FilterErrorOptions {
            max_iterations: 50,
            tolerance: 1e-8,
            input_interpolation: InputInterpolation::Linear,
            process_noise_start: None,
        }
    }
}

/// Everything [`filter_error`] found.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FilterErrorFit {
    /// The estimates, in the shape of [`crate::estimate`] (parameters in the order of output
    /// error).
    pub estimates: Estimates,
    /// State (= output) names, in model order (`alpha`, `q`, `V`).
    pub states: Vec<String>,
    /// The process-noise distribution `F` (diagonal, per state, non-negative): the standard
    /// deviation of the state disturbance per sample.
    pub process_noise: Vec<f64>,
    /// Cramer-Rao standard errors of [`FilterErrorFit::process_noise`].
    pub process_noise_std_errors: Vec<f64>,
    /// Measurement-noise variances `R` (diagonal, per state).
    pub measurement_noise: Vec<f64>,
    /// Innovation covariance `B` (diagonal, per state) at the solution.
    pub innovation_covariance: Vec<f64>,
    /// Steady-state predicted state covariance `P` (row-major, state order).
    pub predicted_covariance: Vec<Vec<f64>>,
    /// Steady-state Kalman gain `K` (row-major, state order).
    pub kalman_gain: Vec<Vec<f64>>,
    /// Innovations of each record from its second sample, `[record][sample][state]`.
    pub innovations: Vec<Vec<Vec<f64>>>,
    /// The cost `J = (1/2) sum e' B^-1 e + (N/2) ln det B` at the solution.
    pub cost: f64,
    /// Gauss-Newton iterations taken.
    pub iterations: usize,
    /// True when the tolerance was met within the iteration limit.
    pub converged: bool,
    /// Cramer-Rao covariance of the model parameters (row-major, parameter order).
    pub covariance: Vec<Vec<f64>>,
}

/// Filter-error maximum-likelihood estimation (see the module documentation).
///
/// Errors: everything [`output_error()`](super::output_error()) refuses, fixed parameters,
/// records of different sample intervals, a Riccati equation that does not converge, a
/// singular innovation covariance, a filter that diverges, parameters the innovations do not
/// depend on or that are not separable.
///
/// ```
/// use ident_ls::output_error::filter_error::{filter_error, FilterErrorOptions};
/// use ident_ls::{EstimationSpec, Manoeuvre, OutputKind, Signal};
/// use std::collections::BTreeMap;
///
/// // A short period alphadot = q - 0.8 alpha - 0.1 de, qdot = -4 alpha - 1.5 q - 6 de,
/// // a doublet, a deterministic "gust" sequence on the pitch rate and a little sensor noise.
/// let (dt, n) = (0.02, 600);
/// let de = |t: f64| if (1.0..2.0).contains(&t) { 0.02 } else if (2.0..3.0).contains(&t) { -0.02 } else { 0.0 };
/// let (mut x, mut s) = ([0.0f64; 2], BTreeMap::<Signal, Vec<f64>>::new());
/// let noise = |i: usize, k: u64| (((i as u64 * 2654435761 + k * 40503) % 1000) as f64 / 1000.0 - 0.5);
/// for i in 0..n {
///     let t = i as f64 * dt;
///     s.entry(Signal::Alpha).or_default().push(x[0] + 2e-4 * noise(i, 1));
///     s.entry(Signal::Q).or_default().push(x[1] + 2e-4 * noise(i, 2));
///     s.entry(Signal::Elevator).or_default().push(de(t));
///     let u = de(t);
///     let xd = [x[1] - 0.8 * x[0] - 0.1 * u, -4.0 * x[0] - 1.5 * x[1] - 6.0 * u];
///     x = [x[0] + dt * xd[0], x[1] + dt * xd[1] + 2e-3 * noise(i, 3)];
/// }
/// let m = Manoeuvre::new("sp", (0..n).map(|i| i as f64 * dt).collect(), s)?;
/// let spec = EstimationSpec::short_period(OutputKind::Alphadot);
/// let fit = filter_error(&[m], &spec, &FilterErrorOptions::default())?;
/// assert_eq!(fit.estimates.parameters[6].name, "M_de");
/// assert!((fit.estimates.get("M_de").unwrap().estimate + 6.0).abs() < 1.0);
/// assert_eq!(fit.process_noise.len(), 2);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
pub fn filter_error(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &FilterErrorOptions,
) -> Result<FilterErrorFit, IdentError> {
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) || opts.max_iterations == 0 {
        return Err(IdentError::Spec(format!(
            "filter error: tolerance {} must be positive and max_iterations {} at least 1",
            opts.tolerance, opts.max_iterations
        )));
    }
    if !spec.parameters.fixed.is_empty() {
        return Err(IdentError::Spec(format!(
            "filter error holds no parameter fixed (fixed: {}); remove them from the model or use the output error",
            spec.parameters.fixed.keys().cloned().collect::<Vec<_>>().join(", ")
        )));
    }
    let oe_opts = OutputErrorOptions {
        input_interpolation: opts.input_interpolation,
        ..Default::default()
    };
    let oe = output_error(manoeuvres, spec, &oe_opts)?;
    let manoeuvres = &*crate::data::with_derived(manoeuvres, &spec.derived, &spec.differentiation)?;
    let prob = build_problem(
        manoeuvres,
        spec,
        &oe_opts,
        super::problem::Coupling::Coupled,
    )?;
    let dt = prob.records[0].dt;
    for (m, rec) in manoeuvres.iter().zip(&prob.records) {
        if (rec.dt - dt).abs() > 1e-6 * dt {
            return Err(IdentError::Spec(format!(
                "filter error: the manoeuvres need one sample interval (one steady-state filter); `{}` has {} s, `{}` {dt} s",
                m.name, rec.dt, manoeuvres[0].name
            )));
        }
    }
    let nx = prob.model.nx;
    let pm = prob.names.len();
    let theta0: Vec<f64> = prob
        .names
        .iter()
        .map(|n| oe.estimates.get(n).map(|p| p.estimate).unwrap_or(0.0))
        .collect();
    let r0: Vec<f64> = (0..nx).map(|i| oe.noise_covariance[i][i]).collect();
    let f0 = match &opts.process_noise_start {
        Some(f) if f.len() == nx && f.iter().all(|v| v.is_finite()) => f.clone(),
        Some(f) => {
            return Err(IdentError::Spec(format!(
            "filter error: process_noise_start needs {nx} finite values (one per state), got {f:?}"
        )))
        }
        None => r0.iter().map(|r| 0.1 * r.sqrt()).collect(),
    };
    let mut names = prob.names.clone();
    for s in &prob.states {
        names.push(format!("F_{}", state_name(*s)));
    }
    let nt: usize = prob.records.iter().map(|r| r.n - 1).sum();
    if nt * nx <= names.len() {
        return Err(IdentError::TooFewSamples {
            equation: "filter error".into(),
            samples: nt * nx,
            regressors: names,
        });
    }
    let relaxed = relax(&prob, opts, theta0, f0, r0, &names)?;
    // Uncertainty at the solution.
    let w = whitening(&relaxed.b)?;
    let s = sensitivities(&prob, opts, &relaxed.p, &relaxed.b, nx)?;
    let jm = whitened(&s, &w, nx);
    let rw: Vec<f64> = whiten_residuals(&relaxed.run.e, &w, nx);
    let (_, cond) = gn_step(&jm, &rw, &names)?;
    let cov = inverse_information(&jm, &names)?;
    assemble(
        manoeuvres,
        spec,
        &prob,
        oe.estimates,
        relaxed,
        cov,
        cond,
        pm,
    )
}

/// Where the relaxation stopped.
struct Relaxed {
    /// Model parameters, then the `F` entries.
    p: Vec<f64>,
    /// Measurement-noise variances `B - C P C'`.
    r: Vec<f64>,
    /// Innovation covariance (diagonal) at `p`.
    b: Vec<f64>,
    /// The filter at `p`.
    run: Run,
    cost: f64,
    iterations: usize,
    converged: bool,
    warnings: Vec<String>,
}

fn numerical(m: String) -> IdentError {
    IdentError::Numerical(format!("filter error: {m}"))
}

fn evaluate(
    prob: &Problem,
    opts: &FilterErrorOptions,
    p: &[f64],
    b: &[f64],
    nx: usize,
) -> Result<Run, String> {
    let pm = p.len() - nx;
    kalman::run(prob, &p[..pm], &p[pm..], b, opts.input_interpolation)
}

/// Diagonal innovation covariance `(1/N) sum e e'`.
fn innovation_covariance(e: &[f64], nx: usize) -> Vec<f64> {
    let n = e.len() / nx;
    (0..nx)
        .map(|j| (0..n).map(|k| e[k * nx + j] * e[k * nx + j]).sum::<f64>() / n as f64)
        .collect()
}

/// `J = (1/2) sum e' B^-1 e + (N/2) ln det B` for a diagonal `B`.
fn cost(e: &[f64], b: &[f64]) -> f64 {
    let nx = b.len();
    let n = e.len() / nx;
    let q: f64 = (0..n)
        .map(|k| (0..nx).map(|j| e[k * nx + j].powi(2) / b[j]).sum::<f64>())
        .sum();
    0.5 * q + 0.5 * n as f64 * b.iter().map(|v| v.ln()).sum::<f64>()
}

/// `B^-1/2` for a diagonal `B` (an error when an entry is not positive).
fn whitening(b: &[f64]) -> Result<Vec<f64>, IdentError> {
    if let Some((i, v)) = b
        .iter()
        .enumerate()
        .find(|(_, v)| !(**v > 0.0 && v.is_finite()))
    {
        return Err(numerical(format!(
            "the innovation covariance B is singular: its entry {} is {v} (an output the filter fits exactly, or a constant measurement)",
            i + 1
        )));
    }
    Ok(b.iter().map(|v| 1.0 / v.sqrt()).collect())
}

fn whiten_residuals(e: &[f64], w: &[f64], nx: usize) -> Vec<f64> {
    e.iter().enumerate().map(|(i, v)| v * w[i % nx]).collect()
}

/// Sensitivities of the predicted outputs `d x_k|k-1 / d p = -d e_k / d p` by central
/// differences, row-major `(N nx) x np`.
fn sensitivities(
    prob: &Problem,
    opts: &FilterErrorOptions,
    p: &[f64],
    b: &[f64],
    nx: usize,
) -> Result<Vec<Vec<f64>>, IdentError> {
    let mut cols = Vec::with_capacity(p.len());
    let mut q = p.to_vec();
    for j in 0..p.len() {
        let d = 1e-6 * p[j].abs().max(1e-3);
        q[j] = p[j] + d;
        let ep = evaluate(prob, opts, &q, b, nx).map_err(numerical)?.e;
        q[j] = p[j] - d;
        let em = evaluate(prob, opts, &q, b, nx).map_err(numerical)?.e;
        q[j] = p[j];
        cols.push(
            ep.iter()
                .zip(&em)
                .map(|(a, b)| -(a - b) / (2.0 * d))
                .collect(),
        );
    }
    Ok(cols)
}

fn whitened(cols: &[Vec<f64>], w: &[f64], nx: usize) -> Mat<f64> {
    let m = cols[0].len();
    Mat::<f64>::from_fn(m, cols.len(), |i, c| cols[c][i] * w[i % nx])
}

/// The relaxation of the module documentation.
fn relax(
    prob: &Problem,
    opts: &FilterErrorOptions,
    theta: Vec<f64>,
    f: Vec<f64>,
    b0: Vec<f64>,
    names: &[String],
) -> Result<Relaxed, IdentError> {
    let nx = prob.model.nx;
    let pm = theta.len();
    let mut p = theta;
    p.extend(f);
    let mut b = b0;
    let mut run = evaluate(prob, opts, &p, &b, nx).map_err(|m| {
        numerical(format!(
            "at the start values (the output-error estimates): {m}"
        ))
    })?;
    let mut j = f64::NAN;
    let mut iterations = 0;
    let mut converged = false;
    let mut compensated = false;
    let mut boundary = 0;
    let mut warnings = Vec::new();
    loop {
        // (1) B from the innovations, the filter with it.
        b = innovation_covariance(&run.e, nx);
        whitening(&b)?;
        let halved;
        (run, halved) = compensate(prob, opts, &mut p, &b, nx)?;
        if halved > 0 {
            compensated = true;
            warnings.push(format!(
                "filter error: F compensation in iteration {iterations} (no Riccati solution with the new B: F halved {halved} times)"
            ));
        }
        let j_new = cost(&run.e, &b);
        if !j_new.is_finite() {
            return Err(numerical(format!(
                "the cost diverged in iteration {iterations}"
            )));
        }
        let rel = (j - j_new).abs() / j.abs().max(1.0);
        j = j_new;
        if rel < opts.tolerance && !compensated {
            converged = true;
            break;
        }
        if iterations == opts.max_iterations {
            break;
        }
        iterations += 1;
        // (2) Gauss-Newton with B fixed.
        let w = whitening(&b)?;
        let s = sensitivities(prob, opts, &p, &b, nx)?;
        let jm = whitened(&s, &w, nx);
        let rw = whiten_residuals(&run.e, &w, nx);
        let (step, _) = gn_step(&jm, &rw, names)?;
        let c0 = weighted(&run.e, &b);
        let mut lambda = 1.0;
        let mut accepted = None;
        for _ in 0..12 {
            let trial: Vec<f64> = p.iter().zip(&step).map(|(a, d)| a + lambda * d).collect();
            if let Ok(t) = evaluate(prob, opts, &trial, &b, nx) {
                if weighted(&t.e, &b) <= c0 {
                    accepted = Some((trial, t));
                    break;
                }
            }
            lambda *= 0.5;
        }
        let Some((p_new, run_new)) = accepted else {
            // No descent along the Gauss-Newton direction: at the minimum to rounding.
            converged = true;
            break;
        };
        p = p_new;
        run = run_new;
        // (3) R = B - C P C' must stay positive: F compensation.
        compensated = false;
        let mut scaled = false;
        for i in 0..nx {
            let pii = run.p[i * nx + i];
            if b[i] - pii < R_FLOOR * b[i] {
                p[pm + i] *= ((1.0 - 2.0 * R_FLOOR) * b[i] / pii).sqrt();
                scaled = true;
            }
        }
        if scaled {
            boundary += 1;
            run = evaluate(prob, opts, &p, &b, nx).map_err(numerical)?;
        }
    }
    if boundary > 0 {
        warnings.push(format!(
            "filter error: F compensation in {boundary} of {iterations} iterations (C P C' reached the innovation variance B of a state, R would be negative: F reduced there, the estimate lies on R_ii = {R_FLOOR:e} B_ii)"
        ));
    }
    for v in &mut p[pm..] {
        *v = v.abs();
    }
    let r = (0..nx)
        .map(|i| (b[i] - run.p[i * nx + i]).max(R_FLOOR * b[i]))
        .collect();
    Ok(Relaxed {
        p,
        r,
        b,
        run,
        cost: j,
        iterations,
        converged,
        warnings,
    })
}

/// The filter at `p` with `B` fixed; while its Riccati equation has no solution, every `F`
/// entry is halved (F compensation, at most 40 times). Returns the filter and the halvings.
fn compensate(
    prob: &Problem,
    opts: &FilterErrorOptions,
    p: &mut [f64],
    b: &[f64],
    nx: usize,
) -> Result<(Run, usize), IdentError> {
    let pm = p.len() - nx;
    let mut halved = 0;
    loop {
        match evaluate(prob, opts, p, b, nx) {
            Ok(r) => return Ok((r, halved)),
            Err(m) if halved < 40 => {
                let _ = m;
                p[pm..].iter_mut().for_each(|v| *v *= 0.5);
                halved += 1;
            }
            Err(m) => return Err(numerical(m)),
        }
    }
}

/// `sum e' B^-1 e`.
fn weighted(e: &[f64], b: &[f64]) -> f64 {
    let nx = b.len();
    e.iter()
        .enumerate()
        .map(|(i, v)| v * v / b[i % nx])
        .sum::<f64>()
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    prob: &Problem,
    oe: Estimates,
    relaxed: Relaxed,
    cov: Mat<f64>,
    cond: f64,
    pm: usize,
) -> Result<FilterErrorFit, IdentError> {
    let nx = prob.model.nx;
    let se: Vec<f64> = (0..cov.nrows())
        .map(|j| cov[(j, j)].max(0.0).sqrt())
        .collect();
    let parameters = (0..pm)
        .map(|j| Parameter {
            name: prob.names[j].clone(),
            equation: prob.equations[j].clone(),
            estimate: relaxed.p[j],
            std_error: se[j],
            std_error_colored: se[j],
            fixed: false,
        })
        .collect();
    let e = &relaxed.run.e;
    let nt = e.len() / nx;
    let mut equations = oe.equations.clone();
    for (row, fit) in equations.iter_mut().enumerate() {
        let (mut sse, mut sy, mut syy) = (0.0, 0.0, 0.0);
        let mut off = 0;
        for rec in &prob.records {
            for i in 1..rec.n {
                let ev = e[(off + i - 1) * nx + row];
                let yv = rec.y[i * nx + row];
                sse += ev * ev;
                sy += yv;
                syy += yv * yv;
            }
            off += rec.n - 1;
        }
        let sst = syy - sy * sy / nt as f64;
        fit.samples = nt;
        fit.r_squared = if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN };
        fit.residual_rms = (sse / nt as f64).sqrt();
        fit.condition_number = cond;
        fit.max_lag = 0;
    }
    // Measured against the filter's one-step prediction `y - e`; each record's first sample,
    // where the filter starts from the measurement, predicts the measurement.
    let output_fits = equations
        .iter()
        .zip(&prob.states)
        .enumerate()
        .map(|(row, (eq, s))| {
            let (mut measured, mut model) = (Vec::new(), Vec::new());
            let mut off = 0;
            for rec in &prob.records {
                for i in 0..rec.n {
                    let y = rec.y[i * nx + row];
                    measured.push(y);
                    model.push(if i == 0 {
                        y
                    } else {
                        y - e[(off + i - 1) * nx + row]
                    });
                }
                off += rec.n - 1;
            }
            crate::model::OutputFit {
                equation: eq.name.clone(),
                output: state_name(*s).to_string(),
                measured,
                model,
                one_step_prediction: true,
            }
        })
        .collect();
    let mut warnings = relaxed.warnings.clone();
    if !relaxed.converged {
        warnings.push(format!(
            "filter error: not converged in {} iterations (relative change of the cost above the tolerance)",
            relaxed.iterations
        ));
    }
    let eigenvalues = model_eigenvalues(&prob.model, &relaxed.p[..pm]);
    let rows = |v: &[f64]| -> Vec<Vec<f64>> {
        (0..nx).map(|i| v[i * nx..(i + 1) * nx].to_vec()).collect()
    };
    let mut innovations = Vec::new();
    let mut off = 0;
    for rec in &prob.records {
        innovations.push(
            (0..rec.n - 1)
                .map(|k| e[(off + k) * nx..(off + k + 1) * nx].to_vec())
                .collect(),
        );
        off += rec.n - 1;
    }
    Ok(FilterErrorFit {
        estimates: Estimates {
            parameters,
            equations,
            warnings,
            airspeed_ref_mps: reference_airspeed(manoeuvres, spec).unwrap_or(f64::NAN),
            solutions: Vec::new(),
            band_rad_s: None,
            eigenvalues: eigenvalues.iter().map(|&(re, im)| [re, im]).collect(),
            structure: Vec::new(),
            derivatives: Vec::new(),
            output_fits,
        },
        states: prob
            .states
            .iter()
            .map(|s| state_name(*s).to_string())
            .collect(),
        process_noise: relaxed.p[pm..].to_vec(),
        process_noise_std_errors: se[pm..].to_vec(),
        measurement_noise: relaxed.r.clone(),
        innovation_covariance: relaxed.b.clone(),
        predicted_covariance: rows(&relaxed.run.p),
        kalman_gain: rows(&relaxed.run.k),
        innovations,
        cost: relaxed.cost,
        iterations: relaxed.iterations,
        converged: relaxed.converged,
        covariance: stats::mat_to_rows(cov.get(..pm, ..pm)),
    })
}
