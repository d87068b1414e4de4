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
//! * [`filter_error`]: the filter-error method (process noise, turbulence; Jategaonkar 2015,
//!   ch. 5) on the same model, a steady-state Kalman filter in place of the simulation.
//!
//! # Uncertainty
//! `std_error` is the Cramer-Rao bound `sqrt(diag(M^-1))`, `M = sum_k S_k' R^-1 S_k`
//! (`S_k` the output sensitivities at sample k). `std_error_colored` is Morelli and Klein's
//! (1997) correction for coloured residuals applied to the output-error sensitivities:
//! `Cov = M^-1 [sum_i sum_j S_i' R^-1 Ree(j - i) R^-1 S_j] M^-1` with
//! `Ree(k) = (1/N) sum_t e_t e_(t+k)'` the residual auto/cross-covariance, pairs within one
//! record only and the lag sum truncated as in [`crate::solve`] (the largest lag any output
//! channel needs). On white residuals both agree. The lag sums are the multi-output kernels of
//! [`crate::lagsum`] (`Ree` and the quadratic forms by FFT beyond a few lags, O(N log N) in
//! place of O(N L)).
//!
//! The returned [`Estimates`] has the same parameters (names, order) as equation error, its
//! [`EquationFit`]s describe the output fit (R^2 and RMS of each state output; the condition
//! number is that of the column-scaled whitened sensitivity matrix; VIFs and correlations are
//! those of the measured regressors, as in equation error), `solutions` is empty and
//! `output_fits` holds each equation's measured and simulated state output.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod filter_error;
mod gauss_newton;
mod integrate;
mod noise;
pub mod nonlinear;
mod problem;
mod sensitivities;
mod state_form;

pub use state_form::{contiguous, state_form};

use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{
    estimate, reference_airspeed, EquationFit, Estimates, EstimationSpec, Parameter,
};
use crate::solve::stats;
use faer::Mat;
use gauss_newton::{gn_step, inverse_information, relax, Relaxed};
use noise::{colored_middle, whitening};
use problem::{build_problem, state_name, Coupling};
use sensitivities::{Eval, Solver};

/// How the initial state of each record is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum InitialState {
    /// Fixed to the first measured sample of the record.
    #[default]
    FirstSample,
    /// Estimated (started from the first measured sample).
    Estimated,
}

/// Output-error (measurement-noise) covariance model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NoiseCovariance {
    /// The full sample covariance of the output errors.
    Full,
    /// Its diagonal only (uncorrelated sensor noise; FVSysID's convention, the default).
    #[default]
    Diagonal,
}

/// How the measured input enters a Runge-Kutta step from sample k to k+1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum InputInterpolation {
    /// `(u_k + u_k+1) / 2` held over the whole step (all four stages).
    StepAverage,
    /// `u_k` at the start of the step, the average `(u_k + u_k+1) / 2` at mid-step (both
    /// middle stages), `u_k+1` at the end (FVSysID's convention, the default).
    #[default]
    Linear,
    /// `u_k` over the whole step: a zero-order hold, for records whose inputs are held
    /// between samples (a discrete-time controller's command, a simulation that holds them).
    Hold,
}

/// How the output sensitivities are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sensitivities {
    /// Forward sensitivity equations integrated with the model (exact for the discrete model).
    #[default]
    Analytic,
    /// Central differences (two simulations per parameter).
    CentralDifference,
}

/// How output error simulates a model that may be unstable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Stabilise {
    /// Equation decoupling when the start model is unstable or its simulation diverges;
    /// otherwise the coupled model.
    #[default]
    Auto,
    /// Always the coupled model (an unstable one may diverge: an error).
    Off,
    /// Always equation decoupling (Jategaonkar 2015, sec. 9.3): each state's equation uses
    /// the measured values of the other states.
    Decoupling,
    /// Stabilised output error (Jategaonkar 2015, sec. 9.4): the measured states fed back
    /// into the integration, `xdot = A x + B u + k (z - x)`, with the diagonal gain
    /// [`OutputErrorOptions::feedback_gain_per_s`] (default `max(1, 3 max Re(lambda))` of the
    /// start model), which shifts every eigenvalue of the integrated model by `-k`.
    Feedback,
}

