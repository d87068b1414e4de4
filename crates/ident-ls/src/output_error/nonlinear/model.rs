//! Checking an [`NlModel`] against the records and compiling it: every expression once into a
//! [`Program`] over one slot vector `[states | inputs | auxiliaries | equations]`, and the
//! records into row-major input and output matrices.

use super::{NlInitialStates, NlModel, NlOptions, NlRecord};
use crate::data::MIN_SAMPLES;
use crate::error::IdentError;
use crate::expr::{Expr, Program};
use std::collections::BTreeMap;

/// What a name of the model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    State(usize),
    Auxiliary(usize),
    Equation(usize),
    Observation(usize),
}

impl Kind {
    fn what(self) -> &'static str {
        match self {
            Kind::State(_) => "a state",
            Kind::Auxiliary(_) => "an auxiliary",
            Kind::Equation(_) => "an equation",
            Kind::Observation(_) => "an observation",
        }
    }
}

/// One term of an equation: `theta[param] * regressor`.
pub(super) struct Term {
    /// Index into the full parameter vector (fixed parameters included).
    pub(super) param: usize,
    /// The regressor.
    pub(super) program: Program,
    /// Its value when it folded to a constant (then it is not evaluated).
    pub(super) constant: Option<f64>,
}

/// Where an output comes from.
pub(super) enum OutputSource {
    /// A slot of the slot vector (a state, auxiliary or equation).
    Slot(usize),
    /// An observation's program.
    Observation(Program),
}

/// One parameter of the model.
pub(super) struct Param {
    pub(super) name: String,
    pub(super) equation: String,
    /// `Some(v)`: fixed at v.
    pub(super) fixed: Option<f64>,
    pub(super) start: f64,
    pub(super) bounds: Option<(f64, f64)>,
}

/// The compiled model.
pub(super) struct Compiled {
    pub(super) nx: usize,
    pub(super) nu: usize,
    /// Number of slots (states, inputs, auxiliaries, equations).
    pub(super) nslots: usize,
    pub(super) states: Vec<String>,
    pub(super) inputs: Vec<String>,
    /// Auxiliaries in order; auxiliary `i` goes to slot `nx + nu + i`.
    pub(super) auxiliaries: Vec<Program>,
    /// Equations in order; equation `i` goes to slot `nx + nu + na + i`.
    pub(super) equations: Vec<Vec<Term>>,
    /// State derivatives, state order.
    pub(super) derivatives: Vec<Program>,
    /// Output names and sources.
    pub(super) output_names: Vec<String>,
    pub(super) outputs: Vec<OutputSource>,
    /// Every parameter, model order.
    pub(super) params: Vec<Param>,
}

/// One record as matrices.
pub(super) struct RecordData {
    pub(super) name: String,
    pub(super) n: usize,
    pub(super) dt: f64,
    /// Inputs, n x nu row-major.
    pub(super) u: Vec<f64>,
    /// Measured outputs, n x ny row-major.
    pub(super) y: Vec<f64>,
    /// First measured sample of each state.
    pub(super) x0: Vec<f64>,
}

fn spec(msg: String) -> IdentError {
    IdentError::Spec(format!("nonlinear output error: {msg}"))
}

