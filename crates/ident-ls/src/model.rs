//! Equations, regressors and the equation-error estimation of several stacked manoeuvres.

use crate::data::Manoeuvre;
use crate::diff::Differentiation;
use crate::error::IdentError;
use crate::solve::{least_squares_segments, LsSolution};
use crate::units::Signal;
use faer::Mat;
use std::collections::BTreeMap;
use std::fmt;

/// The left-hand side `z` of an equation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum OutputKind {
    /// `a_z / V0` (body-z specific force over the reference airspeed), 1/s.
    AzOverV0,
    /// `alphadot - q`, rad/s (so the q coefficient is `Z_q` of `A[1][2] = 1 + Z_q`).
    Alphadot,
    /// Pitch acceleration, rad/s^2.
    Qdot,
    /// Specific force along the flight path, m/s^2.
    Axk,
    /// Airspeed rate, m/s^2.
    Vdot,
    /// Body-z force coefficient `m a_z / (qbar S)`.
    CZ,
    /// Body-x force coefficient `m a_x / (qbar S)`.
    CX,
    /// Pitching-moment coefficient `Iyy qdot / (qbar S c)`.
    Cm,
    /// Wind-axis lift coefficient `CL = -CZ cos(alpha) + CX sin(alpha)` (from the
    /// accelerometers: thrust included unless the model has a thrust term).
    CL,
    /// Wind-axis drag coefficient `CD = -CX cos(alpha) - CZ sin(alpha)`.
    CD,
    /// Any signal or expression of signals (`az`, `deriv(w)`, `az - thrust/45000`), in the
    /// signals' SI units; `deriv(x)` is the smoothed derivative ([`Differentiation`]).
    Expr(crate::expr::Expr),
}

impl OutputKind {
    /// The named (canonical) outputs.
    pub const ALL: [OutputKind; 10] = [
        OutputKind::AzOverV0,
        OutputKind::Alphadot,
        OutputKind::Qdot,
        OutputKind::Axk,
        OutputKind::Vdot,
        OutputKind::CZ,
        OutputKind::CX,
        OutputKind::Cm,
        OutputKind::CL,
        OutputKind::CD,
    ];
    /// The name as written in IDENT.toml (an expression output: its canonical text).
    pub fn name(&self) -> std::borrow::Cow<'static, str> {
        std::borrow::Cow::Borrowed(match self {
            OutputKind::AzOverV0 => "az/V0",
            OutputKind::Alphadot => "alphadot",
            OutputKind::Qdot => "qdot",
            OutputKind::Axk => "axk",
            OutputKind::Vdot => "vdot",
            OutputKind::CZ => "CZ",
            OutputKind::CX => "CX",
            OutputKind::Cm => "Cm",
            OutputKind::CL => "CL",
            OutputKind::CD => "CD",
            OutputKind::Expr(e) => return std::borrow::Cow::Owned(e.to_string()),
        })
    }
    /// Parses `az/V0`, `alphadot`, `qdot`, `axk`, `vdot`, `CZ`, `CX`, `Cm`, `CL`, `CD`; any
    /// other text is read as an expression over signals ([`OutputKind::Expr`]).
    pub fn parse(s: &str) -> Result<OutputKind, IdentError> {
        if let Some(o) = OutputKind::ALL.iter().find(|o| o.name() == s.trim()) {
            return Ok(o.clone());
        }
        crate::expr::Expr::parse(s)
            .map(OutputKind::Expr)
            .map_err(|e| IdentError::UnknownName {
                what: "output",
                name: s.to_string(),
                expected: format!(
                    "{}, or an expression of signals ({e})",
                    OutputKind::ALL.map(|o| o.name()).join(", ")
                ),
            })
    }
    /// True for the coefficient forms (`CZ`, `CX`, `Cm`, `CL`, `CD`).
    pub fn is_coefficient(&self) -> bool {
        matches!(
            self,
            OutputKind::CZ | OutputKind::CX | OutputKind::Cm | OutputKind::CL | OutputKind::CD
        )
    }
}

impl fmt::Display for OutputKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

/// A regressor (a column of `H`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Regressor {
    /// `V - V0`, m/s.
    Airspeed,
    /// Angle of attack, rad.
    Alpha,
    /// Pitch rate, rad/s.
    Q,
    /// Non-dimensional pitch rate `q c / (2 V)`.
    QHat,
    /// Pitch attitude, rad.
    Theta,
    /// Elevator, rad.
    Elevator,
    /// A constant 1 (absorbs trim offsets and sensor biases).
    Bias,
    /// Any signal or expression of signals (`w`, `thrust`, `alpha^2`, `alpha*elevator`,
    /// `max(alpha - 0.2, 0)`), SI, with its parameter label.
    Expr(ExprRegressor),
}

/// A regressor written as an expression, and the label of its parameter (`Z_<label>`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ExprRegressor {
    /// The expression.
    pub expr: crate::expr::Expr,
    /// The label in the parameter name: the expression's canonical text unless named.
    pub label: String,
}

