//! Model-structure determination on an [`EstimationSpec`]: each equation with candidates
//! ([`StructureSpec`]) has its regressors chosen from `regressors` (always in) and
//! `candidates` by [`select`] on the equation-error regression of the stacked manoeuvres;
//! the spec that comes back holds the chosen regressors, so every method then estimates the
//! chosen model.

use super::{select, Prune, Selection, Step};
use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{build_regression, EquationSpec, EstimationSpec, Regressor};

/// Candidates of one equation and how to choose among them.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StructureSpec {
    /// The equation (by name).
    pub equation: String,
    /// The candidate pool (besides the equation's regressors, which are always in).
    pub candidates: Vec<Regressor>,
    /// Stepwise or orthogonal.
    pub selection: Selection,
    /// Pruning by PSE of the model the procedure ends at (default) or none.
    pub prune: Prune,
}

/// What the determination chose for one equation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EquationStructure {
    /// The equation.
    pub equation: String,
    /// Labels of the chosen regressors (always-in first, then candidates in order of entry).
    pub selected: Vec<String>,
    /// Every step, with R^2, s^2, PSE and PRESS after it.
    pub steps: Vec<Step>,
}

/// Chooses the regressors of every equation of `spec.structure` (see the module
/// documentation); returns the spec with the chosen regressors (and no structure left to
/// determine), what was chosen, and the selection's warnings.
pub fn determine(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> Result<(EstimationSpec, Vec<EquationStructure>, Vec<String>), IdentError> {
    let mut out = spec.clone();
    out.structure.clear();
    let mut chosen = Vec::new();
    let mut warnings = Vec::new();
    for s in &spec.structure {
        let k = out
            .equations
            .iter()
            .position(|e| e.name == s.equation)
            .ok_or_else(|| {
                IdentError::Spec(format!(
                    "structure determination: no equation `{}`",
                    s.equation
                ))
            })?;
        let eq = &out.equations[k];
        let mut all = eq.regressors.clone();
        for c in &s.candidates {
            if !all
                .iter()
                .any(|r| r == c || r.short_name() == c.short_name())
            {
                all.push(c.clone());
            }
        }
        let wide = EquationSpec {
            name: eq.name.clone(),
            output: eq.output.clone(),
            regressors: all.clone(),
        };
        let reg = build_regression(manoeuvres, spec, &wide)?;
        let labels: Vec<String> = all.iter().map(|r| r.short_name().to_string()).collect();
        let always: Vec<usize> = (0..eq.regressors.len()).collect();
        let candidates: Vec<usize> = (eq.regressors.len()..all.len()).collect();
        let res = select(
            reg.h.as_ref(),
            &reg.z,
            &labels,
            &always,
            &candidates,
            &s.selection,
            s.prune,
        )
        .map_err(|e| match e {
            IdentError::Spec(m) => IdentError::Spec(format!("equation `{}`: {m}", eq.name)),
            other => other,
        })?;
        warnings.extend(
            res.warnings
                .iter()
                .map(|w| format!("equation `{}`: structure: {w}", eq.name)),
        );
        let regressors: Vec<Regressor> = res.selected.iter().map(|&j| all[j].clone()).collect();
        chosen.push(EquationStructure {
            equation: eq.name.clone(),
            selected: res.selected_labels.clone(),
            steps: res.steps,
        });
        out.equations[k].regressors = regressors;
    }
    Ok((out, chosen, warnings))
}
