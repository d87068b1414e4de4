//! Nonlinear output-error maximum likelihood over expression models (Jategaonkar 2015, ch. 4;
//! DLR FVSysID `ml_oem`).
//!
//! # The model
//! An [`NlModel`] is written in the [expression language](crate::expr):
//!
//! * states `x` with their time derivatives `xdot = f(x, u, a, z)`;
//! * auxiliaries `a`, evaluated in order, each a function of the states, the inputs and the
//!   earlier auxiliaries (`V = sqrt(u^2 + w^2)`, `alpha = atan(w / u)`);
//! * equations `z_i = sum_k theta_ik * regressor_ik`, linear in the parameters, the
//!   regressors functions of the states, inputs and auxiliaries (`Z = Z_w*w + Z_ww*w^2`);
//! * observations `y = h(x, u, a, z)` (`az = 45.6 * Z`).
//!
//! Every other name in an expression is an **input**: a measured column of each
//! [`NlRecord`], linearly interpolated between samples (an observation that is not an output
//! is checked but not evaluated, and its inputs need no column). The outputs compared with the
//! measurements ([`NlOptions::outputs`]; all states when empty) may be states, auxiliaries,
//! equations or observations; each needs a column of its own name. `deriv(...)` is not allowed
//! (the model is simulated, it has no time axis).
//!
//! # The algorithm
//! * Simulation: 4th-order Runge-Kutta with the sample interval of the record, the input `u_k`
//!   at the start of a step, `(u_k + u_k+1) / 2` at both mid-step stages and `u_k+1` at the
//!   end (the linear engine's [`super::InputInterpolation::Linear`], FVSysID's convention).
//!   Every expression is compiled once into a [`crate::expr::Program`] over one slot vector
//!   `[states | inputs | auxiliaries | equations]` and evaluated with
//!   [`crate::expr::Program::eval_scalar`]. A state or output that is not finite is an
//!   [`IdentError::Numerical`] naming the record and the time (at the start values, or at a
//!   central-difference perturbation; during the step halving such a trial is just rejected).
//! * Initial states: the first measured sample of the column named like the state
//!   ([`NlInitialStates::Measured`]) or estimated per record, started there
//!   ([`NlInitialStates::Estimated`]).
//! * Sensitivities: central differences of the simulated outputs,
//!   `(y(theta + d e_j) - y(theta - d e_j)) / 2d` with `d = 1e-6 max(|theta_j|, 1e-3)`;
//!   fixed parameters are neither perturbed nor in the information matrix.
//! * Cost: `det(R)`, `R` the diagonal of `(1/N) sum e e'` (uncorrelated sensor noise,
//!   FVSysID's convention), by relaxation: one Gauss-Newton step with `R` fixed, by QR (faer)
//!   of the whitened, column-scaled sensitivity matrix (never the normal equations), with step
//!   halving (`lambda = 1, 1/2, ..., 1/2^11`) when the weighted cost does not fall; then `R`
//!   from the new residuals; until the relative change of `det(R)` is below
//!   [`NlOptions::tolerance`] or [`NlOptions::max_iterations`] is reached (a warning), or no
//!   step along the Gauss-Newton direction lowers the cost (converged).
//! * Bounds: a parameter at a bound whose Gauss-Newton step points out of the box is held
//!   for that iteration (the step is solved again without it), and each trial point of the
//!   step halving is projected on the box (clipped); a parameter that ends at a bound gets a
//!   warning and its standard errors computed as for the others.
//!
//! # Uncertainty
//! `std_error` is the Cramer-Rao bound `sqrt(diag(M^-1))`, `M = sum_k S_k' R^-1 S_k` over the
//! free parameters (and estimated initial states); `std_error_colored` is Morelli and Klein's
//! (1997) correction for coloured residuals, `M^-1 [sum_i sum_j S_i' R^-1 Ree(j - i) R^-1 S_j]
//! M^-1`, with the linear engine's code (pairs within one record, the lag sum truncated as in
//! [`crate::solve`]). Fixed parameters report NaN.
//!
//! Everything runs in one thread in a fixed order: the results are the same on every run.
//!
//! # References
//! R. V. Jategaonkar, *Flight Vehicle System Identification*, 2nd ed., AIAA 2015, ch. 4
//! (output-error method); the FVSysID toolbox's `ml_oem`. E. A. Morelli and V. Klein,
//! *Determining the accuracy of maximum likelihood parameter estimates with colored residuals*,
//! NASA CR-194893, 1994/1997.

mod fit;
mod model;
mod simulate;
mod spec;

