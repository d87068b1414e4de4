//! The nonlinear output error of an [`EstimationSpec`]: the model file's equations, derived
//! signals, `[[state]]`s and `[[observation]]`s written as one [`NlModel`].
//!
//! * States: the spec's `[[state]]` equations; without them the canonical ones of the
//!   state-derivative equations (`alphadot`: state `alpha`, `alphadot = q + Z`, since the
//!   equation regresses `alphadot - q`; `qdot`: state `q`; `vdot`: state `airspeed`).
//! * Regressors become expressions of the states and signals: `alpha`, `q`, `theta`,
//!   `elevator` as named, `bias` the constant `1`, `airspeed` is `airspeed - V0`, `qhat` is
//!   `q c / (2 airspeed)`; expression regressors as written.
//! * Derived signals without `deriv` are auxiliaries, recomputed from the simulated states
//!   (`alpha = atan(w / 44.5695)` follows the state `w`); those with `deriv` stay measured
//!   inputs.
//! * Outputs: `[output_error] outputs`, else the states. An output that names an equation
//!   whose output is a plain signal (`Z` with `output = "az"`), or that signal itself, is
//!   matched to that signal through an observation `az = Z`.
//! * Start values: `start`, else the equation-error estimates (when equation error can be
//!   run on the data), else 0; `fixed` and `bounds` as given.

use super::{
    output_error_nonlinear, NlEquation, NlFit, NlInitialStates, NlModel, NlOptions, NlRecord,
    NlTerm,
};
use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::expr::Expr;
use crate::model::{
    estimate, reference_airspeed, EquationFit, EquationSpec, Estimates, EstimationSpec, OutputKind,
    Parameter, Regressor,
};
use std::collections::BTreeMap;

fn parse(text: &str) -> Result<Expr, IdentError> {
    Expr::parse(text).map_err(|e| IdentError::Spec(format!("`{text}`: {e}")))
}

/// The regressor as an expression of states and signals.
fn regressor_expr(
    r: &Regressor,
    eq: &EquationSpec,
    v0: Option<f64>,
    spec: &EstimationSpec,
) -> Result<Expr, IdentError> {
    Ok(match r {
        Regressor::Expr(e) => e.expr.clone(),
        Regressor::Bias => parse("1")?,
        Regressor::Alpha => parse("alpha")?,
        Regressor::Q => parse("q")?,
        Regressor::Theta => parse("theta")?,
        Regressor::Elevator => parse("elevator")?,
        Regressor::Airspeed => {
            let v0 = v0.ok_or_else(|| {
                IdentError::Spec(format!(
                    "equation `{}` needs the reference airspeed V0: give airspeed_ref_mps or an airspeed signal",
                    eq.name
                ))
            })?;
            parse(&format!("airspeed - {v0:?}"))?
        }
        Regressor::QHat => {
            let c = spec.aircraft.map(|a| a.mean_chord_m).ok_or_else(|| {
                IdentError::Spec(format!(
                    "equation `{}`: regressor qhat needs [aircraft] mean_chord_m",
                    eq.name
                ))
            })?;
            parse(&format!("q*{c:?}/(2*airspeed)"))?
        }
    })
}

/// The canonical states of the state-derivative equations.
fn canonical_states(spec: &EstimationSpec) -> Result<Vec<(String, Expr)>, IdentError> {
    let mut states = Vec::new();
    for eq in &spec.equations {
        let (name, derivative) = match eq.output {
            OutputKind::Alphadot => ("alpha", format!("q + {}", eq.name)),
            OutputKind::Qdot => ("q", eq.name.clone()),
            OutputKind::Vdot => ("airspeed", eq.name.clone()),
            _ => {
                return Err(IdentError::Spec(format!(
                    "output error: equation `{}` (output {}) is not a state derivative (alphadot, qdot, vdot); write the model's [[state]] equations",
                    eq.name, eq.output
                )))
            }
        };
        if states.iter().any(|(s, _): &(String, Expr)| s == name) {
            return Err(IdentError::Spec(format!(
                "output error: two equations give the derivative of `{name}`"
            )));
        }
        states.push((name.to_string(), parse(&derivative)?));
    }
    Ok(states)
}