impl Regressor {
    /// The canonical regressors.
    pub const ALL: [Regressor; 7] = [
        Regressor::Airspeed,
        Regressor::Alpha,
        Regressor::Q,
        Regressor::QHat,
        Regressor::Theta,
        Regressor::Elevator,
        Regressor::Bias,
    ];
    /// The short name used in parameter names: `V`, `alpha`, `q`, `qhat`, `theta`, `de`, `0`;
    /// an expression regressor's label.
    pub fn short_name(&self) -> &str {
        match self {
            Regressor::Airspeed => "V",
            Regressor::Alpha => "alpha",
            Regressor::Q => "q",
            Regressor::QHat => "qhat",
            Regressor::Theta => "theta",
            Regressor::Elevator => "de",
            Regressor::Bias => "0",
            Regressor::Expr(e) => &e.label,
        }
    }
    /// Parses `airspeed` | `V`, `alpha`, `q`, `qhat`, `theta`, `elevator` | `de`, `bias`;
    /// any other text is an expression over signals (a plain signal name such as `w` or
    /// `thrust` included), labelled by its canonical text.
    pub fn parse(s: &str) -> Result<Regressor, IdentError> {
        match s.trim() {
            "airspeed" | "V" => Ok(Regressor::Airspeed),
            "alpha" => Ok(Regressor::Alpha),
            "q" => Ok(Regressor::Q),
            "qhat" => Ok(Regressor::QHat),
            "theta" => Ok(Regressor::Theta),
            "elevator" | "de" => Ok(Regressor::Elevator),
            "bias" => Ok(Regressor::Bias),
            _ => {
                let expr =
                    crate::expr::Expr::parse(s).map_err(|e| IdentError::UnknownName {
                        what: "regressor",
                        name: s.to_string(),
                        expected: format!(
                            "airspeed (V), alpha, q, qhat, theta, elevator (de), bias, or an expression of signals ({e})"
                        ),
                    })?;
                Ok(Regressor::expression(expr, None))
            }
        }
    }
    /// An expression regressor, labelled `label` or else by the expression's canonical text.
    pub fn expression(expr: crate::expr::Expr, label: Option<String>) -> Regressor {
        let label = label.unwrap_or_else(|| expr.label());
        Regressor::Expr(ExprRegressor { expr, label })
    }
}

impl fmt::Display for Regressor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

/// One equation to estimate: `output = sum_k theta_k regressor_k`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EquationSpec {
    /// Equation name, the prefix of its parameter names (`Z`, `M`, `X`, `CZ`, ...).
    pub name: String,
    /// Left-hand side.
    pub output: OutputKind,
    /// Regressors, in column order.
    pub regressors: Vec<Regressor>,
}

impl EquationSpec {
    /// The parameter names: `name + "_" + short name` of each regressor.
    pub fn parameter_names(&self) -> Vec<String> {
        self.regressors
            .iter()
            .map(|r| format!("{}_{}", self.name, r.short_name()))
            .collect()
    }
}

/// Mass, inertia and geometry (needed for the coefficient form and `qhat`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MassGeometry {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Pitch inertia, kg m^2.
    pub iyy_kg_m2: f64,
    /// Wing reference area, m^2.
    pub wing_area_m2: f64,
    /// Mean aerodynamic chord, m.
    pub mean_chord_m: f64,
}

impl MassGeometry {
    fn check(&self) -> Result<(), IdentError> {
        for (k, v) in [
            ("mass_kg", self.mass_kg),
            ("iyy_kg_m2", self.iyy_kg_m2),
            ("wing_area_m2", self.wing_area_m2),
            ("mean_chord_m", self.mean_chord_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(IdentError::Spec(format!(
                    "aircraft `{k}` = {v} must be a positive, finite number"
                )));
            }
        }
        Ok(())
    }
}

/// A named expression: a derived signal (`[data.derived]`), a state equation (`[[state]]`)
/// or an observation (`[[observation]]`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NamedExpr {
    /// The name it defines.
    pub name: String,
    /// Its value (a derived signal, a state's time derivative, an observed output).
    pub expr: crate::expr::Expr,
}

/// Parameters held fixed, and the start values and bounds of output error, by parameter
/// name (`Z_q`, `M_alpha2`).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ParameterSettings {
    /// Parameters held at a value, not estimated (every method).
    pub fixed: BTreeMap<String, f64>,
    /// Output-error start values (default: the equation-error estimates).
    pub start: BTreeMap<String, f64>,
    /// Output-error bounds `[low, high]` (bounded Gauss-Newton).
    pub bounds: BTreeMap<String, [f64; 2]>,
}

/// The settings of the methods that read more than the equations.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MethodSettings {
    /// Output error: the measured signals matched (states, equation outputs, observations);
    /// empty: the states.
    pub outputs: Vec<String>,
    /// Output error: estimate the initial state of each record (else the first measured
    /// sample).
    pub estimate_initial_states: bool,
    /// Instrumental variables: the signals whose lagged copies are the instruments; empty:
    /// the loaded excitation.
    pub instruments: Vec<String>,
    /// Fourier-transform regression: the band, rad/s; `None`: the excited band.
    pub ftr_band_rad_s: Option<[f64; 2]>,
    /// Output error: how an unstable model is simulated
    /// ([`crate::output_error::Stabilise`]).
    pub stabilise: crate::output_error::Stabilise,
    /// Output error: the feedback gain of stabilised output error, 1/s; `None`: from the
    /// start model.
    pub feedback_gain_per_s: Option<f64>,
    /// Equation error (`ls`, `iv`): signals held between samples (zero-order hold); when
    /// not empty, the regression is made at mid-samples ([`crate::data::mid_sample`]).
    pub held_inputs: Vec<String>,
}

/// What to estimate: the one model specification every method reads.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EstimationSpec {
    /// The equations (each estimated on its own).
    pub equations: Vec<EquationSpec>,
    /// Reference airspeed V0, m/s (for `az/V0` and the airspeed regressor `V - V0`); `None`:
    /// the mean airspeed over all samples of all manoeuvres.
    pub airspeed_ref_mps: Option<f64>,
    /// Mass and geometry (coefficient form and `qhat`).
    pub aircraft: Option<MassGeometry>,
    /// How `qdot`, `alphadot`, `Vdot` (and `deriv(x)`) are obtained when a manoeuvre has no
    /// such column.
    pub differentiation: Differentiation,
    /// Signals computed from others, in order (`alpha = atan(w / 44.5695)`), SI; added to
    /// every manoeuvre before estimation ([`crate::data::with_derived`]).
    pub derived: Vec<NamedExpr>,
    /// Output error: the state equations (`wdot = Z + 44.5695*q`); empty: the canonical
    /// states of the `alphadot`, `qdot`, `vdot` equations.
    pub states: Vec<NamedExpr>,
    /// Output error: matched outputs written as expressions of states, signals, equations.
    pub observations: Vec<NamedExpr>,
    /// Fixed parameters, start values, bounds.
    pub parameters: ParameterSettings,
    /// Method settings (output error, IV, FTR).
    pub settings: MethodSettings,
    /// Equations whose regressors are chosen from candidates first
    /// ([`crate::structure::determine`]: stepwise regression or orthogonal functions).
    pub structure: Vec<crate::structure::StructureSpec>,
}

