//! Output-error maximum likelihood (Jategaonkar 2015, ch. 4; DLR FVSysID `ml_oem`).
//!
//! The equations of an [`EstimationSpec`] whose outputs are state derivatives define a linear
//! model that is *integrated*: `alphadot` integrates the state alpha (its regression form is
//! `alphadot - q = ...`, so the model row is `alphadot = q + Z_alpha alpha + Z_q q + ...`,
//! i.e. `A[alpha][q] = 1 + Z_q`), `qdot` the state q, and `vdot` the state `V - V0`.
//! A regressor that is one of those states uses the simulated state; every other regressor
//! (elevator, theta, bias, airspeed in a two-state model, ...) is a measured input.
//! The outputs are the states themselves (alpha, q, `V - V0`), compared with their
//! measurements.
//!
//! * Simulation: 4th-order Runge-Kutta, the input `u_k` at the start of a step, the step
//!   average `(u_k + u_k+1) / 2` at mid-step and `u_k+1` at the end
//!   ([`InputInterpolation::Linear`], the default, FVSysID's convention), or the average held
//!   over the whole step ([`InputInterpolation::StepAverage`]).
//! * Cost: `det(R)` with `R = (1/N) sum e e'` the output-error covariance (maximum likelihood
//!   with unknown measurement noise), by relaxation: one Gauss-Newton step on the parameters
//!   with `R` fixed (weighted least squares by QR of the whitened sensitivities, with step
//!   halving when the weighted cost does not fall), then `R` from the new residuals; until the
//!   relative change of `det(R)` is below the tolerance. [`NoiseCovariance::Diagonal`] (the
//!   default, FVSysID's) keeps only the diagonal of `R`; [`NoiseCovariance::Full`] all of it.
//!
//! On the ATTAS records (tests/data/attas) the defaults with the manoeuvres joined reproduce
//! the published output-error estimates (Jategaonkar 2015, test case 11) to 0.2 % or better;
//! the full `R` or the step-held input move Z_0, Z_q, Z_de by 1-4 % (see docs/methods.md).
//! * Sensitivities: central differences ([`Sensitivities::CentralDifference`]) or analytic
//!   ([`Sensitivities::Analytic`]: the forward sensitivity equations
//!   `dS/dt = A S + df/dtheta` integrated by the same Runge-Kutta stages, which is the exact
//!   derivative of the discrete simulation).
//! * Start: the equation-error estimates ([`crate::estimate`]) unless [`OutputErrorOptions::start`]
//!   gives values.
//! * Initial states: fixed to the first measured sample ([`InitialState::FirstSample`]) or
//!   estimated per record ([`InitialState::Estimated`]).
//! * Several manoeuvres: each is its own record (own initial state), or they are joined end
//!   to end into one record started once ([`OutputErrorOptions::join_manoeuvres`]).
//!
//! # Uncertainty
//! `std_error` is the Cramer-Rao bound `sqrt(diag(M^-1))`, `M = sum_k S_k' R^-1 S_k`
//! (`S_k` the output sensitivities at sample k). `std_error_colored` is Morelli and Klein's
//! (1997) correction for coloured residuals applied to the output-error sensitivities:
//! `Cov = M^-1 [sum_i sum_j S_i' R^-1 Ree(j - i) R^-1 S_j] M^-1` with
//! `Ree(k) = (1/N) sum_t e_t e_(t+k)'` the residual auto/cross-covariance, pairs within one
//! record only and the lag sum truncated as in [`crate::solve`] (the largest lag any output
//! channel needs). On white residuals both agree.
//!
//! The returned [`Estimates`] has the same parameters (names, order) as equation error, its
//! [`EquationFit`]s describe the output fit (R^2 and RMS of each state output; the condition
//! number is that of the column-scaled whitened sensitivity matrix; VIFs and correlations are
//! those of the measured regressors, as in equation error), and `solutions` is empty.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{
    estimate, reference_airspeed, EquationFit, EquationSpec, Estimates, EstimationSpec, OutputKind,
    Parameter, Regressor,
};
use crate::solve::residual_autocovariance;
use crate::units::Signal;
use faer::linalg::solvers::SolveLstsq;
use faer::{Mat, Par};
use serde::Serialize;

/// How the initial state of each record is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub enum InitialState {
    /// Fixed to the first measured sample of the record.
    #[default]
    FirstSample,
    /// Estimated (started from the first measured sample).
    Estimated,
}

/// Output-error (measurement-noise) covariance model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub enum NoiseCovariance {
    /// The full sample covariance of the output errors.
    Full,
    /// Its diagonal only (uncorrelated sensor noise; FVSysID's convention, the default).
    #[default]
    Diagonal,
}