/// Options of [`output_error`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
    /// Simulation of an unstable model.
    pub stabilise: Stabilise,
    /// The feedback gain of [`Stabilise::Feedback`], 1/s; `None`: from the start model.
    pub feedback_gain_per_s: Option<f64>,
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
            stabilise: Stabilise::Auto,
            feedback_gain_per_s: None,
        }
    }
}

/// Everything [`output_error`] found.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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

/// [`output_error`], returning the [`Estimates`] only.
///
/// ```
/// use ident_ls::{estimate_output_error, EstimationSpec, Manoeuvre, OutputKind, Signal};
/// use std::collections::BTreeMap;
///
/// // A short period alphadot = q - 0.8 alpha - 0.1 de, qdot = -4 alpha - 1.5 q - 6 de,
/// // simulated (RK4, the elevator linear between samples) and measured without noise but
/// // 1 % off: output error fits the simulated states to the measured ones.
/// let (dt, n) = (0.02, 400);
/// let de = |t: f64| 0.02 * ((0.9 * t).sin() + (2.3 * t).sin());
/// let f = |x: [f64; 2], u: f64| [x[1] - 0.8 * x[0] - 0.1 * u, -4.0 * x[0] - 1.5 * x[1] - 6.0 * u];
/// let (mut x, mut s) = ([0.0f64; 2], BTreeMap::<Signal, Vec<f64>>::new());
/// for i in 0..n {
///     let t = i as f64 * dt;
///     s.entry(Signal::Alpha).or_default().push(x[0] * 1.01);
///     s.entry(Signal::Q).or_default().push(x[1]);
///     s.entry(Signal::Elevator).or_default().push(de(t));
///     let (u0, um, u1) = (de(t), 0.5 * (de(t) + de(t + dt)), de(t + dt));
///     let k1 = f(x, u0);
///     let k2 = f([x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]], um);
///     let k3 = f([x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]], um);
///     let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1]], u1);
///     for r in 0..2 {
///         x[r] += dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
///     }
/// }
/// let m = Manoeuvre::new("sp", (0..n).map(|i| i as f64 * dt).collect(), s)?;
/// let spec = EstimationSpec::short_period(OutputKind::Alphadot);
/// let est = estimate_output_error(&[m], &spec, &Default::default())?;
/// assert!((est.get("M_de").unwrap().estimate + 6.0).abs() < 0.5);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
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
    check_options(opts)?;
    if !spec.parameters.fixed.is_empty() || !spec.parameters.bounds.is_empty() {
        return Err(IdentError::Spec(
            "the linear output error holds no parameter fixed and takes no bounds: use the nonlinear output error (output_error::nonlinear), which aeroid runs when a model has fixed parameters, bounds, [[state]] equations or expressions".into(),
        ));
    }
    let manoeuvres = &*crate::data::with_derived(manoeuvres, &spec.derived, &spec.differentiation)?;
    let merged;
    let opts = if spec.parameters.start.is_empty() {
        opts
    } else {
        let mut o = opts.clone();
        for (k, v) in &spec.parameters.start {
            if !o.start.iter().any(|(n, _)| n == k) {
                o.start.push((k.clone(), *v));
            }
        }
        merged = o;
        &merged
    };
    let coupled = build_problem(manoeuvres, spec, opts, Coupling::Coupled)?;
    let start = start_values(manoeuvres, spec, opts, &coupled)?;
    let start_eig = model_eigenvalues(&coupled.model, &start.theta);
    let mut fitted = fit_from(
        manoeuvres,
        spec,
        opts,
        &coupled,
        start.theta.clone(),
        &start,
        &start_eig,
    )?;
    let mut notes = std::mem::take(&mut fitted.notes);
    // Given start values may lead to another local minimum than the equation-error start:
    // both are run and the smaller det(R) (same coupling) is kept, with a warning when
    // they disagree (a planted poor start must not give a silent wrong model).
    if !opts.start.is_empty() {
        if let Some(ls_theta) = start.ls_theta(&coupled) {
            if ls_theta != start.theta {
                let ls_eig = model_eigenvalues(&coupled.model, &ls_theta);
                if let Ok(mut other) =
                    fit_from(manoeuvres, spec, opts, &coupled, ls_theta, &start, &ls_eig)
                {
                    let np = coupled.names.len();
                    let (dev, name) = largest_relative_difference(
                        &fitted.relaxed.theta[..np],
                        &other.relaxed.theta[..np],
                        &coupled.names,
                        &bias_parameters(spec),
                    );
                    if dev > 0.05 {
                        // Both judged on one problem: the coupled one when both simulate,
                        // else the decoupled one.
                        let judge = |c: Coupling| -> Option<(f64, f64)> {
                            let p = if c == Coupling::Coupled {
                                coupled.clone()
                            } else {
                                build_problem(manoeuvres, spec, opts, c).ok()?
                            };
                            let mut solver = Solver::new(&p, opts, start.theta.len()).ok()?;
                            let nx = p.model.nx;
                            let mut d = |th: &[f64]| {
                                let ev = solver.run(th, None);
                                ev.e.iter()
                                    .all(|v| v.is_finite())
                                    .then(|| noise::det(&solver.covariance(&ev.e), nx))
                            };
                            Some((d(&fitted.relaxed.theta)?, d(&other.relaxed.theta)?))
                        };
                        let (d_given, d_ls) = judge(Coupling::Coupled)
                            .or_else(|| judge(Coupling::Decoupled))
                            .unwrap_or((fitted.relaxed.det_r, other.relaxed.det_r));
                        let use_other = d_ls < d_given;
                        notes.push(format!(
                            "output error: the given start values and the equation-error start converge to different models ({name} differs by {:.0} %; det(R) {d_given:.4e} from the given start, {d_ls:.4e} from equation error): the one from the {} start is reported; check the start values",
                            100.0 * dev,
                            if use_other { "equation-error" } else { "given" }
                        ));
                        if use_other {
                            notes.append(&mut other.notes);
                            fitted = other;
                        }
                    }
                }
            }
        }
    }
    let Fitted {
        prob,
        relaxed,
        coupling,
        ..
    } = fitted;
    let mut solver = Solver::new(&prob, opts, start.theta.len())?;
    let unc = uncertainty(&mut solver, &relaxed, &start.names)?;
    let mut warnings = start
        .ls
        .as_ref()
        .map(|l| l.warnings.clone())
        .unwrap_or_default();
    warnings.extend(notes);
    let eigenvalues = model_eigenvalues(&coupled.model, &relaxed.theta);
    if unstable(&eigenvalues) {
        warnings.push(format!(
            "output error: the identified model is unstable (eigenvalues {}): an unstable airframe, or a wrong model; the fit was made {}",
            format_eigenvalues(&eigenvalues),
            coupling.describe()
        ));
    } else if let Some(ls_theta) = start.ls_theta(&coupled) {
        let ls_eig = model_eigenvalues(&coupled.model, &ls_theta);
        if unstable(&ls_eig) && !eigenvalues.is_empty() {
            warnings.push(format!(
                "output error: the equation-error model is unstable (eigenvalues {}) but the output-error model is stable (eigenvalues {}): for an airframe flown under feedback a stable output-error model can be a wrong local minimum; check it with stabilise = \"decoupling\" or \"feedback\"",
                format_eigenvalues(&ls_eig),
                format_eigenvalues(&eigenvalues)
            ));
        }
    }
    warnings.extend(fit_warnings(manoeuvres, opts, relaxed.converged));
    let se = stats::standard_errors(unc.cov.as_ref(), unc.cov_c.as_ref(), &prob.names);
    let parameters = (0..prob.names.len())
        .map(|j| Parameter {
            name: prob.names[j].clone(),
            equation: prob.equations[j].clone(),
            estimate: relaxed.theta[j],
            std_error: se.ordinary[j],
            std_error_colored: se.colored[j],
            fixed: false,
        })
        .collect();
    if !se.fallback.is_empty() {
        warnings.push(format!(
            "output error: coloured-residual variance of {} came out negative (truncated lag sum); the Cramer-Rao bound is reported there",
            se.fallback.join(", ")
        ));
    }
    let equations = equation_fits(&solver, spec, &relaxed.ev, start.ls.as_ref(), &unc);
    let mut fit = assemble(
        &solver, manoeuvres, spec, relaxed, unc, parameters, equations, warnings,
    );
    fit.estimates.eigenvalues = eigenvalues.iter().map(|&(re, im)| [re, im]).collect();
    Ok(fit)
}