impl EstimationSpec {
    /// True when the spec is today's closed model: canonical regressors and outputs only, no
    /// derived signals, states, observations, fixed parameters or bounds (the linear output
    /// error handles it).
    pub fn is_canonical(&self) -> bool {
        self.derived.is_empty()
            && self.states.is_empty()
            && self.observations.is_empty()
            && self.parameters.fixed.is_empty()
            && self.parameters.bounds.is_empty()
            && self.equations.iter().all(|e| {
                !matches!(
                    e.output,
                    OutputKind::Expr(_) | OutputKind::CL | OutputKind::CD
                ) && !e.regressors.iter().any(|r| matches!(r, Regressor::Expr(_)))
            })
    }
}

impl EstimationSpec {
    /// The classical short-period model (the ATTAS README's): `Z` with output `z_output`
    /// (`alphadot` or `az/V0`) and `M` with output `qdot`, both on alpha, q, elevator and a
    /// bias, so the parameters are `Z_alpha, Z_q, Z_de, Z_0, M_alpha, M_q, M_de, M_0`.
    /// V0 from the data, no aircraft data, default differentiation.
    pub fn short_period(z_output: OutputKind) -> Self {
        let regs = vec![
            Regressor::Alpha,
            Regressor::Q,
            Regressor::Elevator,
            Regressor::Bias,
        ];
        EstimationSpec {
            equations: vec![
                EquationSpec {
                    name: "Z".into(),
                    output: z_output,
                    regressors: regs.clone(),
                },
                EquationSpec {
                    name: "M".into(),
                    output: OutputKind::Qdot,
                    regressors: regs,
                },
            ],
            airspeed_ref_mps: None,
            aircraft: None,
            differentiation: Differentiation::default(),
            ..Default::default()
        }
    }
}

/// One estimated parameter.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Parameter {
    /// Name (`Z_alpha`, `M_de`, ...).
    pub name: String,
    /// Equation it belongs to.
    pub equation: String,
    /// Estimate, SI per rad.
    pub estimate: f64,
    /// Ordinary standard error.
    pub std_error: f64,
    /// Standard error corrected for coloured residuals.
    pub std_error_colored: f64,
    /// Held at its value, not estimated (its standard errors are NaN).
    #[cfg_attr(feature = "serde", serde(default))]
    pub fixed: bool,
}

/// Fit diagnostics of one equation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EquationFit {
    /// Equation name.
    pub name: String,
    /// Left-hand side.
    pub output: OutputKind,
    /// All regressors of the equation, in column order.
    pub terms: Vec<Regressor>,
    /// Number of rows (all manoeuvres).
    pub samples: usize,
    /// Coefficient of determination.
    pub r_squared: f64,
    /// RMS residual, in the output's SI unit.
    pub residual_rms: f64,
    /// Condition number of the column-scaled regressor matrix.
    pub condition_number: f64,
    /// Largest variance-inflation factor.
    pub max_vif: f64,
    /// Short names of the non-constant regressors (those with a VIF and a correlation row).
    pub regressors: Vec<String>,
    /// VIF of each of `regressors`.
    pub vif: Vec<f64>,
    /// Correlation matrix of `regressors`.
    pub correlation: Vec<Vec<f64>>,
    /// Largest lag of the coloured-residual correction.
    pub max_lag: usize,
}

impl EquationFit {
    /// The fit record of equation `eq` solved by `sol`: fit statistics and the regressor
    /// diagnostics of the solution; `samples` rows, coloured-residual lag `max_lag`.
    pub(crate) fn from_solution(
        eq: &EquationSpec,
        sol: &LsSolution,
        samples: usize,
        max_lag: usize,
    ) -> Self {
        let prefix = format!("{}_", eq.name);
        EquationFit {
            name: eq.name.clone(),
            output: eq.output.clone(),
            terms: eq.regressors.clone(),
            samples,
            r_squared: sol.r_squared,
            residual_rms: sol.residual_rms,
            condition_number: sol.condition_number,
            max_vif: sol.diagnostics.max_vif,
            regressors: sol
                .diagnostics
                .regressors
                .iter()
                .map(|n| n.strip_prefix(&prefix).unwrap_or(n).to_string())
                .collect(),
            vif: sol.diagnostics.vif.clone(),
            correlation: sol.diagnostics.correlation.clone(),
            max_lag,
        }
    }
}

