//! The model part of identification and campaign files, read into the parts of one
//! [`EstimationSpec`]: `[[equation]]` (outputs and regressors as names or expressions, with
//! `fixed`, `start`, `bounds`), `[data.derived]`, `[[state]]`, `[[observation]]`,
//! `[output_error]`, `[iv]`, `[ftr]` (docs/model-files.md).
//!
//! Every name an expression uses is checked here against the signals the data will hold, so
//! that an unknown one is an input error naming the file, the key (and its line) and the name.

use crate::error::Result;
use crate::tomlutil::{key_error, key_error_nth};
use ident_ls::expr::Expr;
use ident_ls::{
    EquationSpec, EstimationSpec, MethodSettings, NamedExpr, OutputKind, Regressor, Signal,
};
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// One `[[equation]]` table.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct EquationFile {
    /// Equation name (`Z`, `M`, `X`, ...).
    pub name: String,
    /// Output: `az/V0`, `alphadot`, `qdot`, `axk`, `vdot`, `CZ`, `CX`, `Cm`, `CL`, `CD`, or a
    /// signal or expression.
    pub output: String,
    /// Regressors: names or expressions, or `{ expr, name }`.
    pub regressors: Vec<RegressorFile>,
    /// Regressor -> value held fixed.
    #[serde(default)]
    pub fixed: BTreeMap<String, f64>,
    /// Regressor -> output-error start value.
    #[serde(default)]
    pub start: BTreeMap<String, f64>,
    /// Regressor -> output-error bounds `[low, high]`.
    #[serde(default)]
    pub bounds: BTreeMap<String, [f64; 2]>,
    /// Candidate regressors (`poly(alpha, 3)`, `spline(alpha, [0.1, 0.2])` expand), chosen by
    /// `select`.
    #[serde(default)]
    pub candidates: Vec<String>,
    /// `stepwise` or `orthogonal`; absent: all regressors, no selection.
    pub select: Option<String>,
    /// Stepwise: partial F to enter (default 4).
    pub f_to_enter: Option<f64>,
    /// Stepwise: partial F to remove (default 4).
    pub f_to_remove: Option<f64>,
    /// `pse` (default: terms whose removal lowers PSE leave the selected model) or `none`.
    pub prune: Option<String>,
}

/// A regressor as written: `"alpha^2"` or `{ expr = "alpha^2", name = "alpha2" }`.
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum RegressorFile {
    /// A name or an expression, labelled by its canonical text.
    Text(String),
    /// An expression with the label of its parameter.
    Named {
        /// The expression.
        expr: String,
        /// The parameter label (`Z_<name>`).
        name: String,
    },
}

impl RegressorFile {
    fn text(&self) -> &str {
        match self {
            RegressorFile::Text(t) => t,
            RegressorFile::Named { expr, .. } => expr,
        }
    }
}

/// One `[[state]]` table.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct StateFile {
    /// State name (a measured signal of the same name starts and matches it).
    pub name: String,
    /// Its time derivative.
    pub derivative: String,
}

/// One `[[observation]]` table.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct ObservationFile {
    /// Output name (the measured signal it is matched to).
    pub name: String,
    /// Its value.
    pub value: String,
}

/// `[output_error]`.
#[derive(Debug, Deserialize, Clone, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputErrorFile {
    /// Matched outputs.
    #[serde(default)]
    pub outputs: Vec<String>,
    /// `measured` (default) or `estimated`.
    pub initial_states: Option<String>,
    /// `auto` (default), `off`, `decoupling` or `feedback`.
    pub stabilise: Option<String>,
    /// The feedback gain of `stabilise = "feedback"`, 1/s.
    pub feedback_gain_per_s: Option<f64>,
}

/// `[iv]`.
#[derive(Debug, Deserialize, Clone, Default)]
#[serde(deny_unknown_fields)]
pub struct IvFile {
    /// Instrument signals.
    #[serde(default)]
    pub instruments: Vec<String>,
}