/// How the measured input enters a Runge-Kutta step from sample k to k+1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub enum InputInterpolation {
    /// `(u_k + u_k+1) / 2` held over the whole step (all four stages).
    StepAverage,
    /// `u_k` at the start of the step, the average `(u_k + u_k+1) / 2` at mid-step (both
    /// middle stages), `u_k+1` at the end (FVSysID's convention, the default).
    #[default]
    Linear,
}

/// How the output sensitivities are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub enum Sensitivities {
    /// Forward sensitivity equations integrated with the model (exact for the discrete model).
    #[default]
    Analytic,
    /// Central differences (two simulations per parameter).
    CentralDifference,
}

/// Options of [`output_error`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputErrorOptions {
    /// Initial-state handling.
    pub initial_state: InitialState,
    /// Join the manoeuvres end to end into one record started once (they must share the
    /// sample interval).
    pub join_manoeuvres: bool,
    /// Noise-covariance model.
    pub noise_covariance: NoiseCovariance,
    /// Input interpolation inside a Runge-Kutta step.
    pub input_interpolation: InputInterpolation,
    /// Sensitivity computation.
    pub sensitivities: Sensitivities,
    /// Largest number of Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Convergence: relative change of `det(R)` between iterations.
    pub tolerance: f64,
    /// Start values by parameter name (those not given come from equation error).
    pub start: Vec<(String, f64)>,
}

impl Default for OutputErrorOptions {
    fn default() -> Self {
        OutputErrorOptions {
            initial_state: InitialState::FirstSample,
            join_manoeuvres: false,
            noise_covariance: NoiseCovariance::Diagonal,
            input_interpolation: InputInterpolation::Linear,
            sensitivities: Sensitivities::Analytic,
            max_iterations: 50,
            tolerance: 1e-10,
            start: Vec::new(),
        }
    }
}

/// Everything [`output_error`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputErrorFit {
    /// The estimates, in the shape of [`crate::estimate`].
    pub estimates: Estimates,
    /// State (= output) names, in model order (`alpha`, `q`, `V`).
    pub states: Vec<String>,
    /// Gauss-Newton iterations taken.
    pub iterations: usize,
    /// True when the tolerance was met within the iteration limit.
    pub converged: bool,
    /// `det(R)` at the solution.
    pub det_r: f64,
    /// Output-error covariance `R` at the solution (row-major, state order).
    pub noise_covariance: Vec<Vec<f64>>,
    /// Initial state of each record (state order).
    pub initial_states: Vec<Vec<f64>>,
    /// Cramer-Rao standard errors of the estimated initial states (empty when fixed).
    pub initial_state_std_errors: Vec<Vec<f64>>,
    /// Simulated outputs of each record, `[record][sample][state]`.
    pub simulated: Vec<Vec<Vec<f64>>>,
    /// Cramer-Rao covariance of the model parameters (row-major, parameter order).
    pub covariance: Vec<Vec<f64>>,
    /// Coloured-residual covariance of the model parameters.
    pub covariance_colored: Vec<Vec<f64>>,
}

/// A model term: parameter `param` multiplies `source` in the derivative of state `row`.
#[derive(Debug, Clone, Copy)]
struct Term {
    row: usize,
    source: Source,
}

#[derive(Debug, Clone, Copy)]
enum Source {
    State(usize),
    Input(usize),
}

/// The linear model `xdot = A x + B u` with `A`, `B` affine in the parameters.
#[derive(Debug, Clone)]
struct Model {
    nx: usize,
    nu: usize,
    terms: Vec<Term>,
    /// Fixed entries of A: (row, col, value).
    fixed_a: Vec<(usize, usize, f64)>,
    /// Fixed entries of B: (row, input, value).
    fixed_b: Vec<(usize, usize, f64)>,
}

impl Model {
    fn matrices(&self, theta: &[f64], a: &mut [f64], b: &mut [f64]) {
        a.iter_mut().for_each(|v| *v = 0.0);
        b.iter_mut().for_each(|v| *v = 0.0);
        for &(r, c, v) in &self.fixed_a {
            a[r * self.nx + c] += v;
        }
        for &(r, c, v) in &self.fixed_b {
            b[r * self.nu + c] += v;
        }
        for (t, th) in self.terms.iter().zip(theta) {
            match t.source {
                Source::State(c) => a[t.row * self.nx + c] += th,
                Source::Input(c) => b[t.row * self.nu + c] += th,
            }
        }
    }
}

/// One record to simulate.
#[derive(Debug, Clone)]
struct Record {
    n: usize,
    dt: f64,
    /// Inputs, row-major n x nu.
    u: Vec<f64>,
    /// Measured outputs (states), row-major n x nx.
    y: Vec<f64>,
}

fn state_of(output: OutputKind) -> Option<Signal> {
    match output {
        OutputKind::Alphadot => Some(Signal::Alpha),
        OutputKind::Qdot => Some(Signal::Q),
        OutputKind::Vdot => Some(Signal::Airspeed),
        _ => None,
    }
}

