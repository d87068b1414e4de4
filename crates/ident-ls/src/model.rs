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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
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
}

impl OutputKind {
    /// All outputs.
    pub const ALL: [OutputKind; 8] = [
        OutputKind::AzOverV0,
        OutputKind::Alphadot,
        OutputKind::Qdot,
        OutputKind::Axk,
        OutputKind::Vdot,
        OutputKind::CZ,
        OutputKind::CX,
        OutputKind::Cm,
    ];
    /// The name as written in IDENT.toml.
    pub fn name(self) -> &'static str {
        match self {
            OutputKind::AzOverV0 => "az/V0",
            OutputKind::Alphadot => "alphadot",
            OutputKind::Qdot => "qdot",
            OutputKind::Axk => "axk",
            OutputKind::Vdot => "vdot",
            OutputKind::CZ => "CZ",
            OutputKind::CX => "CX",
            OutputKind::Cm => "Cm",
        }
    }
    /// Parses `az/V0`, `alphadot`, `qdot`, `axk`, `vdot`, `CZ`, `CX`, `Cm`.
    pub fn parse(s: &str) -> Result<OutputKind, IdentError> {
        OutputKind::ALL
            .iter()
            .copied()
            .find(|o| o.name() == s.trim())
            .ok_or_else(|| IdentError::UnknownName {
                what: "output",
                name: s.to_string(),
                expected: OutputKind::ALL.map(OutputKind::name).join(", "),
            })
    }
    /// True for the coefficient forms (`CZ`, `CX`, `Cm`).
    pub fn is_coefficient(self) -> bool {
        matches!(self, OutputKind::CZ | OutputKind::CX | OutputKind::Cm)
    }
}

impl fmt::Display for OutputKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A regressor (a column of `H`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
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
}

impl Regressor {
    /// All regressors.
    pub const ALL: [Regressor; 7] = [
        Regressor::Airspeed,
        Regressor::Alpha,
        Regressor::Q,
        Regressor::QHat,
        Regressor::Theta,
        Regressor::Elevator,
        Regressor::Bias,
    ];
    /// The short name used in parameter names: `V`, `alpha`, `q`, `qhat`, `theta`, `de`, `0`.
    pub fn short_name(self) -> &'static str {
        match self {
            Regressor::Airspeed => "V",
            Regressor::Alpha => "alpha",
            Regressor::Q => "q",
            Regressor::QHat => "qhat",
            Regressor::Theta => "theta",
            Regressor::Elevator => "de",
            Regressor::Bias => "0",
        }
    }
    /// Parses `airspeed` | `V`, `alpha`, `q`, `qhat`, `theta`, `elevator` | `de`, `bias`.
    pub fn parse(s: &str) -> Result<Regressor, IdentError> {
        match s.trim() {
            "airspeed" | "V" => Ok(Regressor::Airspeed),
            "alpha" => Ok(Regressor::Alpha),
            "q" => Ok(Regressor::Q),
            "qhat" => Ok(Regressor::QHat),
            "theta" => Ok(Regressor::Theta),
            "elevator" | "de" => Ok(Regressor::Elevator),
            "bias" => Ok(Regressor::Bias),
            _ => Err(IdentError::UnknownName {
                what: "regressor",
                name: s.to_string(),
                expected: "airspeed (V), alpha, q, qhat, theta, elevator (de), bias".into(),
            }),
        }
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

/// What to estimate.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EstimationSpec {
    /// The equations (each estimated on its own).
    pub equations: Vec<EquationSpec>,
    /// Reference airspeed V0, m/s (for `az/V0` and the airspeed regressor `V - V0`); `None`:
    /// the mean airspeed over all samples of all manoeuvres.
    pub airspeed_ref_mps: Option<f64>,
    /// Mass and geometry (coefficient form and `qhat`).
    pub aircraft: Option<MassGeometry>,
    /// How `qdot`, `alphadot`, `Vdot` are obtained when a manoeuvre has no such column.
    pub differentiation: Differentiation,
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
            output: eq.output,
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
}

fn needed_signals(spec: &EstimationSpec) -> Vec<Signal> {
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

fn check_spec(spec: &EstimationSpec) -> Result<(), IdentError> {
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
            if eq.regressors[..k].contains(r) {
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
    )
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
    let needed = needed_signals(spec);
    let prepared = manoeuvres
        .iter()
        .map(|m| Prepared::new(m, &spec.differentiation, &needed))
        .collect::<Result<Vec<_>, _>>()?;
    let v0 = reference_airspeed(manoeuvres, spec);
    let mut parameters = Vec::new();
    let mut equations = Vec::new();
    let mut warnings = Vec::new();
    let mut solutions = Vec::new();
    for eq in &spec.equations {
        let reg = build_regression_prepared(&prepared, eq, v0, spec.aircraft.as_ref())?;
        let sol =
            least_squares_segments(reg.h.as_ref(), &reg.z, &reg.names, &reg.segments, &eq.name)?;
        for (j, name) in reg.names.iter().enumerate() {
            parameters.push(Parameter {
                name: name.clone(),
                equation: eq.name.clone(),
                estimate: sol.theta[j],
                std_error: sol.std_error[j],
                std_error_colored: sol.std_error_colored[j],
            });
        }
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
    })
}