/// `[ftr]`.
#[derive(Debug, Deserialize, Clone, Default)]
#[serde(deny_unknown_fields)]
pub struct FtrFile {
    /// Band, rad/s.
    pub band_rad_s: Option<[f64; 2]>,
}

/// Everything of the model a file gives, as read.
#[derive(Debug, Default)]
pub struct ModelParts<'a> {
    /// `[[equation]]`s.
    pub equations: &'a [EquationFile],
    /// The table holding the equations (`equation`, `identification.equation`).
    pub equation_section: &'a str,
    /// The prefix of the other tables' names in messages (`""`, `"identification."`).
    pub prefix: &'a str,
    /// `[data.derived]` (name -> expression).
    pub derived: Option<&'a BTreeMap<String, String>>,
    /// `[[state]]`s.
    pub states: &'a [StateFile],
    /// `[[observation]]`s.
    pub observations: &'a [ObservationFile],
    /// `[output_error]`.
    pub output_error: Option<&'a OutputErrorFile>,
    /// `[iv]`.
    pub iv: Option<&'a IvFile>,
    /// `[ftr]`.
    pub ftr: Option<&'a FtrFile>,
}

/// The canonical signals the estimators derive when a record lacks them, from their sources.
fn derivable(available: &BTreeSet<String>) -> Vec<String> {
    let has = |s: Signal| available.contains(s.name());
    let mut v = Vec::new();
    for (d, src) in [
        (Signal::Qdot, Signal::Q),
        (Signal::Alphadot, Signal::Alpha),
        (Signal::Vdot, Signal::Airspeed),
    ] {
        if has(src) {
            v.push(d.name().to_string());
        }
    }
    if has(Signal::Density) && has(Signal::Airspeed) {
        v.push(Signal::Qbar.name().to_string());
    }
    v
}

fn parse_expr(
    path: &Path,
    text: &str,
    section: &str,
    nth: usize,
    key: &str,
    s: &str,
) -> Result<Expr> {
    Expr::parse(s).map_err(|e| key_error_nth(path, text, section, nth, key, format!("`{s}`: {e}")))
}

/// The canonical signals a canonical regressor reads (alternatives: any one of a group).
fn regressor_needs(r: &Regressor) -> &'static [&'static [&'static str]] {
    match r {
        Regressor::Alpha => &[&["alpha"]],
        Regressor::Q => &[&["q"]],
        Regressor::Theta => &[&["theta"]],
        Regressor::Elevator => &[&["elevator"]],
        Regressor::Airspeed => &[&["airspeed"]],
        Regressor::QHat => &[&["q"], &["airspeed"]],
        Regressor::Bias | Regressor::Expr(_) => &[],
    }
}

/// The canonical signals an output reads.
fn output_needs(o: &OutputKind) -> &'static [&'static [&'static str]] {
    match o {
        OutputKind::AzOverV0 => &[&["az"]],
        OutputKind::Alphadot => &[&["alphadot", "alpha"], &["q"]],
        OutputKind::Qdot => &[&["qdot", "q"]],
        OutputKind::Axk => &[&["axk"]],
        OutputKind::Vdot => &[&["vdot", "airspeed"]],
        OutputKind::CZ => &[&["az"], &["qbar", "density"]],
        OutputKind::CX => &[&["ax"], &["qbar", "density"]],
        OutputKind::Cm => &[&["qdot", "q"], &["qbar", "density"]],
        OutputKind::CL | OutputKind::CD => &[&["ax"], &["az"], &["alpha"], &["qbar", "density"]],
        OutputKind::Expr(_) => &[],
    }
}

/// The first group of `needs` none of whose signals is in `known`.
fn missing(needs: &[&[&'static str]], known: &BTreeSet<String>) -> Option<String> {
    needs
        .iter()
        .find(|g| !g.iter().any(|s| known.contains(*s)))
        .map(|g| g.join("` or `"))
}

/// The first name of `expr` not in `known`.
fn unknown<'e>(expr: &'e Expr, known: &BTreeSet<String>) -> Option<&'e str> {
    expr.names().into_iter().find(|n| !known.contains(*n))
}