/// True when an eigenvalue has a positive real part.
fn unstable(ev: &[(f64, f64)]) -> bool {
    ev.iter().any(|(re, _)| *re > 0.0)
}

/// One relaxation: its problem (coupling), where it stopped, and what was done.
struct Fitted {
    prob: problem::Problem,
    relaxed: Relaxed,
    coupling: Coupling,
    notes: Vec<String>,
}

impl Coupling {
    fn describe(&self) -> String {
        match self {
            Coupling::Coupled => "with the coupled model".into(),
            Coupling::Decoupled => "with the equations decoupled".into(),
            Coupling::Feedback(k) => {
                format!("with the measured states fed back through the gain {k:.4} 1/s")
            }
        }
    }
}

/// The feedback gain of stabilised output error: the user's, else
/// `max(1, 3 max Re(lambda))` 1/s over the start model's eigenvalues, which moves every
/// eigenvalue at least twice its largest real part to the left.
fn feedback_gain(opts: &OutputErrorOptions, start_eig: &[(f64, f64)]) -> f64 {
    opts.feedback_gain_per_s.unwrap_or_else(|| {
        let re = start_eig.iter().map(|e| e.0).fold(0.0, f64::max);
        (3.0 * re).max(1.0)
    })
}

/// Relaxes from `theta` with the coupling [`OutputErrorOptions::stabilise`] asks for, given
/// the start model's eigenvalues `start_eig`: `Auto` decouples when they are unstable or
/// the coupled simulation fails.
fn fit_from(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &OutputErrorOptions,
    coupled: &problem::Problem,
    theta: Vec<f64>,
    start: &Start,
    start_eig: &[(f64, f64)],
) -> Result<Fitted, IdentError> {
    let mut notes = Vec::new();
    let coupling = match opts.stabilise {
        Stabilise::Off => Coupling::Coupled,
        Stabilise::Decoupling => Coupling::Decoupled,
        Stabilise::Feedback => Coupling::Feedback(feedback_gain(opts, start_eig)),
        Stabilise::Auto if unstable(start_eig) => {
            notes.push(format!(
                "output error: the start model is unstable (eigenvalues {}): the equations are decoupled, each state integrated with the other states as measured (Jategaonkar 2015, sec. 9.3)",
                format_eigenvalues(start_eig)
            ));
            Coupling::Decoupled
        }
        Stabilise::Auto => Coupling::Coupled,
    };
    let prob = if coupling == Coupling::Coupled {
        coupled.clone()
    } else {
        build_problem(manoeuvres, spec, opts, coupling)?
    };
    let result = {
        let mut solver = Solver::new(&prob, opts, theta.len())?;
        relax(&mut solver, theta.clone(), &start.names)
    };
    match result {
        Ok(relaxed) if coupling == Coupling::Decoupled && opts.stabilise == Stabilise::Auto => {
            // The decoupled estimate (biased: the measured states' noise enters as inputs)
            // starts the coupled model, kept when its simulation stays finite.
            let refined = {
                let mut solver = Solver::new(coupled, opts, theta.len())?;
                relax(&mut solver, relaxed.theta.clone(), &start.names)
            };
            match refined {
                Ok(r) => {
                    notes.push(
                        "output error: the decoupled estimates were then refined with the coupled model, whose simulation stays finite over the records".into(),
                    );
                    Ok(Fitted {
                        prob: coupled.clone(),
                        relaxed: r,
                        coupling: Coupling::Coupled,
                        notes,
                    })
                }
                Err(_) => Ok(Fitted {
                    prob,
                    relaxed,
                    coupling,
                    notes,
                }),
            }
        }
        Ok(relaxed) => Ok(Fitted {
            prob,
            relaxed,
            coupling,
            notes,
        }),
        Err(IdentError::Numerical(m))
            if coupling == Coupling::Coupled && opts.stabilise == Stabilise::Auto =>
        {
            notes.push(format!(
                "output error: the coupled simulation failed ({m}): the equations are decoupled, each state integrated with the other states as measured (Jategaonkar 2015, sec. 9.3)"
            ));
            let prob = build_problem(manoeuvres, spec, opts, Coupling::Decoupled)?;
            let relaxed = {
                let mut solver = Solver::new(&prob, opts, theta.len())?;
                relax(&mut solver, theta, &start.names)?
            };
            Ok(Fitted {
                prob,
                relaxed,
                coupling: Coupling::Decoupled,
                notes,
            })
        }
        Err(e) => Err(e),
    }
}