pub use spec::{estimate_nonlinear, model_of_spec};

use crate::error::IdentError;
use crate::expr::Expr;
use std::collections::BTreeMap;

/// One term `theta * regressor` of an [`NlEquation`].
#[derive(Debug, Clone, PartialEq)]
pub struct NlTerm {
    /// The parameter's name (unique in the model).
    pub parameter: String,
    /// The regressor: states, inputs and auxiliaries (not equations).
    pub regressor: Expr,
    /// `Some(v)`: the parameter is held at `v` (not estimated).
    pub fixed: Option<f64>,
    /// The start value of a free parameter.
    pub start: f64,
    /// `Some((lo, hi))`: the estimate is kept in `[lo, hi]` (projection).
    pub bounds: Option<(f64, f64)>,
}

/// An equation of the model: its value is `sum_k theta_k * regressor_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct NlEquation {
    /// Its name, which state derivatives and observations may use.
    pub name: String,
    /// Its terms.
    pub terms: Vec<NlTerm>,
}

/// A nonlinear state-space model over expressions (see the module documentation).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NlModel {
    /// State name and its time derivative (states, inputs, auxiliaries, equation names).
    pub states: Vec<(String, Expr)>,
    /// Auxiliary name and value, evaluated in order (states, inputs, earlier auxiliaries).
    pub auxiliaries: Vec<(String, Expr)>,
    /// Equations linear in the parameters (regressors: states, inputs, auxiliaries).
    pub equations: Vec<NlEquation>,
    /// Observation name and value (states, inputs, auxiliaries, equation names).
    pub observations: Vec<(String, Expr)>,
}

/// One measured record: uniformly sampled columns by name.
#[derive(Debug, Clone, PartialEq)]
pub struct NlRecord {
    /// Name used in messages.
    pub name: String,
    /// Sample interval, s.
    pub dt_s: f64,
    /// Columns by name, all of the same length: the inputs, the outputs and the states.
    pub columns: BTreeMap<String, Vec<f64>>,
}

/// How the initial states of each record are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NlInitialStates {
    /// The first sample of the column named like the state.
    #[default]
    Measured,
    /// Estimated per record (extra parameters), started at the measured first sample.
    Estimated,
}

/// Options of [`output_error_nonlinear`].
#[derive(Debug, Clone, PartialEq)]
pub struct NlOptions {
    /// The outputs fitted to their measured columns (states, auxiliaries, equations,
    /// observations); empty: all states.
    pub outputs: Vec<String>,
    /// Initial-state handling.
    pub initial_states: NlInitialStates,
    /// Largest number of Gauss-Newton iterations (default 50).
    pub max_iterations: usize,
    /// Convergence: relative change of `det(R)` between iterations (default 1e-10).
    pub tolerance: f64,
}

impl Default for NlOptions {
    fn default() -> Self {
        NlOptions {
            outputs: Vec::new(),
            initial_states: NlInitialStates::Measured,
            max_iterations: 50,
            tolerance: 1e-10,
        }
    }
}

/// One parameter of the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct NlParameter {
    /// Its name.
    pub name: String,
    /// The equation it belongs to.
    pub equation: String,
    /// The estimate (the fixed value when fixed).
    pub estimate: f64,
    /// Cramer-Rao standard error (NaN when fixed).
    pub std_error: f64,
    /// Coloured-residual standard error (NaN when fixed).
    pub std_error_colored: f64,
    /// True when the parameter was held at its value.
    pub fixed: bool,
}

/// Everything [`output_error_nonlinear`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct NlFit {
    /// Every parameter in model order (equation by equation, term order), fixed ones included.
    pub parameters: Vec<NlParameter>,
    /// The output names, in the order of the per-output vectors.
    pub outputs: Vec<String>,
    /// `1 - sum e^2 / sum (y - mean y)^2` per output, all records together.
    pub r_squared: Vec<f64>,
    /// `sqrt(sum e^2 / N)` per output.
    pub residual_rms: Vec<f64>,
    /// The diagonal of `R` per output.
    pub noise_covariance: Vec<f64>,
    /// Gauss-Newton iterations taken.
    pub iterations: usize,
    /// True when the tolerance was met within the iteration limit (or no descent was left).
    pub converged: bool,
    /// `det(R)` at the solution.
    pub det_r: f64,
    /// Initial states per record, state order.
    pub initial_states: Vec<Vec<f64>>,
    /// Cramer-Rao standard errors of the estimated initial states per record (empty when
    /// measured).
    pub initial_state_std_errors: Vec<Vec<f64>>,
    /// Simulated outputs `[record][sample][output]`.
    pub simulated: Vec<Vec<Vec<f64>>>,
    /// The measured outputs the fit matched, `[record][sample][output]` (as `simulated`).
    pub measured: Vec<Vec<Vec<f64>>>,
    /// Condition number of the column-scaled whitened sensitivity matrix at the solution.
    pub condition_number: f64,
    /// Not converged, a parameter at a bound, a coloured-variance fallback.
    pub warnings: Vec<String>,
}