/// The result of [`estimate`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimates {
    /// All parameters, equation by equation, regressor order.
    pub parameters: Vec<Parameter>,
    /// Per-equation diagnostics.
    pub equations: Vec<EquationFit>,
    /// Warnings (collinearity with numbers, missing bias, ...).
    pub warnings: Vec<String>,
    /// The reference airspeed V0 used, m/s (NaN when neither given nor measurable).
    pub airspeed_ref_mps: f64,
    /// The full solution of each equation, in equation order (covariances, residuals).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub solutions: Vec<LsSolution>,
    /// The frequency band a frequency-domain method used, rad/s (`None` in the time domain).
    #[cfg_attr(feature = "serde", serde(default))]
    pub band_rad_s: Option<[f64; 2]>,
    /// Eigenvalues `[re, im]` of the identified state matrix, where the method integrates a
    /// model (output error); empty otherwise.
    #[cfg_attr(feature = "serde", serde(default))]
    pub eigenvalues: Vec<[f64; 2]>,
    /// The structure determination of the equations that had candidates (set by the caller
    /// that ran [`crate::structure::determine`]); empty otherwise.
    #[cfg_attr(feature = "serde", serde(default))]
    pub structure: Vec<crate::structure::EquationStructure>,
    /// The differentiator used for the derivative signals not measured, one entry per
    /// sample rate (set by the caller, [`crate::diff::used`]); empty when nothing was
    /// differentiated.
    #[cfg_attr(feature = "serde", serde(default))]
    pub derivatives: Vec<crate::diff::DerivativeUsed>,
    /// Output error (the linear and the nonlinear engine) and filter error: the measured
    /// output each equation was fitted through and the model's (simulated, or for filter
    /// error the filter's one-step prediction), all records stacked in order; empty for the
    /// regression methods, whose fits are the `output` and `residuals` of
    /// [`Estimates::solutions`].
    #[cfg_attr(feature = "serde", serde(skip))]
    pub output_fits: Vec<OutputFit>,
}

/// The measured and the simulated output of one equation of an output-error fit
/// ([`Estimates::output_fits`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OutputFit {
    /// The equation's name.
    pub equation: String,
    /// The state output it is matched on (`V`, `alpha`, `q`, `theta`).
    pub output: String,
    /// The measured output, all records stacked (SI units, rad).
    pub measured: Vec<f64>,
    /// The model's output at the same samples: simulated, or with `one_step_prediction` the
    /// filter's prediction from the previous sample (filter error; a record's first sample,
    /// where the filter starts from the measurement, is the measurement).
    pub model: Vec<f64>,
    /// True when `model` is a one-step prediction (filter error), not a simulation.
    pub one_step_prediction: bool,
}

impl Estimates {
    /// A parameter by name.
    pub fn get(&self, name: &str) -> Option<&Parameter> {
        self.parameters.iter().find(|p| p.name == name)
    }
    /// The fit of an equation by name.
    pub fn equation(&self, name: &str) -> Option<&EquationFit> {
        self.equations.iter().find(|e| e.name == name)
    }
}

/// A regression ready for the solver: `z = H theta`, stacked over manoeuvres.
#[derive(Debug, Clone, PartialEq)]
pub struct Regression {
    /// Equation name.
    pub equation: String,
    /// Parameter names (columns of `h`).
    pub names: Vec<String>,
    /// Regressor matrix, rows = samples of all manoeuvres in order.
    pub h: Mat<f64>,
    /// Output.
    pub z: Vec<f64>,
    /// Rows per manoeuvre.
    pub segments: Vec<usize>,
}

/// Signals of one manoeuvre with the derived ones (qdot, alphadot, Vdot, qbar) filled in.
#[derive(Debug, Clone)]
pub(crate) struct Prepared<'a> {
    /// The manoeuvre.
    pub manoeuvre: &'a Manoeuvre,
    derived: BTreeMap<Signal, Vec<f64>>,
}

impl<'a> Prepared<'a> {
    /// Prepares `m`: every derivative signal (qdot, alphadot, vdot) missing from `m` whose
    /// source (q, alpha, airspeed) is present is differentiated with `diff`; `qbar` is formed
    /// from density and airspeed when missing.
    pub fn new(
        m: &'a Manoeuvre,
        diff: &Differentiation,
        needed: &[Signal],
    ) -> Result<Self, IdentError> {
        let mut derived = BTreeMap::new();
        let dt = m.dt_s();
        for (target, source) in [
            (Signal::Qdot, Signal::Q),
            (Signal::Alphadot, Signal::Alpha),
            (Signal::Vdot, Signal::Airspeed),
        ] {
            if needed.contains(&target) && m.signal(target).is_none() {
                if let Some(y) = m.signal(source) {
                    let d = diff.differentiate(y, dt).map_err(|e| {
                        IdentError::data(&m.name, Some(source.name()), None, None, e.to_string())
                    })?;
                    derived.insert(target, d);
                }
            }
        }
        if needed.contains(&Signal::Qbar) && m.signal(Signal::Qbar).is_none() {
            if let (Some(rho), Some(v)) = (m.signal(Signal::Density), m.signal(Signal::Airspeed)) {
                derived.insert(
                    Signal::Qbar,
                    rho.iter().zip(v).map(|(r, v)| 0.5 * r * v * v).collect(),
                );
            }
        }
        Ok(Prepared {
            manoeuvre: m,
            derived,
        })
    }

    /// A signal (measured or derived).
    pub fn get(&self, s: Signal) -> Option<&[f64]> {
        self.manoeuvre
            .signal(s)
            .or_else(|| self.derived.get(&s).map(Vec::as_slice))
    }

    /// A signal by name (canonical, measured or derived, or one of the manoeuvre's named).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        match Signal::parse(name) {
            Ok(s) => self.get(s),
            Err(_) => self.manoeuvre.named.get(name).map(Vec::as_slice),
        }
    }

    /// Evaluates an expression over this manoeuvre; a missing name is a
    /// [`IdentError::MissingSignal`] of equation `eq`, `needed_for` what.
    pub fn eval(
        &self,
        expr: &crate::expr::Expr,
        eq: &str,
        needed_for: &str,
        diff: &Differentiation,
    ) -> Result<Vec<f64>, IdentError> {
        let m = self.manoeuvre;
        crate::data::eval_with(expr, m.len(), m.dt_s(), |n| self.column(n), diff).map_err(|e| {
            match e {
                crate::data::EvalError::Unknown(name) => IdentError::MissingSignal {
                    equation: eq.to_string(),
                    manoeuvre: m.name.clone(),
                    signal: name,
                    needed_for: needed_for.to_string(),
                },
                crate::data::EvalError::Ident(e) => e,
            }
        })
    }
}