/// The names of the bias parameters (trim terms, left out of model comparisons).
fn bias_parameters(spec: &EstimationSpec) -> Vec<String> {
    spec.equations
        .iter()
        .flat_map(|e| {
            e.regressors
                .iter()
                .zip(e.parameter_names())
                .filter(|(r, _)| **r == crate::model::Regressor::Bias)
                .map(|(_, n)| n)
        })
        .collect()
}

/// The largest relative difference between two parameter vectors, and its parameter
/// (`skip`: names left out).
fn largest_relative_difference(
    a: &[f64],
    b: &[f64],
    names: &[String],
    skip: &[String],
) -> (f64, String) {
    let mut best = (0.0, String::new());
    for ((x, y), n) in a.iter().zip(b).zip(names) {
        if skip.contains(n) {
            continue;
        }
        let d = (x - y).abs() / x.abs().max(y.abs()).max(1e-12);
        if d > best.0 {
            best = (d, n.clone());
        }
    }
    best
}

/// Eigenvalues `(re, im)` of the coupled model's `A` at `theta` (sorted by real part,
/// largest first); empty when the solver fails.
fn model_eigenvalues(model: &problem::Model, theta: &[f64]) -> Vec<(f64, f64)> {
    let (nx, nu) = (model.nx, model.nu);
    let mut a = vec![0.0; nx * nx];
    let mut b = vec![0.0; nx * nu];
    model.matrices(theta, &mut a, &mut b);
    let m = Mat::<f64>::from_fn(nx, nx, |i, j| a[i * nx + j]);
    let mut ev: Vec<(f64, f64)> = match m.eigenvalues() {
        Ok(v) => v.iter().map(|z| (z.re, z.im)).collect(),
        Err(_) => return Vec::new(),
    };
    ev.sort_by(|x, y| y.0.total_cmp(&x.0).then(y.1.total_cmp(&x.1)));
    ev
}