/// Checks the model (see [`super::output_error_nonlinear`]) and compiles it.
pub(super) fn compile(model: &NlModel, opts: &NlOptions) -> Result<Compiled, IdentError> {
    let mut kinds: BTreeMap<&str, Kind> = BTreeMap::new();
    let mut named: Vec<(&str, Kind)> = Vec::new();
    for (i, (name, _)) in model.states.iter().enumerate() {
        named.push((name.as_str(), Kind::State(i)));
    }
    for (i, (name, _)) in model.auxiliaries.iter().enumerate() {
        named.push((name.as_str(), Kind::Auxiliary(i)));
    }
    for (i, eq) in model.equations.iter().enumerate() {
        named.push((eq.name.as_str(), Kind::Equation(i)));
    }
    for (i, (name, _)) in model.observations.iter().enumerate() {
        named.push((name.as_str(), Kind::Observation(i)));
    }
    for (name, kind) in named {
        if !is_identifier(name) {
            return Err(spec(format!(
                "name `{name}` ({}) is not an identifier ([A-Za-z_][A-Za-z0-9_]*)",
                kind.what()
            )));
        }
        if let Some(prev) = kinds.insert(name, kind) {
            return Err(spec(format!(
                "duplicate name `{name}` (used for {} and for {})",
                prev.what(),
                kind.what()
            )));
        }
    }
    if model.states.is_empty() {
        return Err(spec("the model has no state".into()));
    }
    let output_names: Vec<String> = if opts.outputs.is_empty() {
        model.states.iter().map(|(n, _)| n.clone()).collect()
    } else {
        opts.outputs.clone()
    };
    // Inputs: every other name, in order of first appearance (of the observations only
    // those that are outputs: the others are checked but not evaluated).
    let mut inputs: Vec<String> = Vec::new();
    let mut note_inputs = |e: &Expr| {
        for n in e.names() {
            if !kinds.contains_key(n) && !inputs.iter().any(|i| i == n) {
                inputs.push(n.to_string());
            }
        }
    };
    for (_, e) in &model.states {
        note_inputs(e);
    }
    for (_, e) in &model.auxiliaries {
        note_inputs(e);
    }
    for eq in &model.equations {
        for t in &eq.terms {
            note_inputs(&t.regressor);
        }
    }
    for (name, e) in &model.observations {
        if output_names.contains(name) {
            note_inputs(e);
        }
    }
    let (nx, nu, na, ne) = (
        model.states.len(),
        inputs.len(),
        model.auxiliaries.len(),
        model.equations.len(),
    );
    let slot_of = |name: &str| -> Option<usize> {
        match kinds.get(name) {
            Some(Kind::State(i)) => Some(*i),
            Some(Kind::Auxiliary(i)) => Some(nx + nu + i),
            Some(Kind::Equation(i)) => Some(nx + nu + na + i),
            Some(Kind::Observation(_)) => None,
            None => inputs.iter().position(|n| n == name).map(|i| nx + i),
        }
    };
    // `allowed(kind)` says whether the expression may use a name of that kind.
    let validate = |what: &str,
                    e: &Expr,
                    allowed: &dyn Fn(Kind) -> bool,
                    rule: &str|
     -> Result<(), IdentError> {
        if e.uses_deriv() {
            return Err(spec(format!(
                "{what} (`{e}`) uses deriv(...), which a simulated model cannot evaluate (write the derivative as a state)"
            )));
        }
        for n in e.names() {
            if let Some(k) = kinds.get(n) {
                if !allowed(*k) {
                    return Err(spec(format!(
                        "{what} (`{e}`) uses {} `{n}`; {rule}",
                        k.what()
                    )));
                }
            }
        }
        Ok(())
    };
    let check = |what: &str,
                 e: &Expr,
                 allowed: &dyn Fn(Kind) -> bool,
                 rule: &str|
     -> Result<Program, IdentError> {
        validate(what, e, allowed, rule)?;
        e.compile(slot_of)
            .map_err(|err| spec(format!("{what} (`{e}`): {err}")))
    };
    let mut derivatives = Vec::with_capacity(nx);
    for (name, e) in &model.states {
        derivatives.push(check(
            &format!("the derivative of state `{name}`"),
            e,
            &|k| !matches!(k, Kind::Observation(_)),
            "a state derivative may use states, inputs, auxiliaries and equations",
        )?);
    }
    let mut auxiliaries = Vec::with_capacity(na);
    for (i, (name, e)) in model.auxiliaries.iter().enumerate() {
        auxiliaries.push(check(
            &format!("auxiliary `{name}`"),
            e,
            &|k| match k {
                Kind::State(_) => true,
                Kind::Auxiliary(j) => j < i,
                _ => false,
            },
            "an auxiliary may use states, inputs and earlier auxiliaries",
        )?);
    }
    let mut params: Vec<Param> = Vec::new();
    let mut equations = Vec::with_capacity(ne);
    for eq in &model.equations {
        let mut terms = Vec::with_capacity(eq.terms.len());
        for t in &eq.terms {
            let program = check(
                &format!("regressor of `{}` in equation `{}`", t.parameter, eq.name),
                &t.regressor,
                &|k| matches!(k, Kind::State(_) | Kind::Auxiliary(_)),
                "a regressor may use states, inputs and auxiliaries",
            )?;
            if params.iter().any(|p| p.name == t.parameter) {
                return Err(spec(format!("duplicate parameter name `{}`", t.parameter)));
            }
            if let Some(v) = t.fixed {
                if !v.is_finite() {
                    return Err(spec(format!(
                        "parameter `{}` is fixed at {v}, which is not finite",
                        t.parameter
                    )));
                }
            } else {
                if !t.start.is_finite() {
                    return Err(spec(format!(
                        "parameter `{}` starts at {}, which is not finite",
                        t.parameter, t.start
                    )));
                }
                if let Some((lo, hi)) = t.bounds {
                    // False for NaN bounds too.
                    let inside = lo <= hi && t.start >= lo && t.start <= hi;
                    if !inside {
                        return Err(spec(format!(
                            "parameter `{}` starts at {} outside its bounds [{lo}, {hi}]",
                            t.parameter, t.start
                        )));
                    }
                }
            }
            terms.push(Term {
                param: params.len(),
                constant: program.constant(),
                program,
            });
            params.push(Param {
                name: t.parameter.clone(),
                equation: eq.name.clone(),
                fixed: t.fixed,
                start: t.fixed.unwrap_or(t.start),
                bounds: t.bounds,
            });
        }
        equations.push(terms);
    }
    if params.iter().all(|p| p.fixed.is_some()) {
        return Err(spec("the model has no free parameter".into()));
    }
    let mut observations = Vec::with_capacity(model.observations.len());
    for (name, e) in &model.observations {
        let what = format!("observation `{name}`");
        let allowed = |k: Kind| !matches!(k, Kind::Observation(_));
        let rule = "an observation may use states, inputs, auxiliaries and equations";
        observations.push(if output_names.contains(name) {
            Some(check(&what, e, &allowed, rule)?)
        } else {
            validate(&what, e, &allowed, rule)?;
            None
        });
    }
    let mut outputs = Vec::with_capacity(output_names.len());
    for (i, name) in output_names.iter().enumerate() {
        if output_names[..i].contains(name) {
            return Err(spec(format!("output `{name}` is listed twice")));
        }
        let src = match kinds.get(name.as_str()) {
            Some(Kind::Observation(j)) => {
                let p = match observations[*j].take() {
                    Some(p) => p,
                    None => unreachable!("outputs are distinct"),
                };
                OutputSource::Observation(p)
            }
            Some(_) => OutputSource::Slot(slot_of(name).expect("a model name")),
            None => {
                return Err(spec(format!(
                    "output `{name}` is neither a state, an auxiliary, an equation nor an observation of the model"
                )))
            }
        };
        outputs.push(src);
    }
    Ok(Compiled {
        nx,
        nu,
        nslots: nx + nu + na + ne,
        states: model.states.iter().map(|(n, _)| n.clone()).collect(),
        inputs,
        auxiliaries,
        equations,
        derivatives,
        output_names,
        outputs,
        params,
    })
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// The records as matrices: every input, output and state column present, of the record's
/// length, finite, at least [`MIN_SAMPLES`] samples, a positive sample interval.
pub(super) fn records(
    records: &[NlRecord],
    c: &Compiled,
    opts: &NlOptions,
) -> Result<Vec<RecordData>, IdentError> {
    if records.is_empty() {
        return Err(spec("no record given".into()));
    }
    let mut out = Vec::with_capacity(records.len());
    for rec in records {
        let n = rec.columns.values().next().map_or(0, Vec::len);
        for (name, col) in &rec.columns {
            if col.len() != n {
                return Err(IdentError::data(
                    &rec.name,
                    Some(name),
                    None,
                    None,
                    format!(
                        "column has {} samples but the record's other columns have {n}",
                        col.len()
                    ),
                ));
            }
        }
        if n < MIN_SAMPLES {
            return Err(IdentError::data(
                &rec.name,
                None,
                None,
                None,
                format!("{n} samples are too few (at least {MIN_SAMPLES})"),
            ));
        }
        if !(rec.dt_s.is_finite() && rec.dt_s > 0.0) {
            return Err(IdentError::data(
                &rec.name,
                None,
                None,
                None,
                format!("sample interval {} s must be positive", rec.dt_s),
            ));
        }
        let column = |name: &str, needed_for: &str| column(rec, name, needed_for);
        let ucols = c
            .inputs
            .iter()
            .map(|name| column(name, "the model (an input)"))
            .collect::<Result<Vec<_>, _>>()?;
        let ycols = c
            .output_names
            .iter()
            .map(|name| column(name, "an output"))
            .collect::<Result<Vec<_>, _>>()?;
        let needed_for = match opts.initial_states {
            NlInitialStates::Measured => "the initial state",
            NlInitialStates::Estimated => "the start of the estimated initial state",
        };
        let x0 = c
            .states
            .iter()
            .map(|name| column(name, needed_for).map(|col| col[0]))
            .collect::<Result<Vec<_>, _>>()?;
        let mut u = Vec::with_capacity(n * c.nu);
        let mut y = Vec::with_capacity(n * ycols.len());
        for k in 0..n {
            u.extend(ucols.iter().map(|col| col[k]));
            y.extend(ycols.iter().map(|col| col[k]));
        }
        out.push(RecordData {
            name: rec.name.clone(),
            n,
            dt: rec.dt_s,
            u,
            y,
            x0,
        });
    }
    Ok(out)
}

/// The column `name` of `rec`, all finite.
fn column<'r>(rec: &'r NlRecord, name: &str, needed_for: &str) -> Result<&'r [f64], IdentError> {
    let col = rec
        .columns
        .get(name)
        .ok_or_else(|| IdentError::MissingSignal {
            equation: "nonlinear output error".into(),
            manoeuvre: rec.name.clone(),
            signal: name.to_string(),
            needed_for: needed_for.to_string(),
        })?;
    if let Some(k) = col.iter().position(|v| !v.is_finite()) {
        return Err(IdentError::data(
            &rec.name,
            Some(name),
            Some(k + 1),
            None,
            format!("value {} is not finite", col[k]),
        ));
    }
    Ok(col)
}