fn regressor_state(r: Regressor) -> Option<Signal> {
    match r {
        Regressor::Alpha => Some(Signal::Alpha),
        Regressor::Q => Some(Signal::Q),
        Regressor::Airspeed => Some(Signal::Airspeed),
        _ => None,
    }
}

fn state_name(s: Signal) -> &'static str {
    match s {
        Signal::Alpha => "alpha",
        Signal::Q => "q",
        _ => "V",
    }
}

/// The measured value of a regressor at every sample of `m`.
fn regressor_series(
    m: &Manoeuvre,
    r: Regressor,
    eq: &EquationSpec,
    v0: f64,
    spec: &EstimationSpec,
) -> Result<Vec<f64>, IdentError> {
    let get = |s: Signal| -> Result<&[f64], IdentError> {
        m.signal(s).ok_or_else(|| IdentError::MissingSignal {
            equation: eq.name.clone(),
            manoeuvre: m.name.clone(),
            signal: s.name().to_string(),
            needed_for: format!("regressor {} (output error)", r.short_name()),
        })
    };
    Ok(match r {
        Regressor::Bias => vec![1.0; m.len()],
        Regressor::Airspeed => get(Signal::Airspeed)?.iter().map(|v| v - v0).collect(),
        Regressor::Alpha => get(Signal::Alpha)?.to_vec(),
        Regressor::Q => get(Signal::Q)?.to_vec(),
        Regressor::Theta => get(Signal::Theta)?.to_vec(),
        Regressor::Elevator => get(Signal::Elevator)?.to_vec(),
        Regressor::QHat => {
            let c = spec.aircraft.map(|a| a.mean_chord_m).ok_or_else(|| {
                IdentError::Spec(format!(
                    "equation `{}`: regressor qhat needs [aircraft] mean_chord_m",
                    eq.name
                ))
            })?;
            let q = get(Signal::Q)?;
            let v = get(Signal::Airspeed)?;
            let mut out = Vec::with_capacity(m.len());
            for i in 0..m.len() {
                if !(v[i] > 0.0) {
                    return Err(IdentError::data(
                        &m.name,
                        Some("airspeed"),
                        Some(i + 1),
                        None,
                        format!("airspeed {} m/s is not positive (regressor qhat)", v[i]),
                    ));
                }
                out.push(q[i] * c / (2.0 * v[i]));
            }
            out
        }
    })
}

/// Assembled problem: model, records, parameter names.
struct Problem {
    model: Model,
    states: Vec<Signal>,
    records: Vec<Record>,
    names: Vec<String>,
    equations: Vec<String>,
}