fn format_eigenvalues(ev: &[(f64, f64)]) -> String {
    ev.iter()
        .map(|(re, im)| {
            if *im == 0.0 {
                format!("{re:.4}")
            } else {
                format!("{re:.4}{:+.4}i", im)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The iteration limit and tolerance must be usable.
fn check_options(opts: &OutputErrorOptions) -> Result<(), IdentError> {
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) || opts.max_iterations == 0 {
        return Err(IdentError::Spec(format!(
            "output error: tolerance {} must be positive and max_iterations {} at least 1",
            opts.tolerance, opts.max_iterations
        )));
    }
    if let Some(k) = opts.feedback_gain_per_s {
        if !(k.is_finite() && k > 0.0 && k <= 1e3) {
            return Err(IdentError::Spec(format!(
                "output error: feedback_gain_per_s = {k} must be within 0..1000 1/s"
            )));
        }
    }
    Ok(())
}

/// The start of the iteration.
struct Start {
    /// Model parameters, then (when estimated) the initial states of every record.
    theta: Vec<f64>,
    /// Their names (`x0_alpha[1]`, ... for initial states).
    names: Vec<String>,
    /// The equation-error estimates, when they could be computed.
    ls: Option<Estimates>,
}

impl Start {
    /// `theta` with every model parameter from equation error (initial states as in
    /// `theta`); `None` without equation-error estimates for all of them.
    fn ls_theta(&self, prob: &problem::Problem) -> Option<Vec<f64>> {
        let ls = self.ls.as_ref()?;
        let mut theta = self.theta.clone();
        for (j, n) in prob.names.iter().enumerate() {
            theta[j] = ls.get(n)?.estimate;
        }
        Some(theta)
    }
}

/// Start values: equation error ([`crate::estimate`]) overridden by `opts.start`; with
/// estimated initial states, each record's first measured sample appended.
fn start_values(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &OutputErrorOptions,
    prob: &problem::Problem,
) -> Result<Start, IdentError> {
    let nx = prob.model.nx;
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
    let mut names = prob.names.clone();
    if opts.initial_state == InitialState::Estimated {
        for (r, rec) in prob.records.iter().enumerate() {
            theta.extend_from_slice(&rec.y[..nx]);
            for s in &prob.states {
                names.push(format!("x0_{}[{}]", state_name(*s), r + 1));
            }
        }
    }
    let np = theta.len();
    let nt: usize = prob.records.iter().map(|r| r.n).sum();
    if nt * nx <= np {
        return Err(IdentError::TooFewSamples {
            equation: "output error".into(),
            samples: nt * nx,
            regressors: names,
        });
    }
    Ok(Start { theta, names, ls })
}

/// The uncertainty at the solution.
struct Uncertainty {
    /// Cramer-Rao covariance `M^-1` (all parameters, initial states included).
    cov: Mat<f64>,
    /// Coloured-residual covariance `M^-1 [..] M^-1`.
    cov_c: Mat<f64>,
    /// Condition number of the column-scaled whitened sensitivities.
    cond: f64,
    /// Largest lag of the coloured sum.
    max_lag: usize,
}

/// Cramer-Rao and coloured-residual covariances at the relaxed solution (see the module
/// documentation).
fn uncertainty(
    solver: &mut Solver<'_>,
    relaxed: &Relaxed,
    names: &[String],
) -> Result<Uncertainty, IdentError> {
    let nx = solver.p.model.nx;
    let w = whitening(&relaxed.r, nx)?;
    let s = solver.sensitivities(&relaxed.theta);
    let (jm, rw) = solver.whitened(&s, &relaxed.ev.e, &w);
    let (_, cond) = gn_step(&jm, &rw, names)?;
    let cov = inverse_information(&jm, names)?;
    let segs: Vec<usize> = solver.p.records.iter().map(|r| r.n).collect();
    let (mid, max_lag) = colored_middle(&jm, &rw, &segs, nx, solver.np);
    let cov_c = stats::sandwich(&cov, &mid);
    Ok(Uncertainty {
        cov,
        cov_c,
        cond,
        max_lag,
    })
}

/// Warnings on the iteration and on manoeuvres joined across a time gap.
fn fit_warnings(
    manoeuvres: &[Manoeuvre],
    opts: &OutputErrorOptions,
    converged: bool,
) -> Vec<String> {
    let mut warnings = Vec::new();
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
    warnings
}

/// The per-equation (per-state) output fit: R^2 and RMS of the state output, the condition
/// number of the sensitivities, the regressor diagnostics of equation error.
fn equation_fits(
    solver: &Solver<'_>,
    spec: &EstimationSpec,
    ev: &Eval,
    ls: Option<&Estimates>,
    unc: &Uncertainty,
) -> Vec<EquationFit> {
    let (nx, nt) = (solver.p.model.nx, solver.nt);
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
        let lsfit = ls.and_then(|l| l.equation(&eq.name));
        equations.push(EquationFit {
            name: eq.name.clone(),
            output: eq.output.clone(),
            terms: eq.regressors.clone(),
            samples: nt,
            r_squared: if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN },
            residual_rms: (sse / nt as f64).sqrt(),
            condition_number: unc.cond,
            max_vif: lsfit.map(|f| f.max_vif).unwrap_or(f64::NAN),
            regressors: lsfit.map(|f| f.regressors.clone()).unwrap_or_default(),
            vif: lsfit.map(|f| f.vif.clone()).unwrap_or_default(),
            correlation: lsfit.map(|f| f.correlation.clone()).unwrap_or_default(),
            max_lag: unc.max_lag,
        });
    }
    equations
}

/// The [`OutputErrorFit`]: estimates, per-record initial states and simulations, covariances
/// of the model parameters.
#[allow(clippy::too_many_arguments)]
fn assemble(
    solver: &Solver<'_>,
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    relaxed: Relaxed,
    unc: Uncertainty,
    parameters: Vec<Parameter>,
    equations: Vec<EquationFit>,
    warnings: Vec<String>,
) -> OutputErrorFit {
    let prob = solver.p;
    let (nx, pm) = (prob.model.nx, solver.pm);
    let x0_est = solver.x0_estimated();
    let (theta, ev, r) = (&relaxed.theta, &relaxed.ev, &relaxed.r);
    let cov = &unc.cov;
    let mut initial_states = Vec::new();
    let mut initial_state_std_errors = Vec::new();
    let mut simulated = Vec::new();
    let output_fits = spec
        .equations
        .iter()
        .zip(&prob.states)
        .enumerate()
        .map(|(row, (eq, s))| crate::model::OutputFit {
            equation: eq.name.clone(),
            output: state_name(*s).to_string(),
            measured: (0..solver.nt).map(|k| solver.y[k * nx + row]).collect(),
            model: (0..solver.nt).map(|k| ev.ysim[k * nx + row]).collect(),
            one_step_prediction: false,
        })
        .collect();
    let mut off = 0;
    for (ri, rec) in prob.records.iter().enumerate() {
        initial_states.push(solver.x0_of(theta, ri));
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
    OutputErrorFit {
        estimates: Estimates {
            parameters,
            equations,
            warnings,
            airspeed_ref_mps: reference_airspeed(manoeuvres, spec).unwrap_or(f64::NAN),
            solutions: Vec::new(),
            band_rad_s: None,
            eigenvalues: Vec::new(),
            structure: Vec::new(),
            derivatives: Vec::new(),
            output_fits,
        },
        states: prob
            .states
            .iter()
            .map(|s| state_name(*s).to_string())
            .collect(),
        iterations: relaxed.iterations,
        converged: relaxed.converged,
        det_r: relaxed.det_r,
        noise_covariance: (0..nx)
            .map(|i| (0..nx).map(|j| r[i * nx + j]).collect())
            .collect(),
        initial_states,
        initial_state_std_errors,
        simulated,
        covariance: stats::mat_to_rows(cov.get(..pm, ..pm)),
        covariance_colored: stats::mat_to_rows(unc.cov_c.get(..pm, ..pm)),
    }
}