pub(crate) fn needed_signals(spec: &EstimationSpec) -> Vec<Signal> {
    let mut v = Vec::new();
    for eq in &spec.equations {
        match eq.output {
            OutputKind::Qdot | OutputKind::Cm => v.push(Signal::Qdot),
            OutputKind::Alphadot => v.push(Signal::Alphadot),
            OutputKind::Vdot => v.push(Signal::Vdot),
            _ => {}
        }
        if eq.output.is_coefficient() {
            v.push(Signal::Qbar);
        }
        let exprs = eq
            .regressors
            .iter()
            .filter_map(|r| match r {
                Regressor::Expr(e) => Some(&e.expr),
                _ => None,
            })
            .chain(match &eq.output {
                OutputKind::Expr(e) => Some(e),
                _ => None,
            });
        for e in exprs {
            v.extend(e.names().iter().filter_map(|n| Signal::parse(n).ok()));
        }
    }
    v
}

fn need<'b>(
    p: &'b Prepared<'_>,
    s: Signal,
    eq: &EquationSpec,
    needed_for: &str,
) -> Result<&'b [f64], IdentError> {
    p.get(s).ok_or_else(|| IdentError::MissingSignal {
        equation: eq.name.clone(),
        manoeuvre: p.manoeuvre.name.clone(),
        signal: match (s, needed_for) {
            (Signal::Qbar, _) => "qbar (or density and airspeed)".to_string(),
            (Signal::Qdot, _) => "qdot (or q to differentiate)".to_string(),
            (Signal::Alphadot, _) => "alphadot (or alpha to differentiate)".to_string(),
            (Signal::Vdot, _) => "vdot (or airspeed to differentiate)".to_string(),
            _ => s.name().to_string(),
        },
        needed_for: needed_for.to_string(),
    })
}

/// The reference airspeed: `spec.airspeed_ref_mps`, else the mean airspeed over all samples
/// of all manoeuvres that have an airspeed signal (`None` when none has).
pub fn reference_airspeed(manoeuvres: &[Manoeuvre], spec: &EstimationSpec) -> Option<f64> {
    if let Some(v) = spec.airspeed_ref_mps {
        return Some(v);
    }
    let (mut s, mut n) = (0.0, 0usize);
    for m in manoeuvres {
        if let Some(v) = m.signal(Signal::Airspeed) {
            s += v.iter().sum::<f64>();
            n += v.len();
        }
    }
    (n > 0).then(|| s / n as f64)
}

pub(crate) fn check_spec(spec: &EstimationSpec) -> Result<(), IdentError> {
    if spec.equations.is_empty() {
        return Err(IdentError::Spec("no equations to estimate".into()));
    }
    for (i, eq) in spec.equations.iter().enumerate() {
        if eq.name.trim().is_empty() {
            return Err(IdentError::Spec(format!(
                "equation {} has an empty name",
                i + 1
            )));
        }
        if spec.equations[..i].iter().any(|e| e.name == eq.name) {
            return Err(IdentError::Spec(format!(
                "equation name `{}` is used twice",
                eq.name
            )));
        }
        if eq.regressors.is_empty() {
            return Err(IdentError::Spec(format!(
                "equation `{}` has no regressors",
                eq.name
            )));
        }
        for (k, r) in eq.regressors.iter().enumerate() {
            if eq.regressors[..k]
                .iter()
                .any(|o| o == r || o.short_name() == r.short_name())
            {
                return Err(IdentError::Spec(format!(
                    "equation `{}`: regressor `{}` is listed twice",
                    eq.name,
                    r.short_name()
                )));
            }
        }
        let needs_aircraft = eq.output.is_coefficient() || eq.regressors.contains(&Regressor::QHat);
        if needs_aircraft && spec.aircraft.is_none() {
            return Err(IdentError::Spec(format!(
                "equation `{}` (output {}{}) needs the aircraft's mass, inertia and geometry ([aircraft] mass_kg, iyy_kg_m2, wing_area_m2, mean_chord_m)",
                eq.name,
                eq.output,
                if eq.regressors.contains(&Regressor::QHat) { ", regressor qhat" } else { "" }
            )));
        }
    }
    if let Some(a) = &spec.aircraft {
        a.check()?;
    }
    let names: Vec<String> = spec
        .equations
        .iter()
        .flat_map(EquationSpec::parameter_names)
        .collect();
    for (what, keys) in [
        ("fixed", spec.parameters.fixed.keys().collect::<Vec<_>>()),
        ("start", spec.parameters.start.keys().collect()),
        ("bounds", spec.parameters.bounds.keys().collect()),
    ] {
        if let Some(k) = keys.into_iter().find(|k| !names.contains(k)) {
            return Err(IdentError::Spec(format!(
                "{what}: `{k}` is not a parameter of the model (parameters: {})",
                names.join(", ")
            )));
        }
    }
    for (k, v) in &spec.parameters.fixed {
        if !v.is_finite() {
            return Err(IdentError::Spec(format!(
                "fixed: `{k}` = {v} is not a finite number"
            )));
        }
    }
    for eq in &spec.equations {
        if eq
            .parameter_names()
            .iter()
            .all(|n| spec.parameters.fixed.contains_key(n))
        {
            return Err(IdentError::Spec(format!(
                "equation `{}`: every parameter is fixed; nothing to estimate",
                eq.name
            )));
        }
    }
    if let Some(v) = spec.airspeed_ref_mps {
        if !(v.is_finite() && v > 0.0) {
            return Err(IdentError::Spec(format!(
                "airspeed_ref_mps = {v} must be a positive, finite airspeed"
            )));
        }
    }
    Ok(())
}