fn build_problem(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &OutputErrorOptions,
) -> Result<Problem, IdentError> {
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to estimate from".into()));
    }
    if spec.equations.is_empty() {
        return Err(IdentError::Spec("no equations to estimate".into()));
    }
    let mut states = Vec::new();
    for eq in &spec.equations {
        let s = state_of(eq.output).ok_or_else(|| {
            IdentError::Spec(format!(
                "output error integrates state derivatives: equation `{}` has output `{}`; use alphadot, qdot or vdot",
                eq.name, eq.output
            ))
        })?;
        if states.contains(&s) {
            return Err(IdentError::Spec(format!(
                "output error: two equations integrate the state `{}` (equation `{}`)",
                state_name(s),
                eq.name
            )));
        }
        states.push(s);
    }
    let nx = states.len();
    let v0 = reference_airspeed(manoeuvres, spec);
    let needs_v0 = states.contains(&Signal::Airspeed)
        || spec
            .equations
            .iter()
            .any(|e| e.regressors.contains(&Regressor::Airspeed));
    if needs_v0 && v0.is_none() {
        return Err(IdentError::Spec(
            "output error needs the reference airspeed V0: give airspeed_ref_mps or an airspeed signal"
                .into(),
        ));
    }
    let v0v = v0.unwrap_or(f64::NAN);
    // Inputs: (regressor, equation that first used it, for messages).
    let mut inputs: Vec<(Regressor, usize)> = Vec::new();
    let mut terms = Vec::new();
    let mut names = Vec::new();
    let mut eq_of = Vec::new();
    let mut fixed_a = Vec::new();
    let mut fixed_b = Vec::new();
    let input_index = |r: Regressor, e: usize, inputs: &mut Vec<(Regressor, usize)>| -> usize {
        if let Some(i) = inputs.iter().position(|(x, _)| *x == r) {
            i
        } else {
            inputs.push((r, e));
            inputs.len() - 1
        }
    };
    for (row, eq) in spec.equations.iter().enumerate() {
        if eq.regressors.is_empty() {
            return Err(IdentError::Spec(format!(
                "equation `{}` has no regressors",
                eq.name
            )));
        }
        if eq.regressors.contains(&Regressor::QHat) && states.contains(&Signal::Q) {
            return Err(IdentError::Spec(format!(
                "output error: equation `{}` uses qhat while q is an integrated state; use the regressor q",
                eq.name
            )));
        }
        for (r, n) in eq.regressors.iter().zip(eq.parameter_names()) {
            let source = match regressor_state(*r).and_then(|s| states.iter().position(|x| *x == s))
            {
                Some(c) => Source::State(c),
                None => Source::Input(input_index(*r, row, &mut inputs)),
            };
            terms.push(Term { row, source });
            names.push(n);
            eq_of.push(eq.name.clone());
        }
        if eq.output == OutputKind::Alphadot {
            // alphadot = q + (regression): the kinematic 1 on q.
            match states.iter().position(|s| *s == Signal::Q) {
                Some(c) => fixed_a.push((row, c, 1.0)),
                None => {
                    let i = input_index(Regressor::Q, row, &mut inputs);
                    fixed_b.push((row, i, 1.0));
                }
            }
        }
    }
    let nu = inputs.len();
    // Per-manoeuvre series.
    let mut per: Vec<(f64, Vec<f64>, Vec<f64>)> = Vec::new();
    for m in manoeuvres {
        let n = m.len();
        let mut u = vec![0.0; n * nu];
        for (j, (r, e)) in inputs.iter().enumerate() {
            let s = regressor_series(m, *r, &spec.equations[*e], v0v, spec)?;
            for i in 0..n {
                u[i * nu + j] = s[i];
            }
        }
        let mut y = vec![0.0; n * nx];
        for (j, s) in states.iter().enumerate() {
            let v = m.signal(*s).ok_or_else(|| IdentError::MissingSignal {
                equation: spec.equations[j].name.clone(),
                manoeuvre: m.name.clone(),
                signal: s.name().to_string(),
                needed_for: format!("output {} (output error)", state_name(*s)),
            })?;
            let off = if *s == Signal::Airspeed { v0v } else { 0.0 };
            for i in 0..n {
                y[i * nx + j] = v[i] - off;
            }
        }
        per.push((m.dt_s(), u, y));
    }
    let records = if opts.join_manoeuvres {
        let dt = per[0].0;
        for (m, (d, _, _)) in manoeuvres.iter().zip(&per) {
            if (d - dt).abs() > 1e-6 * dt {
                return Err(IdentError::Spec(format!(
                    "output error: joined manoeuvres need one sample interval; `{}` has {d} s, `{}` {dt} s",
                    m.name, manoeuvres[0].name
                )));
            }
        }
        let mut u = Vec::new();
        let mut y = Vec::new();
        let mut n = 0;
        for (m, (_, uu, yy)) in manoeuvres.iter().zip(per) {
            n += m.len();
            u.extend(uu);
            y.extend(yy);
        }
        vec![Record { n, dt, u, y }]
    } else {
        manoeuvres
            .iter()
            .zip(per)
            .map(|(m, (dt, u, y))| Record {
                n: m.len(),
                dt,
                u,
                y,
            })
            .collect()
    };
    Ok(Problem {
        model: Model {
            nx,
            nu,
            terms,
            fixed_a,
            fixed_b,
        },
        states,
        records,
        names,
        equations: eq_of,
    })
}