fn list(known: &BTreeSet<String>) -> String {
    known.iter().cloned().collect::<Vec<_>>().join(", ")
}

/// ` (did you mean `x`?)` for an unknown name close to a known one.
fn hint_in(bad: &str, known: &BTreeSet<String>) -> String {
    crate::tomlutil::hint(bad, known.iter().map(String::as_str))
}

/// Reads the model parts of a file into `spec` (equations, parameter settings, derived
/// signals, states, observations, method settings). `signals` are the names the records
/// hold (`None`: not known, as in a campaign whose records are simulated with every canonical
/// signal). Errors name the file, the key and its line, and the unknown name.
pub fn read_model(
    path: &Path,
    text: &str,
    parts: &ModelParts<'_>,
    signals: Option<&BTreeSet<String>>,
    spec: &mut EstimationSpec,
) -> Result<()> {
    let sec = |s: &str| format!("{}{s}", parts.prefix);
    let derived_sec = if parts.prefix.is_empty() {
        "data.derived".to_string()
    } else {
        sec("derived")
    };
    let mut known: BTreeSet<String> = match signals {
        Some(s) => s.clone(),
        None => Signal::ALL.iter().map(|s| s.name().to_string()).collect(),
    };
    // Derived signals, in dependency order.
    if let Some(derived) = parts.derived {
        let mut pending: Vec<(&String, Expr)> = Vec::new();
        for (name, s) in derived {
            let expr = Expr::parse(s)
                .map_err(|e| key_error(path, text, &derived_sec, name, format!("`{s}`: {e}")))?;
            ident_ls::data::check_signal_name(name)
                .map_err(|e| key_error(path, text, &derived_sec, name, e))?;
            if known.contains(name) {
                return Err(key_error(
                    path,
                    text,
                    &derived_sec,
                    name,
                    format!("`{name}` is already a signal of the records; a derived signal needs a new name"),
                ));
            }
            if expr.names().contains(&name.as_str()) {
                return Err(key_error(
                    path,
                    text,
                    &derived_sec,
                    name,
                    format!("`{name}` is defined by itself"),
                ));
            }
            pending.push((name, expr));
        }
        let all_derived: BTreeSet<String> = pending.iter().map(|(n, _)| (*n).clone()).collect();
        while !pending.is_empty() {
            let mut base = known.clone();
            base.extend(derivable(&known));
            let ready = pending
                .iter()
                .position(|(_, e)| unknown(e, &base).is_none());
            match ready {
                Some(i) => {
                    let (name, expr) = pending.remove(i);
                    known.insert(name.clone());
                    spec.derived.push(NamedExpr {
                        name: name.clone(),
                        expr,
                    });
                }
                None => {
                    let (name, expr) = &pending[0];
                    let bad = unknown(expr, &base).unwrap_or("?");
                    let why = if all_derived.contains(bad) {
                        format!("`{bad}` and `{name}` depend on each other")
                    } else {
                        format!(
                            "unknown signal `{bad}`{} (signals: {})",
                            hint_in(bad, &base),
                            list(&base)
                        )
                    };
                    return Err(key_error(path, text, &derived_sec, name, why));
                }
            }
        }
    }
    let mut signal_names = known.clone();
    signal_names.extend(derivable(&known));

    // Equations.
    let section = parts.equation_section;
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    for (i, e) in parts.equations.iter().enumerate() {
        let err = |key: &str, msg: String| key_error_nth(path, text, section, i, key, msg);
        if e.name.trim().is_empty() {
            return Err(err("name", "an equation needs a name".into()));
        }
        // Names that differ only by case or blanks (`Z`, `z`, `Z `) name their parameters
        // alike (`Z_alpha`, `z_alpha`, `Z _alpha`): one model, two spellings; refused.
        let key = e.name.trim().to_lowercase();
        if let Some(other) = seen.get(&key) {
            let msg = if *other == e.name {
                format!("equation `{}` is given twice", e.name)
            } else {
                format!(
                    "equation `{}` is named like equation `{other}` (names must differ by more than case or blanks)",
                    e.name
                )
            };
            return Err(err("name", msg));
        }
        seen.insert(key, e.name.clone());
        let output = OutputKind::parse(&e.output)
            .map_err(|x| err("output", format!("equation `{}`: {x}", e.name)))?;
        if let (Some(_), Some(m)) = (signals, missing(output_needs(&output), &signal_names)) {
            return Err(err(
                "output",
                format!(
                    "equation `{}`: output `{}` needs signal `{m}`, which the records do not give (signals: {})",
                    e.name,
                    e.output,
                    list(&signal_names)
                ),
            ));
        }
        if let OutputKind::Expr(x) = &output {
            if let Some(bad) = unknown(x, &signal_names) {
                return Err(err(
                    "output",
                    format!(
                        "equation `{}`: unknown signal `{bad}` in `{}`{} (signals: {})",
                        e.name,
                        e.output,
                        hint_in(bad, &signal_names),
                        list(&signal_names)
                    ),
                ));
            }
        }
        if e.regressors.is_empty() {
            return Err(err(
                "regressors",
                format!("equation `{}` has no regressors", e.name),
            ));
        }
        let mut regs: Vec<Regressor> = Vec::with_capacity(e.regressors.len());
        for r in &e.regressors {
            let reg = match r {
                RegressorFile::Text(t) => Regressor::parse(t),
                RegressorFile::Named { expr, name } => {
                    ident_ls::data::check_signal_name(name).map_err(|x| {
                        err("regressors", format!("equation `{}`: label: {x}", e.name))
                    })?;
                    Expr::parse(expr)
                        .map(|x| Regressor::expression(x, Some(name.clone())))
                        .map_err(|x| ident_ls::IdentError::Spec(format!("`{expr}`: {x}")))
                }
            }
            .map_err(|x| err("regressors", format!("equation `{}`: {x}", e.name)))?;
            if let (Some(_), Some(m)) = (signals, missing(regressor_needs(&reg), &signal_names)) {
                return Err(err(
                    "regressors",
                    format!(
                        "equation `{}`: regressor `{}` needs signal `{m}`, which the records do not give (signals: {})",
                        e.name,
                        r.text(),
                        list(&signal_names)
                    ),
                ));
            }
            if let Regressor::Expr(x) = &reg {
                if let Some(bad) = unknown(&x.expr, &signal_names) {
                    return Err(err(
                        "regressors",
                        format!(
                            "equation `{}`: unknown signal `{bad}` in `{}`{} (signals: {})",
                            e.name,
                            r.text(),
                            hint_in(bad, &signal_names),
                            list(&signal_names)
                        ),
                    ));
                }
            }
            if regs
                .iter()
                .any(|o| *o == reg || o.short_name() == reg.short_name())
            {
                return Err(err(
                    "regressors",
                    format!(
                        "equation `{}`: regressor `{}` is given twice",
                        e.name,
                        r.text()
                    ),
                ));
            }
            regs.push(reg);
        }
        // Structure determination: candidates and how to choose among them.
        match (&e.select, e.candidates.is_empty()) {
            (None, true) => {
                if e.prune.is_some() {
                    return Err(err(
                        "prune",
                        format!(
                            "equation `{}`: prune needs `candidates` and `select`",
                            e.name
                        ),
                    ));
                }
                if e.f_to_enter.is_some() || e.f_to_remove.is_some() {
                    return Err(err(
                        "f_to_enter",
                        format!(
                            "equation `{}`: f_to_enter/f_to_remove need select = \"stepwise\"",
                            e.name
                        ),
                    ));
                }
            }
            (None, false) => {
                return Err(err("candidates", format!("equation `{}`: candidates need `select = \"stepwise\"` or `\"orthogonal\"`", e.name)));
            }
            (Some(_), true) => {
                return Err(err(
                    "select",
                    format!("equation `{}`: select needs `candidates`", e.name),
                ));
            }
            (Some(how), false) => {
                let selection = match how.as_str() {
                    "stepwise" => {
                        let fe = e.f_to_enter.unwrap_or(4.0);
                        let fr = e.f_to_remove.unwrap_or(4.0);
                        if !(fe.is_finite() && fr.is_finite() && fe > 0.0 && fr > 0.0) {
                            return Err(err("f_to_enter", format!("equation `{}`: f_to_enter {fe} and f_to_remove {fr} must be positive", e.name)));
                        }
                        ident_ls::structure::Selection::Stepwise {
                            f_to_enter: fe,
                            f_to_remove: fr,
                        }
                    }
                    "orthogonal" => {
                        if e.f_to_enter.is_some() || e.f_to_remove.is_some() {
                            return Err(err("f_to_enter", format!("equation `{}`: f_to_enter/f_to_remove are stepwise settings; orthogonal functions choose the order by PSE", e.name)));
                        }
                        ident_ls::structure::Selection::Orthogonal
                    }
                    other => {
                        return Err(err(
                            "select",
                            format!(
                                "equation `{}`: `{other}`: expected \"stepwise\" or \"orthogonal\"",
                                e.name
                            ),
                        ));
                    }
                };
                let prune = match e.prune.as_deref() {
                    None | Some("pse") => ident_ls::structure::Prune::Pse,
                    Some("none") => ident_ls::structure::Prune::None,
                    Some(other) => {
                        return Err(err(
                            "prune",
                            format!(
                                "equation `{}`: prune `{other}`: expected \"pse\" or \"none\"",
                                e.name
                            ),
                        ));
                    }
                };
                let exprs = ident_ls::structure::expand_candidates(&e.candidates)
                    .map_err(|x| err("candidates", format!("equation `{}`: {x}", e.name)))?;
                let mut cands = Vec::new();
                for x in exprs {
                    let text = x.to_string();
                    let reg = match Regressor::parse(&text) {
                        Ok(r) if !matches!(r, Regressor::Expr(_)) => r,
                        _ => Regressor::expression(x, None),
                    };
                    if let (Some(_), Some(m)) =
                        (signals, missing(regressor_needs(&reg), &signal_names))
                    {
                        return Err(err("candidates", format!("equation `{}`: candidate `{text}` needs signal `{m}`, which the records do not give (signals: {})", e.name, list(&signal_names))));
                    }
                    if let Regressor::Expr(xr) = &reg {
                        if let Some(bad) = unknown(&xr.expr, &signal_names) {
                            return Err(err("candidates", format!("equation `{}`: unknown signal `{bad}` in candidate `{text}`{} (signals: {})", e.name, hint_in(bad, &signal_names), list(&signal_names))));
                        }
                    }
                    cands.push(reg);
                }
                spec.structure.push(ident_ls::structure::StructureSpec {
                    equation: e.name.clone(),
                    candidates: cands,
                    selection,
                    prune,
                });
            }
        }
        // fixed / start / bounds: keyed by the regressor as written, its label, or the
        // parameter name.
        let eq = EquationSpec {
            name: e.name.clone(),
            output,
            regressors: regs,
        };
        let names = eq.parameter_names();
        let param_of = |key: &str| -> Option<String> {
            e.regressors
                .iter()
                .zip(&eq.regressors)
                .zip(&names)
                .find(|((written, reg), pname)| {
                    written.text().trim() == key
                        || reg.short_name() == key
                        || pname.as_str() == key
                        || Regressor::parse(key).ok().as_ref() == Some(*reg)
                })
                .map(|(_, p)| p.clone())
        };
        let labels = eq
            .regressors
            .iter()
            .map(|r| r.short_name().to_string())
            .collect::<Vec<_>>()
            .join(", ");
        let resolve = |what: &str, key: &str| -> Result<String> {
            param_of(key).ok_or_else(|| {
                err(
                    what,
                    format!(
                        "equation `{}`: `{key}` is not one of its regressors ({labels})",
                        e.name
                    ),
                )
            })
        };
        for (k, v) in &e.fixed {
            if !v.is_finite() {
                return Err(err(
                    "fixed",
                    format!("equation `{}`: `{k}` = {v} is not finite", e.name),
                ));
            }
            spec.parameters.fixed.insert(resolve("fixed", k)?, *v);
        }
        if names.iter().all(|n| spec.parameters.fixed.contains_key(n)) {
            return Err(err(
                "fixed",
                format!(
                    "equation `{}`: every parameter is fixed; nothing to estimate",
                    e.name
                ),
            ));
        }
        for (k, v) in &e.start {
            if !v.is_finite() {
                return Err(err(
                    "start",
                    format!("equation `{}`: `{k}` = {v} is not finite", e.name),
                ));
            }
            spec.parameters.start.insert(resolve("start", k)?, *v);
        }
        for (k, [lo, hi]) in &e.bounds {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(err(
                    "bounds",
                    format!("equation `{}`: `{k}` = [{lo}, {hi}] must be two finite numbers, low < high", e.name),
                ));
            }
            let p = resolve("bounds", k)?;
            if let Some(s) = spec.parameters.start.get(&p) {
                if s < lo || s > hi {
                    return Err(err(
                        "bounds",
                        format!(
                            "equation `{}`: the start value {s} of `{k}` is outside [{lo}, {hi}]",
                            e.name
                        ),
                    ));
                }
            }
            spec.parameters.bounds.insert(p, [*lo, *hi]);
        }
        spec.equations.push(eq);
    }

    // States and observations: over signals, derived signals, states, equations,
    // observations.
    let mut model_names = signal_names.clone();
    model_names.extend(spec.equations.iter().map(|e| e.name.clone()));
    let mut defined: BTreeSet<String> = spec.equations.iter().map(|e| e.name.clone()).collect();
    for (i, s) in parts.states.iter().enumerate() {
        ident_ls::data::check_signal_name(&s.name)
            .map_err(|e| key_error_nth(path, text, &sec("state"), i, "name", e))?;
        if !defined.insert(s.name.clone()) {
            return Err(key_error_nth(
                path,
                text,
                &sec("state"),
                i,
                "name",
                format!(
                    "`{}` is defined twice (as a state, an equation or an observation)",
                    s.name
                ),
            ));
        }
        model_names.insert(s.name.clone());
    }
    for (i, o) in parts.observations.iter().enumerate() {
        ident_ls::data::check_signal_name(&o.name)
            .map_err(|e| key_error_nth(path, text, &sec("observation"), i, "name", e))?;
        if !defined.insert(o.name.clone()) {
            return Err(key_error_nth(
                path,
                text,
                &sec("observation"),
                i,
                "name",
                format!(
                    "`{}` is defined twice (as a state, an equation or an observation)",
                    o.name
                ),
            ));
        }
    }
    let model_expr = |table: &str, i: usize, key: &str, name: &str, text_: &str, what: &str| {
        let section = sec(table);
        let expr = parse_expr(path, text, &section, i, key, text_)?;
        if let Some(bad) = unknown(&expr, &model_names) {
            return Err(key_error_nth(
                path,
                text,
                &section,
                i,
                key,
                format!(
                    "{table} `{name}`: unknown name `{bad}`{} (signals, states and equations: {})",
                    hint_in(bad, &model_names),
                    list(&model_names)
                ),
            ));
        }
        if expr.uses_deriv() {
            return Err(key_error_nth(
                path,
                text,
                &section,
                i,
                key,
                format!("{table} `{name}`: deriv() has no meaning in a simulated {what}"),
            ));
        }
        Ok(NamedExpr {
            name: name.to_string(),
            expr,
        })
    };
    for (i, s) in parts.states.iter().enumerate() {
        let e = model_expr(
            "state",
            i,
            "derivative",
            &s.name,
            &s.derivative,
            "state equation",
        )?;
        spec.states.push(e);
    }
    for (i, o) in parts.observations.iter().enumerate() {
        let e = model_expr("observation", i, "value", &o.name, &o.value, "output")?;
        spec.observations.push(e);
    }
    if !spec.observations.is_empty() && spec.states.is_empty() {
        return Err(key_error_nth(
            path,
            text,
            &sec("observation"),
            0,
            "name",
            "observations are matched by the output error of [[state]] equations; give the states",
        ));
    }

    // Method settings.
    let mut settings = MethodSettings::default();
    if let Some(oe) = parts.output_error {
        let mut outputs_known: BTreeSet<String> =
            parts.states.iter().map(|s| s.name.clone()).collect();
        outputs_known.extend(parts.observations.iter().map(|o| o.name.clone()));
        outputs_known.extend(spec.equations.iter().map(|e| e.name.clone()));
        outputs_known.extend(spec.equations.iter().filter_map(|e| match &e.output {
            OutputKind::Expr(x) if x.names().len() == 1 && x.to_string() == x.names()[0] => {
                Some(x.to_string())
            }
            _ => None,
        }));
        for o in &oe.outputs {
            if parts.states.is_empty() {
                return Err(key_error(path, text, &sec("output_error"), "outputs", "matched outputs are chosen for a model of [[state]] equations; without them the outputs are the canonical states"));
            }
            if !outputs_known.contains(o) {
                return Err(key_error(path, text, &sec("output_error"), "outputs", format!("`{o}` is neither a state, an equation (or its output signal) nor an observation (known: {})", list(&outputs_known))));
            }
        }
        settings.outputs = oe.outputs.clone();
        settings.estimate_initial_states = match oe.initial_states.as_deref() {
            None | Some("measured") => false,
            Some("estimated") => true,
            Some(other) => {
                return Err(key_error(
                    path,
                    text,
                    &sec("output_error"),
                    "initial_states",
                    format!("`{other}`: expected \"measured\" or \"estimated\""),
                ))
            }
        };
        use ident_ls::output_error::Stabilise;
        settings.stabilise = match oe.stabilise.as_deref() {
            None | Some("auto") => Stabilise::Auto,
            Some("off") => Stabilise::Off,
            Some("decoupling") => Stabilise::Decoupling,
            Some("feedback") => Stabilise::Feedback,
            Some(other) => {
                return Err(key_error(
                    path,
                    text,
                    &sec("output_error"),
                    "stabilise",
                    format!(
                        "`{other}`: expected \"auto\", \"off\", \"decoupling\" or \"feedback\""
                    ),
                ))
            }
        };
        if let Some(k) = oe.feedback_gain_per_s {
            if !(k.is_finite() && k > 0.0 && k <= 1e3) {
                return Err(key_error(
                    path,
                    text,
                    &sec("output_error"),
                    "feedback_gain_per_s",
                    format!("{k} must be a gain within 0..1000 1/s"),
                ));
            }
            if settings.stabilise != Stabilise::Feedback {
                return Err(key_error(
                    path,
                    text,
                    &sec("output_error"),
                    "feedback_gain_per_s",
                    "applies to stabilise = \"feedback\" only",
                ));
            }
        }
        settings.feedback_gain_per_s = oe.feedback_gain_per_s;
    }
    if let Some(iv) = parts.iv {
        for s in &iv.instruments {
            if !signal_names.contains(s) {
                return Err(key_error(
                    path,
                    text,
                    &sec("iv"),
                    "instruments",
                    format!(
                        "unknown signal `{s}`{} (signals: {})",
                        hint_in(s, &signal_names),
                        list(&signal_names)
                    ),
                ));
            }
        }
        settings.instruments = iv.instruments.clone();
    }
    if let Some(ftr) = parts.ftr {
        if let Some([lo, hi]) = ftr.band_rad_s {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
                return Err(key_error(
                    path,
                    text,
                    &sec("ftr"),
                    "band_rad_s",
                    format!("[{lo}, {hi}] must be two positive frequencies, low < high"),
                ));
            }
            settings.ftr_band_rad_s = Some([lo, hi]);
        }
    }
    spec.settings = settings;
    Ok(())
}