/// Builds the regression of `eq` over `prepared` manoeuvres (stacked rows).
/// `v0` is the reference airspeed (needed by `az/V0` and the airspeed regressor).
pub(crate) fn build_regression_prepared(
    prepared: &[Prepared<'_>],
    eq: &EquationSpec,
    v0: Option<f64>,
    aircraft: Option<&MassGeometry>,
    diff: &Differentiation,
) -> Result<Regression, IdentError> {
    let needs_v0 =
        eq.output == OutputKind::AzOverV0 || eq.regressors.contains(&Regressor::Airspeed);
    let v0 = match (needs_v0, v0) {
        (true, None) => {
            return Err(IdentError::Spec(format!(
                "equation `{}` needs the reference airspeed V0: give airspeed_ref_mps or an airspeed signal",
                eq.name
            )))
        }
        (_, v) => v.unwrap_or(f64::NAN),
    };
    let rows: usize = prepared.iter().map(|p| p.manoeuvre.len()).sum();
    let p = eq.regressors.len();
    let mut z = Vec::with_capacity(rows);
    let mut h = Mat::<f64>::zeros(rows, p);
    let mut segments = Vec::with_capacity(prepared.len());
    let mut start = 0;
    let out_name = format!("output {}", eq.output);
    for pm in prepared {
        let n = pm.manoeuvre.len();
        segments.push(n);
        // Output.
        match eq.output {
            OutputKind::AzOverV0 => {
                let az = need(pm, Signal::Az, eq, &out_name)?;
                z.extend(az.iter().map(|a| a / v0));
            }
            OutputKind::Alphadot => {
                let ad = need(pm, Signal::Alphadot, eq, &out_name)?;
                let q = need(pm, Signal::Q, eq, &out_name)?;
                z.extend(ad.iter().zip(q).map(|(a, q)| a - q));
            }
            OutputKind::Qdot => z.extend_from_slice(need(pm, Signal::Qdot, eq, &out_name)?),
            OutputKind::Axk => z.extend_from_slice(need(pm, Signal::Axk, eq, &out_name)?),
            OutputKind::Vdot => z.extend_from_slice(need(pm, Signal::Vdot, eq, &out_name)?),
            OutputKind::Expr(ref e) => {
                z.extend(pm.eval(e, &eq.name, &out_name, diff)?);
            }
            OutputKind::CL | OutputKind::CD => {
                let ac = aircraft.ok_or_else(|| {
                    IdentError::Spec(format!("equation `{}` needs [aircraft] data", eq.name))
                })?;
                let qbar = need(pm, Signal::Qbar, eq, &out_name)?;
                let ax = need(pm, Signal::Ax, eq, &out_name)?;
                let az = need(pm, Signal::Az, eq, &out_name)?;
                let alpha = need(pm, Signal::Alpha, eq, &out_name)?;
                let k = ac.mass_kg / ac.wing_area_m2;
                for i in 0..n {
                    let qb = qbar[i];
                    if qb.is_nan() || qb <= 0.0 {
                        return Err(IdentError::data(
                            &pm.manoeuvre.name,
                            Some("qbar"),
                            Some(i + 1),
                            None,
                            format!("dynamic pressure {qb} Pa is not positive (coefficient form)"),
                        ));
                    }
                    let (cz, cx) = (k * az[i] / qb, k * ax[i] / qb);
                    let (sa, ca) = alpha[i].sin_cos();
                    z.push(if eq.output == OutputKind::CL {
                        -cz * ca + cx * sa
                    } else {
                        -cx * ca - cz * sa
                    });
                }
            }
            OutputKind::CZ | OutputKind::CX | OutputKind::Cm => {
                let ac = aircraft.ok_or_else(|| {
                    IdentError::Spec(format!("equation `{}` needs [aircraft] data", eq.name))
                })?;
                let qbar = need(pm, Signal::Qbar, eq, &out_name)?;
                let (sig, k) = match eq.output {
                    OutputKind::CZ => (Signal::Az, ac.mass_kg / ac.wing_area_m2),
                    OutputKind::CX => (Signal::Ax, ac.mass_kg / ac.wing_area_m2),
                    _ => (
                        Signal::Qdot,
                        ac.iyy_kg_m2 / (ac.wing_area_m2 * ac.mean_chord_m),
                    ),
                };
                let y = need(pm, sig, eq, &out_name)?;
                for (i, (yv, qb)) in y.iter().zip(qbar).enumerate() {
                    if qb.is_nan() || *qb <= 0.0 {
                        return Err(IdentError::data(
                            &pm.manoeuvre.name,
                            Some("qbar"),
                            Some(i + 1),
                            None,
                            format!("dynamic pressure {qb} Pa is not positive (coefficient form)"),
                        ));
                    }
                    z.push(k * yv / qb);
                }
            }
        }
        // Regressors.
        for (j, r) in eq.regressors.iter().enumerate() {
            let rname = format!("regressor {}", r.short_name());
            let mut col = h.col_mut(j);
            match r {
                Regressor::Bias => {
                    for i in 0..n {
                        col[start + i] = 1.0;
                    }
                }
                Regressor::Expr(e) => {
                    let y = pm.eval(&e.expr, &eq.name, &rname, diff)?;
                    for i in 0..n {
                        col[start + i] = y[i];
                    }
                }
                Regressor::Airspeed => {
                    let v = need(pm, Signal::Airspeed, eq, &rname)?;
                    for i in 0..n {
                        col[start + i] = v[i] - v0;
                    }
                }
                Regressor::QHat => {
                    let c = aircraft.map(|a| a.mean_chord_m).ok_or_else(|| {
                        IdentError::Spec(format!(
                            "equation `{}`: regressor qhat needs [aircraft] mean_chord_m",
                            eq.name
                        ))
                    })?;
                    let q = need(pm, Signal::Q, eq, &rname)?;
                    let v = need(pm, Signal::Airspeed, eq, &rname)?;
                    for i in 0..n {
                        if v[i].is_nan() || v[i] <= 0.0 {
                            return Err(IdentError::data(
                                &pm.manoeuvre.name,
                                Some("airspeed"),
                                Some(i + 1),
                                None,
                                format!("airspeed {} m/s is not positive (regressor qhat)", v[i]),
                            ));
                        }
                        col[start + i] = q[i] * c / (2.0 * v[i]);
                    }
                }
                _ => {
                    let s = match r {
                        Regressor::Alpha => Signal::Alpha,
                        Regressor::Q => Signal::Q,
                        Regressor::Theta => Signal::Theta,
                        _ => Signal::Elevator,
                    };
                    let y = need(pm, s, eq, &rname)?;
                    for i in 0..n {
                        col[start + i] = y[i];
                    }
                }
            }
        }
        start += n;
    }
    Ok(Regression {
        equation: eq.name.clone(),
        names: eq.parameter_names(),
        h,
        z,
        segments,
    })
}

/// Builds the regression of `eq` from the manoeuvres (differentiating where needed): the
/// public regressor-matrix builder that other estimators reuse.
pub fn build_regression(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    eq: &EquationSpec,
) -> Result<Regression, IdentError> {
    let manoeuvres = &*crate::data::equation_error_records(manoeuvres, spec)?;
    let needed = needed_signals(spec);
    let prepared = manoeuvres
        .iter()
        .map(|m| Prepared::new(m, &spec.differentiation, &needed))
        .collect::<Result<Vec<_>, _>>()?;
    build_regression_prepared(
        &prepared,
        eq,
        reference_airspeed(manoeuvres, spec),
        spec.aircraft.as_ref(),
        &spec.differentiation,
    )
}

/// Every equation's regression as [`estimate`] solves it (derived signals, mid-sample
/// records, differentiation, fixed parameters moved to the output), and the reference
/// airspeed used: the one path that [`estimate`] and [`crate::scatter::predict`] share.
pub(crate) fn free_regressions(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> Result<(Vec<FreeRegression>, Option<f64>), IdentError> {
    let manoeuvres = &*crate::data::equation_error_records(manoeuvres, spec)?;
    let needed = needed_signals(spec);
    let prepared = manoeuvres
        .iter()
        .map(|m| Prepared::new(m, &spec.differentiation, &needed))
        .collect::<Result<Vec<_>, _>>()?;
    let v0 = reference_airspeed(manoeuvres, spec);
    let regressions = spec
        .equations
        .iter()
        .map(|eq| {
            build_regression_prepared(
                &prepared,
                eq,
                v0,
                spec.aircraft.as_ref(),
                &spec.differentiation,
            )
            .map(|r| r.without_fixed(&spec.parameters.fixed))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((regressions, v0))
}

/// Equation-error least-squares estimation of every equation of `spec` from the stacked
/// `manoeuvres`.
///
/// * Outputs: `az/V0` is `a_z / V0`; `alphadot` regresses `alphadot - q` (the q coefficient is
///   `Z_q`); `qdot`, `axk`, `vdot` as measured; `CZ = m a_z/(qbar S)`, `CX = m a_x/(qbar S)`,
///   `Cm = Iyy qdot/(qbar S c)` with `qbar` from its column, else `0.5 rho V^2`.
/// * `qdot`, `alphadot`, `vdot` come from their columns when a manoeuvre has them, else by
///   smoothed differentiation ([`Differentiation`]) of q, alpha, airspeed, each manoeuvre
///   on its own.
/// * Regressors: `airspeed` is `V - V0`, `qhat` is `q c / (2 V)`; the others are the signals
///   as given. Without a `bias` regressor, nothing removes trim values, so the signals must
///   then be deviations from the reference (a warning says so).
/// * Errors: missing signals (naming equation, manoeuvre, signal), too few samples or
///   collinear regressors (naming them); warnings for near-collinearity with numbers.
///
/// ```
/// use ident_ls::{estimate, EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
/// use std::collections::BTreeMap;
///
/// // qdot = -4 alpha - 6 de, noise-free and measured: the estimates are exact.
/// let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.02).collect();
/// let alpha: Vec<f64> = t.iter().map(|t| 0.01 * (1.3 * t).sin()).collect();
/// let de: Vec<f64> = t.iter().map(|t| 0.02 * (0.7 * t).cos()).collect();
/// let qdot: Vec<f64> = alpha.iter().zip(&de).map(|(a, d)| -4.0 * a - 6.0 * d).collect();
/// let signals = BTreeMap::from([(Signal::Alpha, alpha), (Signal::Elevator, de), (Signal::Qdot, qdot)]);
/// let m = Manoeuvre::new("example", t, signals)?;
/// let spec = EstimationSpec {
///     equations: vec![EquationSpec {
///         name: "M".into(),
///         output: OutputKind::Qdot,
///         regressors: vec![Regressor::Alpha, Regressor::Elevator],
///     }],
///     airspeed_ref_mps: None,
///     aircraft: None,
///     differentiation: Default::default(),
///     ..Default::default()
/// };
/// let est = estimate(&[m], &spec)?;
/// assert!((est.get("M_de").unwrap().estimate + 6.0).abs() < 1e-9);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
pub fn estimate(manoeuvres: &[Manoeuvre], spec: &EstimationSpec) -> Result<Estimates, IdentError> {
    check_spec(spec)?;
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to estimate from".into()));
    }
    let (regressions, v0) = free_regressions(manoeuvres, spec)?;
    let mut parameters = Vec::new();
    let mut equations = Vec::new();
    let mut warnings = Vec::new();
    let mut solutions = Vec::new();
    // The equations share regressor columns: their transforms in the coloured-residual sums
    // are computed once (`lagsum::with_column_spectra_cache`), and equations on the same
    // regressor matrix share its factorisation (`solve_shared`). No result changes.
    let solved = crate::lagsum::with_column_spectra_cache(|| solve_shared(spec, &regressions))?;
    for ((eq, reg), sol) in spec.equations.iter().zip(regressions).zip(solved) {
        parameters.extend(reg.parameters(&eq.name, &sol));
        if !eq.regressors.contains(&Regressor::Bias) {
            warnings.push(format!(
                "equation `{}` has no bias regressor: the signals are used as given, so they must be deviations from the reference condition (trim offsets otherwise bias the estimates)",
                eq.name
            ));
        }
        warnings.extend(sol.collinearity_warnings(&eq.name));
        equations.push(EquationFit::from_solution(
            eq,
            &sol,
            sol.samples,
            sol.max_lag,
        ));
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

/// The least-squares solution of every equation, in order; equations whose regressor
/// matrices are the same (segments and every value, bit for bit) are solved together
/// by [`crate::solve::least_squares_shared`], which gives each the solution and the error
/// [`least_squares_segments`] gives it alone. The first error in equation order is returned.
fn solve_shared(
    spec: &EstimationSpec,
    regressions: &[FreeRegression],
) -> Result<Vec<LsSolution>, IdentError> {
    // (the parameter names differ, `Z_alpha` and `M_alpha`: the matrix is what is shared)
    let same = |a: &Regression, b: &Regression| {
        a.segments == b.segments
            && a.h.nrows() == b.h.nrows()
            && a.h.ncols() == b.h.ncols()
            && (0..a.h.ncols()).all(|j| {
                a.h.col(j)
                    .iter()
                    .zip(b.h.col(j).iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            })
    };
    // groups[g]: the equations of group g, in order; each group is solved at its first
    // equation
    let mut group_of = vec![usize::MAX; regressions.len()];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in 0..regressions.len() {
        let found = groups
            .iter()
            .position(|g| same(&regressions[g[0]].regression, &regressions[i].regression));
        match found {
            Some(g) => groups[g].push(i),
            None => groups.push(vec![i]),
        }
        group_of[i] = found.unwrap_or(groups.len() - 1);
    }
    let mut slots: Vec<Option<Result<LsSolution, IdentError>>> =
        (0..regressions.len()).map(|_| None).collect();
    let mut out = Vec::with_capacity(regressions.len());
    for i in 0..regressions.len() {
        if slots[i].is_none() {
            let g = &groups[group_of[i]];
            let reg = &regressions[g[0]].regression;
            if g.len() == 1 {
                slots[i] = Some(least_squares_segments(
                    reg.h.as_ref(),
                    &reg.z,
                    &reg.names,
                    &reg.segments,
                    &spec.equations[i].name,
                ));
            } else {
                let zs: Vec<&[f64]> = g
                    .iter()
                    .map(|&k| &regressions[k].regression.z[..])
                    .collect();
                let names: Vec<&[String]> = g
                    .iter()
                    .map(|&k| &regressions[k].regression.names[..])
                    .collect();
                let equations: Vec<&str> =
                    g.iter().map(|&k| spec.equations[k].name.as_str()).collect();
                let solved = crate::solve::least_squares_shared(
                    reg.h.as_ref(),
                    &zs,
                    &names,
                    &reg.segments,
                    &equations,
                )?;
                for (&k, sol) in g.iter().zip(solved) {
                    slots[k] = Some(sol);
                }
            }
        }
        out.push(
            slots[i]
                .take()
                .expect("solved at its group's first equation")?,
        );
    }
    Ok(out)
}

/// A regression with its fixed parameters moved to the output: `z - sum_f theta_f h_f`
/// over the free columns (the fixed ones kept, in model order, to report them).
#[derive(Debug, Clone)]
pub(crate) struct FreeRegression {
    /// The regression of the free parameters.
    pub regression: Regression,
    /// Every parameter in model order: its name and `Some(value)` when fixed.
    pub all: Vec<(String, Option<f64>)>,
}

impl Regression {
    /// Moves the columns of parameters in `fixed` to the output (bit-identical to `self`
    /// when none is fixed).
    pub(crate) fn without_fixed(self, fixed: &BTreeMap<String, f64>) -> FreeRegression {
        let all: Vec<(String, Option<f64>)> = self
            .names
            .iter()
            .map(|n| (n.clone(), fixed.get(n).copied()))
            .collect();
        if all.iter().all(|(_, f)| f.is_none()) {
            return FreeRegression {
                regression: self,
                all,
            };
        }
        let mut z = self.z;
        let free: Vec<usize> = (0..all.len()).filter(|&j| all[j].1.is_none()).collect();
        for (j, (_, f)) in all.iter().enumerate() {
            if let Some(v) = f {
                let col = self.h.col(j);
                for (i, zi) in z.iter_mut().enumerate() {
                    *zi -= v * col[i];
                }
            }
        }
        let h = Mat::from_fn(self.h.nrows(), free.len(), |i, k| self.h[(i, free[k])]);
        FreeRegression {
            regression: Regression {
                equation: self.equation,
                names: free.iter().map(|&j| all[j].0.clone()).collect(),
                h,
                z,
                segments: self.segments,
            },
            all,
        }
    }
}

impl FreeRegression {
    /// The parameters of equation `eq` in model order: the free ones from `sol`, the fixed
    /// ones at their values with NaN standard errors.
    pub(crate) fn parameters(&self, eq: &str, sol: &LsSolution) -> Vec<Parameter> {
        let mut k = 0;
        self.all
            .iter()
            .map(|(name, f)| match f {
                Some(v) => Parameter {
                    name: name.clone(),
                    equation: eq.to_string(),
                    estimate: *v,
                    std_error: f64::NAN,
                    std_error_colored: f64::NAN,
                    fixed: true,
                },
                None => {
                    let p = Parameter {
                        name: name.clone(),
                        equation: eq.to_string(),
                        estimate: sol.theta[k],
                        std_error: sol.std_error[k],
                        std_error_colored: sol.std_error_colored[k],
                        fixed: false,
                    };
                    k += 1;
                    p
                }
            })
            .collect()
    }
}