/// The model, records and options of the nonlinear output error of `spec` on `manoeuvres`
/// (see the module documentation), with the equation-error start when it can be computed.
pub fn model_of_spec(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> Result<(NlModel, Vec<NlRecord>, NlOptions, Vec<String>), IdentError> {
    let mut notes = Vec::new();
    let manoeuvres = &*crate::data::with_derived(manoeuvres, &spec.derived, &spec.differentiation)?;
    let (spec, form_notes) = if spec.states.is_empty() {
        super::super::state_form(spec)
    } else {
        (spec.clone(), Vec::new())
    };
    notes.extend(form_notes);
    let states = if spec.states.is_empty() {
        canonical_states(&spec)?
    } else {
        spec.states
            .iter()
            .map(|s| (s.name.clone(), s.expr.clone()))
            .collect()
    };
    let v0 = reference_airspeed(manoeuvres, &spec);
    // Start values: equation error where it runs.
    let ls = match estimate(manoeuvres, &spec) {
        Ok(e) => Some(e),
        Err(e) => {
            notes.push(format!(
                "output error: no equation-error start ({e}); parameters without `start` start at 0"
            ));
            None
        }
    };
    let mut equations = Vec::new();
    for eq in &spec.equations {
        let mut terms = Vec::new();
        for (r, name) in eq.regressors.iter().zip(eq.parameter_names()) {
            let start = spec
                .parameters
                .start
                .get(&name)
                .copied()
                .or_else(|| ls.as_ref().and_then(|l| l.get(&name)).map(|p| p.estimate))
                .unwrap_or(0.0);
            terms.push(NlTerm {
                parameter: name.clone(),
                regressor: regressor_expr(r, eq, v0, &spec)?,
                fixed: spec.parameters.fixed.get(&name).copied(),
                start: spec.parameters.fixed.get(&name).copied().unwrap_or(start),
                bounds: spec.parameters.bounds.get(&name).map(|b| (b[0], b[1])),
            });
        }
        equations.push(NlEquation {
            name: eq.name.clone(),
            terms,
        });
    }
    let auxiliaries: Vec<(String, Expr)> = spec
        .derived
        .iter()
        .filter(|d| !d.expr.uses_deriv())
        .map(|d| (d.name.clone(), d.expr.clone()))
        .collect();
    let mut observations: Vec<(String, Expr)> = spec
        .observations
        .iter()
        .map(|o| (o.name.clone(), o.expr.clone()))
        .collect();
    // Outputs; an equation (or its plain output signal) matched through an observation.
    let requested: Vec<String> = if spec.settings.outputs.is_empty() {
        states.iter().map(|(s, _)| s.clone()).collect()
    } else {
        spec.settings.outputs.clone()
    };
    let defined = |n: &str, obs: &[(String, Expr)]| {
        states.iter().any(|(s, _)| s == n)
            || auxiliaries.iter().any(|(s, _)| s == n)
            || obs.iter().any(|(s, _)| s == n)
    };
    let mut outputs = Vec::new();
    for o in requested {
        if defined(&o, &observations) {
            outputs.push(o);
            continue;
        }
        let plain = |eq: &EquationSpec| match &eq.output {
            OutputKind::Expr(x) if x.names().len() == 1 && x.to_string() == x.names()[0] => {
                Some(x.to_string())
            }
            _ => None,
        };
        let hit = spec
            .equations
            .iter()
            .find(|e| e.name == o || plain(e).as_deref() == Some(o.as_str()));
        match hit.and_then(|e| plain(e).map(|s| (e, s))) {
            Some((eq, signal)) => {
                observations.push((signal.clone(), parse(&eq.name)?));
                outputs.push(signal);
            }
            None => outputs.push(o),
        }
    }
    let records = manoeuvres
        .iter()
        .map(|m| NlRecord {
            name: m.name.clone(),
            dt_s: m.dt_s(),
            columns: m
                .signals
                .iter()
                .map(|(s, v)| (s.name().to_string(), v.clone()))
                .chain(m.named.iter().map(|(k, v)| (k.clone(), v.clone())))
                .collect::<BTreeMap<_, _>>(),
        })
        .collect();
    let opts = NlOptions {
        outputs,
        initial_states: if spec.settings.estimate_initial_states {
            NlInitialStates::Estimated
        } else {
            NlInitialStates::Measured
        },
        ..NlOptions::default()
    };
    let model = NlModel {
        states,
        auxiliaries,
        equations,
        observations,
    };
    Ok((model, records, opts, notes))
}

/// The output whose state derivative (or observation) uses the equation `name`.
fn matched_output(model: &NlModel, fit: &NlFit, name: &str) -> Option<usize> {
    model
        .states
        .iter()
        .chain(&model.observations)
        .filter(|(_, e)| e.names().contains(&name))
        .find_map(|(n, _)| fit.outputs.iter().position(|o| o == n))
}

/// The nonlinear output error of `spec` (see the module documentation), as [`Estimates`]:
/// the parameters in model order (fixed ones with `fixed` and NaN standard errors), one
/// [`EquationFit`] per equation with the fit of the output its state gives (R^2 and RMS of
/// that output, NaN when no matched output belongs to it), and the fit's warnings.
pub fn estimate_nonlinear(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> Result<(Estimates, NlFit), IdentError> {
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to estimate from".into()));
    }
    crate::model::check_spec(spec)?;
    let (model, records, opts, notes) = model_of_spec(manoeuvres, spec)?;
    let fit = output_error_nonlinear(&records, &model, &opts)?;
    let parameters = fit
        .parameters
        .iter()
        .map(|p| Parameter {
            name: p.name.clone(),
            equation: p.equation.clone(),
            estimate: p.estimate,
            std_error: p.std_error,
            std_error_colored: p.std_error_colored,
            fixed: p.fixed,
        })
        .collect();
    let samples: usize = manoeuvres.iter().map(Manoeuvre::len).sum();
    let equations = spec
        .equations
        .iter()
        .map(|eq| {
            let k = matched_output(&model, &fit, &eq.name);
            EquationFit {
                name: eq.name.clone(),
                output: eq.output.clone(),
                terms: eq.regressors.clone(),
                samples,
                r_squared: k.map_or(f64::NAN, |k| fit.r_squared[k]),
                residual_rms: k.map_or(f64::NAN, |k| fit.residual_rms[k]),
                condition_number: fit.condition_number,
                max_vif: f64::NAN,
                regressors: Vec::new(),
                vif: Vec::new(),
                correlation: Vec::new(),
                max_lag: 0,
            }
        })
        .collect();
    let mut warnings = notes;
    warnings.extend(fit.warnings.iter().cloned());
    // Each equation's matched output (the first one its state or observation gives).
    let output_fits = spec
        .equations
        .iter()
        .filter_map(|eq| {
            let k = matched_output(&model, &fit, &eq.name)?;
            let stacked = |v: &[Vec<Vec<f64>>]| -> Vec<f64> {
                v.iter().flat_map(|r| r.iter().map(|y| y[k])).collect()
            };
            Some(crate::model::OutputFit {
                equation: eq.name.clone(),
                output: fit.outputs[k].clone(),
                measured: stacked(&fit.measured),
                model: stacked(&fit.simulated),
                one_step_prediction: false,
            })
        })
        .collect();
    let est = Estimates {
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
    };
    Ok((est, fit))
}
