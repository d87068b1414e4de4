//! The linear model that output error integrates, assembled from an [`EstimationSpec`]
//! (Jategaonkar 2015, sec. 4.2): `xdot = A(theta) x + B(theta) u`, `A` and `B` affine in the
//! parameters. Each equation whose output is a state derivative (`alphadot`, `qdot`, `vdot`)
//! is one row; a regressor that is an integrated state (alpha, q, `V - V0`) is a column of
//! `A`, every other regressor (elevator, theta, bias, ...) a measured input, a column of `B`.
//! `alphadot` regresses `alphadot - q`, so its row carries the kinematic `1` on q
//! (`A[alpha][q] = 1 + Z_q`, or `B` when q is an input). The records hold the measured
//! inputs and outputs (states) of each manoeuvre, or of all of them joined end to end.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::OutputErrorOptions;
use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{reference_airspeed, EquationSpec, EstimationSpec, OutputKind, Regressor};
use crate::units::Signal;

/// A model term: parameter `param` multiplies `source` in the derivative of state `row`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Term {
    pub(super) row: usize,
    pub(super) source: Source,
}

#[derive(Debug, Clone, Copy)]
pub(super) enum Source {
    State(usize),
    Input(usize),
}

/// The linear model `xdot = A x + B u` with `A`, `B` affine in the parameters.
#[derive(Debug, Clone)]
pub(super) struct Model {
    pub(super) nx: usize,
    pub(super) nu: usize,
    pub(super) terms: Vec<Term>,
    /// Fixed entries of A: (row, col, value).
    pub(super) fixed_a: Vec<(usize, usize, f64)>,
    /// Fixed entries of B: (row, input, value).
    pub(super) fixed_b: Vec<(usize, usize, f64)>,
}

impl Model {
    pub(super) fn matrices(&self, theta: &[f64], a: &mut [f64], b: &mut [f64]) {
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
pub(super) struct Record {
    pub(super) n: usize,
    pub(super) dt: f64,
    /// Inputs, row-major n x nu.
    pub(super) u: Vec<f64>,
    /// Measured outputs (states), row-major n x nx.
    pub(super) y: Vec<f64>,
}

pub(super) fn state_of(output: &OutputKind) -> Option<Signal> {
    match output {
        OutputKind::Alphadot => Some(Signal::Alpha),
        OutputKind::Qdot => Some(Signal::Q),
        OutputKind::Vdot => Some(Signal::Airspeed),
        _ => None,
    }
}

pub(super) fn regressor_state(r: &Regressor) -> Option<Signal> {
    match r {
        Regressor::Alpha => Some(Signal::Alpha),
        Regressor::Q => Some(Signal::Q),
        Regressor::Airspeed => Some(Signal::Airspeed),
        _ => None,
    }
}

pub(super) fn state_name(s: Signal) -> &'static str {
    match s {
        Signal::Alpha => "alpha",
        Signal::Q => "q",
        _ => "V",
    }
}

/// The measured value of a regressor at every sample of `m`.
pub(super) fn regressor_series(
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
        Regressor::Expr(ref e) => {
            if let Some(s) = e
                .expr
                .names()
                .iter()
                .find(|n| matches!(**n, "alpha" | "q" | "airspeed"))
            {
                return Err(IdentError::Spec(format!(
                    "equation `{}`: regressor `{}` uses the state `{s}`; the linear output error takes it only as a measured input: write the model with [[state]] equations (the nonlinear output error)",
                    eq.name, e.expr
                )));
            }
            crate::data::eval_on(m, &e.expr, &spec.differentiation).map_err(|err| match err {
                crate::data::EvalError::Unknown(name) => IdentError::MissingSignal {
                    equation: eq.name.clone(),
                    manoeuvre: m.name.clone(),
                    signal: name,
                    needed_for: format!("regressor {} (output error)", e.label),
                },
                crate::data::EvalError::Ident(e) => e,
            })?
        }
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
#[derive(Debug, Clone)]
pub(super) struct Problem {
    pub(super) model: Model,
    pub(super) states: Vec<Signal>,
    pub(super) records: Vec<Record>,
    pub(super) names: Vec<String>,
    pub(super) equations: Vec<String>,
}

/// How the integrated model is coupled to the measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Coupling {
    /// `xdot = A x + B u`, the model alone.
    Coupled,
    /// Equation decoupling (Jategaonkar 2015, sec. 9.3): in each state's equation the *other*
    /// states are the measured signals (inputs), only the state's own term is integrated, so
    /// an unstable coupled model can still be simulated.
    Decoupled,
    /// Stabilised output error (Jategaonkar 2015, sec. 9.4): `xdot = A x + B u + k (z - x)`,
    /// the measured states `z` fed back through the fixed diagonal gain `k` (1/s), which moves
    /// every eigenvalue of the integrated model by `-k`; `A` and `B` keep their meaning.
    Feedback(f64),
}

/// Assembles the problem with the given [`Coupling`].
pub(super) fn build_problem(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &OutputErrorOptions,
    coupling: Coupling,
) -> Result<Problem, IdentError> {
    let decouple = coupling == Coupling::Decoupled;
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to estimate from".into()));
    }
    if spec.equations.is_empty() {
        return Err(IdentError::Spec("no equations to estimate".into()));
    }
    let mut states = Vec::new();
    for eq in &spec.equations {
        let s = state_of(&eq.output).ok_or_else(|| {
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
            let source = match regressor_state(r).and_then(|s| states.iter().position(|x| *x == s))
            {
                Some(c) if !decouple || c == row => Source::State(c),
                _ => Source::Input(input_index(r.clone(), row, &mut inputs)),
            };
            terms.push(Term { row, source });
            names.push(n);
            eq_of.push(eq.name.clone());
        }
        if eq.output == OutputKind::Alphadot {
            // alphadot = q + (regression): the kinematic 1 on q.
            match states.iter().position(|s| *s == Signal::Q) {
                Some(c) if !decouple || c == row => fixed_a.push((row, c, 1.0)),
                _ => {
                    let i = input_index(Regressor::Q, row, &mut inputs);
                    fixed_b.push((row, i, 1.0));
                }
            }
        }
    }
    if let Coupling::Feedback(k) = coupling {
        // k (z - x): -k on the diagonal of A, +k on the measured state as an input.
        for (row, s) in states.iter().enumerate() {
            let r = match s {
                Signal::Alpha => Regressor::Alpha,
                Signal::Q => Regressor::Q,
                _ => Regressor::Airspeed,
            };
            fixed_a.push((row, row, -k));
            let i = input_index(r, row, &mut inputs);
            fixed_b.push((row, i, k));
        }
    }
    let nu = inputs.len();
    // Per-manoeuvre series.
    let mut per: Vec<(f64, Vec<f64>, Vec<f64>)> = Vec::new();
    for m in manoeuvres {
        let n = m.len();
        let mut u = vec![0.0; n * nu];
        for (j, (r, e)) in inputs.iter().enumerate() {
            let s = regressor_series(m, r.clone(), &spec.equations[*e], v0v, spec)?;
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