/// Derivative of the augmented state at one Runge-Kutta stage: `dx = A x + B u`, and when
/// `np > 0` the sensitivities `dS_j = A S_j + e_row(j) src_j` (`S` is `nx x np` row-major by
/// state; initial-state parameters have no forcing).
#[allow(clippy::too_many_arguments)]
#[inline]
fn deriv(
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
struct Work {
    a: Vec<f64>,
    b: Vec<f64>,
    kx: [Vec<f64>; 4],
    ks: [Vec<f64>; 4],
    xt: Vec<f64>,
    st: Vec<f64>,
    us: [Vec<f64>; 3],
}

impl Work {
    fn new(model: &Model, np: usize) -> Self {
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
fn integrate(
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

/// Cholesky factor `L` (lower, row-major) of the `n x n` matrix `r` and `W = L^-1`.
fn whitening(r: &[f64], n: usize) -> Result<Vec<f64>, IdentError> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = r[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if !(s > 0.0) {
                    return Err(IdentError::Numerical(format!(
                        "output error: the output-error covariance is not positive definite (pivot {s:e} for output {i}); an output is fitted exactly or constant"
                    )));
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    let mut w = vec![0.0; n * n];
    for c in 0..n {
        for i in 0..n {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for k in 0..i {
                s -= l[i * n + k] * w[k * n + c];
            }
            w[i * n + c] = s / l[i * n + i];
        }
    }
    Ok(w)
}

fn det(r: &[f64], n: usize) -> f64 {
    let m = Mat::<f64>::from_fn(n, n, |i, j| r[i * n + j]);
    m.determinant()
}

/// The state of the estimation at one parameter vector.
struct Eval {
    /// Simulated outputs, all records stacked (N x nx).
    ysim: Vec<f64>,
    /// Residuals y - ysim.
    e: Vec<f64>,
}

struct Solver<'a> {
    p: &'a Problem,
    opts: &'a OutputErrorOptions,
    pm: usize,
    np: usize,
    work: Work,
    nt: usize,
    y: Vec<f64>,
}

impl<'a> Solver<'a> {
    fn x0_estimated(&self) -> bool {
        self.opts.initial_state == InitialState::Estimated
    }

    fn x0_of(&self, theta: &[f64], r: usize) -> Vec<f64> {
        let nx = self.p.model.nx;
        if self.x0_estimated() {
            theta[self.pm + r * nx..self.pm + (r + 1) * nx].to_vec()
        } else {
            self.p.records[r].y[..nx].to_vec()
        }
    }

    /// Simulates every record; with `sens`, also fills the output sensitivities
    /// (N*nx x np, row-major) analytically.
    fn run(&mut self, theta: &[f64], sens: Option<&mut Vec<f64>>) -> Eval {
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
    fn sensitivities(&mut self, theta: &[f64]) -> Vec<f64> {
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

    /// `R = (1/N) sum e e'` (or its diagonal).
    fn covariance(&self, e: &[f64]) -> Vec<f64> {
        let nx = self.p.model.nx;
        let mut r = vec![0.0; nx * nx];
        for k in 0..self.nt {
            let ek = &e[k * nx..(k + 1) * nx];
            for i in 0..nx {
                for j in 0..nx {
                    r[i * nx + j] += ek[i] * ek[j];
                }
            }
        }
        for v in r.iter_mut() {
            *v /= self.nt as f64;
        }
        if self.opts.noise_covariance == NoiseCovariance::Diagonal {
            for i in 0..nx {
                for j in 0..nx {
                    if i != j {
                        r[i * nx + j] = 0.0;
                    }
                }
            }
        }
        r
    }

    fn weighted_cost(&self, e: &[f64], w: &[f64]) -> f64 {
        let nx = self.p.model.nx;
        let mut c = 0.0;
        for k in 0..self.nt {
            let ek = &e[k * nx..(k + 1) * nx];
            for i in 0..nx {
                let mut s = 0.0;
                for j in 0..=i {
                    s += w[i * nx + j] * ek[j];
                }
                c += s * s;
            }
        }
        c
    }

    /// Whitened sensitivities `W S_k` (N*nx x np) as a matrix, and whitened residuals.
    fn whitened(&self, s: &[f64], e: &[f64], w: &[f64]) -> (Mat<f64>, Vec<f64>) {
        let (nx, np) = (self.p.model.nx, self.np);
        let mut j = Mat::<f64>::zeros(self.nt * nx, np);
        let mut r = vec![0.0; self.nt * nx];
        for k in 0..self.nt {
            for i in 0..nx {
                let row = k * nx + i;
                let mut ri = 0.0;
                for l in 0..=i {
                    let wil = w[i * nx + l];
                    if wil == 0.0 {
                        continue;
                    }
                    ri += wil * e[k * nx + l];
                    let src = &s[(k * nx + l) * np..(k * nx + l + 1) * np];
                    for (p, v) in src.iter().enumerate() {
                        j[(row, p)] += wil * v;
                    }
                }
                r[row] = ri;
            }
        }
        (j, r)
    }
}

/// Column norms of `j` (zero columns are an error naming the parameter).
fn column_norms(j: &Mat<f64>, names: &[String]) -> Result<Vec<f64>, IdentError> {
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
fn gn_step(j: &Mat<f64>, r: &[f64], names: &[String]) -> Result<(Vec<f64>, f64), IdentError> {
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

fn condition(r: &Mat<f64>) -> f64 {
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

/// `(J'J)^-1` by QR of the column-scaled `J` (row-major p x p).
fn inverse_information(j: &Mat<f64>, names: &[String]) -> Result<Mat<f64>, IdentError> {
    let (m, p) = (j.nrows(), j.ncols());
    let norms = column_norms(j, names)?;
    let js = Mat::<f64>::from_fn(m, p, |i, c| j[(i, c)] / norms[c]);
    let qr = js.qr();
    let r = qr.thin_R();
    let mut r_inv = Mat::<f64>::zeros(p, p);
    faer::linalg::triangular_inverse::invert_upper_triangular(r_inv.as_mut(), r, Par::Seq);
    let ps = &r_inv * r_inv.transpose();
    Ok(Mat::<f64>::from_fn(p, p, |a, b| {
        ps[(a, b)] / (norms[a] * norms[b])
    }))
}

/// Output-error estimation with the default options, returning the [`Estimates`] only.
pub fn estimate_output_error(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &OutputErrorOptions,
) -> Result<Estimates, IdentError> {
    output_error(manoeuvres, spec, opts).map(|f| f.estimates)
}

/// Output-error maximum-likelihood estimation (see the module documentation).
///
/// Errors: equations whose output is not a state derivative, two equations for one state,
/// missing signals (naming equation, manoeuvre and signal), too few samples, parameters the
/// outputs do not depend on or that are not separable (collinear sensitivities), or a
/// simulation that diverges.
pub fn output_error(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &OutputErrorOptions,
) -> Result<OutputErrorFit, IdentError> {
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) || opts.max_iterations == 0 {
        return Err(IdentError::Spec(format!(
            "output error: tolerance {} must be positive and max_iterations {} at least 1",
            opts.tolerance, opts.max_iterations
        )));
    }
    let prob = build_problem(manoeuvres, spec, opts)?;
    let nx = prob.model.nx;
    let pm = prob.names.len();
    // Start: equation error, overridden by opts.start.
    let all_given = prob
        .names
        .iter()
        .all(|n| opts.start.iter().any(|(k, _)| k == n));
    for (k, _) in &opts.start {
        if !prob.names.contains(k) {
            return Err(IdentError::Spec(format!(
                "output error: start value for `{k}`, which is not a parameter (parameters: {})",
                prob.names.join(", ")
            )));
        }
    }
    let ls = match estimate(manoeuvres, spec) {
        Ok(e) => Some(e),
        Err(e) if !all_given => return Err(e),
        Err(_) => None,
    };
    let mut theta: Vec<f64> = prob
        .names
        .iter()
        .map(|n| {
            opts.start
                .iter()
                .find(|(k, _)| k == n)
                .map(|(_, v)| *v)
                .or_else(|| ls.as_ref().and_then(|l| l.get(n)).map(|p| p.estimate))
                .unwrap_or(0.0)
        })
        .collect();
    let x0_est = opts.initial_state == InitialState::Estimated;
    let mut all_names = prob.names.clone();
    if x0_est {
        for (r, rec) in prob.records.iter().enumerate() {
            theta.extend_from_slice(&rec.y[..nx]);
            for s in &prob.states {
                all_names.push(format!("x0_{}[{}]", state_name(*s), r + 1));
            }
        }
    }
    let np = theta.len();
    let nt: usize = prob.records.iter().map(|r| r.n).sum();
    if nt * nx <= np {
        return Err(IdentError::TooFewSamples {
            equation: "output error".into(),
            samples: nt * nx,
            regressors: all_names,
        });
    }
    let mut y = Vec::with_capacity(nt * nx);
    for rec in &prob.records {
        y.extend_from_slice(&rec.y);
    }
    let lp = if x0_est { pm + nx } else { pm };
    let mut solver = Solver {
        p: &prob,
        opts,
        pm,
        np,
        work: Work::new(&prob.model, lp),
        nt,
        y,
    };
    let finite = |e: &Eval| e.e.iter().all(|v| v.is_finite());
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
        let (step, _) = gn_step(&jm, &rw, &all_names)?;
        let c0 = solver.weighted_cost(&ev.e, &w);
        let mut lambda = 1.0;
        let mut accepted = None;
        for _ in 0..12 {
            let trial: Vec<f64> = theta
                .iter()
                .zip(&step)
                .map(|(t, d)| t + lambda * d)
                .collect();
            let e_t = solver.run(&trial, None);
            if finite(&e_t) && solver.weighted_cost(&e_t.e, &w) <= c0 {
                accepted = Some((trial, e_t));
                break;
            }
            lambda *= 0.5;
        }
        let Some((th_new, ev_new)) = accepted else {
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
    // Uncertainty at the solution.
    let w = whitening(&r, nx)?;
    let s = solver.sensitivities(&theta);
    let (jm, rw) = solver.whitened(&s, &ev.e, &w);
    let (_, cond) = gn_step(&jm, &rw, &all_names)?;
    let cov = inverse_information(&jm, &all_names)?;
    let segs: Vec<usize> = prob.records.iter().map(|r| r.n).collect();
    let (mid, max_lag) = colored_middle(&jm, &rw, &segs, nx, np);
    let cov_c = &cov * &mid * &cov;
    let mut warnings = ls.as_ref().map(|l| l.warnings.clone()).unwrap_or_default();
    if !converged {
        warnings.push(format!(
            "output error: not converged in {} iterations (relative change of det(R) above {:e})",
            opts.max_iterations, opts.tolerance
        ));
    }
    if opts.join_manoeuvres && manoeuvres.len() > 1 {
        for k in 1..manoeuvres.len() {
            let (a, b) = (&manoeuvres[k - 1], &manoeuvres[k]);
            let gap = b.t_s[0] - a.t_s[a.len() - 1];
            let dt = a.dt_s();
            if (gap - dt).abs() > 0.5 * dt {
                warnings.push(format!(
                    "output error: manoeuvres `{}` and `{}` are joined across a time gap of {gap:.3} s (not one sample); the state is carried over the joint",
                    a.name, b.name
                ));
            }
        }
    }
    let mut colored_fallback = Vec::new();
    let mut parameters = Vec::new();
    for j in 0..pm {
        let se = cov[(j, j)].max(0.0).sqrt();
        let vc = cov_c[(j, j)];
        let sec = if vc >= 0.0 {
            vc.sqrt()
        } else {
            colored_fallback.push(prob.names[j].clone());
            se
        };
        parameters.push(Parameter {
            name: prob.names[j].clone(),
            equation: prob.equations[j].clone(),
            estimate: theta[j],
            std_error: se,
            std_error_colored: sec,
        });
    }
    if !colored_fallback.is_empty() {
        warnings.push(format!(
            "output error: coloured-residual variance of {} came out negative (truncated lag sum); the Cramer-Rao bound is reported there",
            colored_fallback.join(", ")
        ));
    }
    // Per-equation (per-state) fit.
    let mut equations = Vec::new();
    for (row, eq) in spec.equations.iter().enumerate() {
        let (mut sse, mut sy, mut syy) = (0.0, 0.0, 0.0);
        for k in 0..nt {
            let e = ev.e[k * nx + row];
            let yv = solver.y[k * nx + row];
            sse += e * e;
            sy += yv;
            syy += yv * yv;
        }
        let sst = syy - sy * sy / nt as f64;
        let lsfit = ls.as_ref().and_then(|l| l.equation(&eq.name));
        equations.push(EquationFit {
            name: eq.name.clone(),
            output: eq.output,
            terms: eq.regressors.clone(),
            samples: nt,
            r_squared: if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN },
            residual_rms: (sse / nt as f64).sqrt(),
            condition_number: cond,
            max_vif: lsfit.map(|f| f.max_vif).unwrap_or(f64::NAN),
            regressors: lsfit.map(|f| f.regressors.clone()).unwrap_or_default(),
            vif: lsfit.map(|f| f.vif.clone()).unwrap_or_default(),
            correlation: lsfit.map(|f| f.correlation.clone()).unwrap_or_default(),
            max_lag,
        });
    }
    let rows = |m: &Mat<f64>, n: usize| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| (0..n).map(|j| m[(i, j)]).collect())
            .collect()
    };
    let mut initial_states = Vec::new();
    let mut initial_state_std_errors = Vec::new();
    let mut simulated = Vec::new();
    let mut off = 0;
    for (ri, rec) in prob.records.iter().enumerate() {
        initial_states.push(solver.x0_of(&theta, ri));
        if x0_est {
            initial_state_std_errors.push(
                (0..nx)
                    .map(|s| cov[(pm + ri * nx + s, pm + ri * nx + s)].max(0.0).sqrt())
                    .collect(),
            );
        }
        simulated.push(
            (0..rec.n)
                .map(|k| ev.ysim[(off + k) * nx..(off + k + 1) * nx].to_vec())
                .collect(),
        );
        off += rec.n;
    }
    Ok(OutputErrorFit {
        estimates: Estimates {
            parameters,
            equations,
            warnings,
            airspeed_ref_mps: reference_airspeed(manoeuvres, spec).unwrap_or(f64::NAN),
            solutions: Vec::new(),
        },
        states: prob
            .states
            .iter()
            .map(|s| state_name(*s).to_string())
            .collect(),
        iterations,
        converged,
        det_r,
        noise_covariance: (0..nx)
            .map(|i| (0..nx).map(|j| r[i * nx + j]).collect())
            .collect(),
        initial_states,
        initial_state_std_errors,
        simulated,
        covariance: {
            let c = Mat::<f64>::from_fn(pm, pm, |a, b| cov[(a, b)]);
            rows(&c, pm)
        },
        covariance_colored: {
            let c = Mat::<f64>::from_fn(pm, pm, |a, b| cov_c[(a, b)]);
            rows(&c, pm)
        },
    })
}

/// `sum_i sum_j g_i' C(j - i) g_j` within records, `g_k` the whitened sensitivities of sample
/// k (`nx x np`, rows `k*nx..` of `jm`) and `C(l) = (1/N) sum_t eps_t eps_(t+l)'` of the
/// whitened residuals; the lag limit as in [`crate::solve`] (largest over the channels).
fn colored_middle(
    jm: &Mat<f64>,
    eps: &[f64],
    segs: &[usize],
    nx: usize,
    np: usize,
) -> (Mat<f64>, usize) {
    let nt: usize = segs.iter().sum();
    let mut lag = 0;
    for c in 0..nx {
        let ch: Vec<f64> = (0..nt).map(|k| eps[k * nx + c]).collect();
        let (_, l, _) = residual_autocovariance(&ch, segs, nt as f64);
        lag = lag.max(l);
    }
    // C(l), l = 0..=lag: nx x nx, within segments.
    let mut cl = vec![vec![0.0; nx * nx]; lag + 1];
    let mut start = 0;
    for &len in segs {
        for (l, c) in cl.iter_mut().enumerate() {
            if l >= len {
                break;
            }
            for t in 0..len - l {
                let a = &eps[(start + t) * nx..(start + t + 1) * nx];
                let b = &eps[(start + t + l) * nx..(start + t + l + 1) * nx];
                for i in 0..nx {
                    for j in 0..nx {
                        c[i * nx + j] += a[i] * b[j];
                    }
                }
            }
        }
        start += len;
    }
    for c in cl.iter_mut() {
        for v in c.iter_mut() {
            *v /= nt as f64;
        }
    }
    // h_i = sum_l C(l) g_(i+l) (C(-l) = C(l)'), mid = sum_i g_i' h_i.
    let mut mid = Mat::<f64>::zeros(np, np);
    let mut hrow = vec![0.0; nx * np];
    let mut start = 0;
    for &len in segs {
        for t in 0..len {
            hrow.iter_mut().for_each(|v| *v = 0.0);
            for (l, c) in cl.iter().enumerate() {
                for (sign, ok) in [(1i64, t + l < len), (-1, l > 0 && t >= l)] {
                    if !ok {
                        continue;
                    }
                    let k = (start as i64 + t as i64 + sign * l as i64) as usize;
                    for i in 0..nx {
                        for j in 0..nx {
                            // C(l)[i][j] for +l, C(l)'[i][j] = C(l)[j][i] for -l.
                            let cij = if sign > 0 {
                                c[i * nx + j]
                            } else {
                                c[j * nx + i]
                            };
                            if cij == 0.0 {
                                continue;
                            }
                            for p in 0..np {
                                hrow[i * np + p] += cij * jm[(k * nx + j, p)];
                            }
                        }
                    }
                }
            }
            let k = start + t;
            for i in 0..nx {
                for a in 0..np {
                    let g = jm[(k * nx + i, a)];
                    if g == 0.0 {
                        continue;
                    }
                    for b in 0..np {
                        mid[(a, b)] += g * hrow[i * np + b];
                    }
                }
            }
        }
        start += len;
    }
    for a in 0..np {
        for b in a + 1..np {
            let m = 0.5 * (mid[(a, b)] + mid[(b, a)]);
            mid[(a, b)] = m;
            mid[(b, a)] = m;
        }
    }
    (mid, lag)
}

/// True when every manoeuvre starts one sample interval after the previous one ends (within
/// 1 % of the interval) and all share the interval: one record split into several.
pub fn contiguous(manoeuvres: &[Manoeuvre]) -> bool {
    if manoeuvres.len() < 2 {
        return false;
    }
    let dt = manoeuvres[0].dt_s();
    manoeuvres.windows(2).all(|w| {
        let (a, b) = (&w[0], &w[1]);
        let gap = b.t_s[0] - a.t_s[a.len() - 1];
        (b.dt_s() - dt).abs() <= 0.01 * dt && (gap - dt).abs() <= 0.01 * dt
    })
}

/// Output error integrates state derivatives, so accelerometer equations are restated in
/// state form: an `az/V0` equation becomes `alphadot` (same regressors; its parameters are then
/// directly the alpha row of `A`), an `axk` equation becomes `vdot` with `theta` added as a
/// regressor (gravity along the flight path, which `axk` does not contain). Each change is
/// returned as a note for the report.
pub fn state_form(spec: &EstimationSpec) -> (EstimationSpec, Vec<String>) {
    let mut out = spec.clone();
    let mut notes = Vec::new();
    for eq in &mut out.equations {
        match eq.output {
            OutputKind::AzOverV0 => {
                eq.output = OutputKind::Alphadot;
                notes.push(format!(
                    "output error: equation `{}` (az/V0) integrated as alphadot",
                    eq.name
                ));
            }
            OutputKind::Axk => {
                eq.output = OutputKind::Vdot;
                if !eq.regressors.contains(&Regressor::Theta) {
                    eq.regressors
                        .insert(eq.regressors.len().saturating_sub(1), Regressor::Theta);
                }
                notes.push(format!("output error: equation `{}` (axk) integrated as vdot, with theta as a regressor", eq.name));
            }
            _ => {}
        }
    }
    (out, notes)
}