impl NlFit {
    /// The parameter of that name.
    pub fn get(&self, name: &str) -> Option<&NlParameter> {
        self.parameters.iter().find(|p| p.name == name)
    }
}

/// Nonlinear output-error estimation of `model` on `records` (see the module documentation).
///
/// # Errors
/// [`IdentError::Spec`] naming the offending name: duplicate names among states, auxiliaries,
/// equations and observations (or parameters); an output that is not a state, auxiliary,
/// equation or observation; `deriv(...)` in the model; an auxiliary using a later auxiliary
/// or an equation; a regressor using an equation; a start value outside its bounds; no free
/// parameter. [`IdentError::MissingSignal`] for an input, output or state without a column
/// (naming record and signal); [`IdentError::Data`] for columns of different lengths, a
/// non-finite value or fewer than [`crate::data::MIN_SAMPLES`] samples;
/// [`IdentError::Numerical`] for a simulation that diverges (record and time);
/// [`IdentError::Collinear`] for parameters the outputs do not separate.
///
/// # Example
/// ```
/// use ident_ls::expr::Expr;
/// use ident_ls::output_error::nonlinear::*;
/// use std::collections::BTreeMap;
///
/// // xdot = a x + b u + c x^2 with a = -2, b = 3, c = -0.5, simulated by RK4 with u linear
/// // between samples, measured with a small deterministic error.
/// let (dt, n) = (0.02, 300);
/// let u = |k: usize| if (k / 50) % 2 == 0 { 1.0 } else { -0.5 };
/// let f = |x: f64, u: f64| -2.0 * x + 3.0 * u - 0.5 * x * x;
/// let (mut x, mut xs) = (0.2, Vec::new());
/// for k in 0..n {
///     xs.push(x + 1e-3 * (k as f64 * 1.7).sin());
///     if k + 1 < n {
///         let (u0, u1) = (u(k), u(k + 1));
///         let um = 0.5 * (u0 + u1);
///         let k1 = f(x, u0);
///         let k2 = f(x + 0.5 * dt * k1, um);
///         let k3 = f(x + 0.5 * dt * k2, um);
///         let k4 = f(x + dt * k3, u1);
///         x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
///     }
/// }
/// let columns = BTreeMap::from([
///     ("x".to_string(), xs),
///     ("u".to_string(), (0..n).map(u).collect()),
/// ]);
/// let record = NlRecord { name: "step".into(), dt_s: dt, columns };
/// let term = |p: &str, r: &str, start: f64| NlTerm {
///     parameter: p.into(),
///     regressor: Expr::parse(r).unwrap(),
///     fixed: None,
///     start,
///     bounds: None,
/// };
/// let model = NlModel {
///     states: vec![("x".into(), Expr::parse("F")?)],
///     equations: vec![NlEquation {
///         name: "F".into(),
///         terms: vec![term("a", "x", -1.0), term("b", "u", 2.0), term("c", "x^2", 0.0)],
///     }],
///     ..Default::default()
/// };
/// let fit = output_error_nonlinear(&[record], &model, &NlOptions::default()).unwrap();
/// assert!(fit.converged);
/// assert!((fit.get("b").unwrap().estimate - 3.0).abs() < 0.05);
/// # Ok::<(), ident_ls::expr::ExprError>(())
/// ```
pub fn output_error_nonlinear(
    records: &[NlRecord],
    model: &NlModel,
    opts: &NlOptions,
) -> Result<NlFit, IdentError> {
    // `!(x > 0.0)` also rejects NaN.
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) || opts.max_iterations == 0 {
        return Err(IdentError::Spec(format!(
            "nonlinear output error: tolerance {} must be positive and max_iterations {} at least 1",
            opts.tolerance, opts.max_iterations
        )));
    }
    let compiled = model::compile(model, opts)?;
    let recs = model::records(records, &compiled, opts)?;
    let mut problem = fit::Problem::new(&compiled, &recs, opts);
    fit::fit(&mut problem, opts)
}
