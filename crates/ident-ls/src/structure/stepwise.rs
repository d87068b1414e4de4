//! Stepwise regression (SIDPAC `swr`; Morelli & Klein 2006, sec. 5.4).

use super::fit::{self, orthogonalise, partial_f, unit};
use super::{Context, Step, StepAction};
use crate::error::IdentError;
use crate::solve::dot;

/// Runs the stepwise selection; returns the candidates of the final model in order of entry
/// and the steps.
pub(super) fn run(
    ctx: &Context<'_>,
    f_to_enter: f64,
    f_to_remove: f64,
    warnings: &mut Vec<String>,
) -> Result<(Vec<usize>, Vec<Step>), IdentError> {
    let n = ctx.data.rows();
    let mut entered: Vec<usize> = Vec::new();
    let mut current = ctx.fit(&entered)?;
    let mut visited: Vec<Vec<usize>> = vec![Vec::new()];
    let mut steps = Vec::new();
    let cap = 2 * ctx.candidates.len() + 10;
    let mut converged = false;
    for _ in 0..cap {
        let mut changed = false;
        // Entry: the largest partial F (largest partial correlation with the residual).
        if ctx.always.len() + entered.len() + 1 < n {
            let model = ctx.model(&entered);
            let mut best: Option<(f64, usize)> = None;
            for &c in &ctx.candidates {
                if entered.contains(&c) {
                    continue;
                }
                let mut w = unit(&ctx.data.cols[c]);
                orthogonalise(&mut w, &current.q);
                let ww = dot(&w, &w);
                if ctx.blocked(c, ww.sqrt(), &model, warnings) {
                    continue;
                }
                if visited.contains(&key(&entered, Some(c))) {
                    continue;
                }
                let we = dot(&w, &current.residuals);
                let reduction = we * we / ww;
                let ssr_with = (current.ssr - reduction).max(0.0);
                let dof = (n - model.len() - 1) as f64;
                let f = if ssr_with > 0.0 {
                    reduction / (ssr_with / dof)
                } else {
                    f64::INFINITY
                };
                if best.is_none_or(|(bf, _)| f > bf) {
                    best = Some((f, c));
                }
            }
            if let Some((f, c)) = best {
                if f > f_to_enter {
                    let ssr_without = current.ssr;
                    entered.push(c);
                    current = ctx.fit(&entered)?;
                    visited.push(key(&entered, None));
                    let f = partial_f(ssr_without, &current);
                    steps.push(record(ctx, StepAction::Added, c, f, &current, &entered));
                    changed = true;
                }
            }
        }
        // Removal: the smallest partial F below f_to_remove, repeatedly.
        while !entered.is_empty() {
            let mut order = entered.clone();
            order.sort_unstable();
            let mut worst: Option<(f64, usize, fit::Fit)> = None;
            for &c in &order {
                let without: Vec<usize> = entered.iter().copied().filter(|&e| e != c).collect();
                let reduced = ctx.fit(&without)?;
                let f = partial_f(reduced.ssr, &current);
                if worst.as_ref().is_none_or(|(wf, _, _)| f < *wf) {
                    worst = Some((f, c, reduced));
                }
            }
            match worst {
                Some((f, c, reduced)) if f < f_to_remove => {
                    entered.retain(|&e| e != c);
                    current = reduced;
                    visited.push(key(&entered, None));
                    steps.push(record(ctx, StepAction::Removed, c, f, &current, &entered));
                    changed = true;
                }
                _ => break,
            }
        }
        if !changed {
            converged = true;
            break;
        }
    }
    if !converged {
        warnings.push(format!(
            "stepwise regression stopped after {cap} rounds without converging; the last model is reported"
        ));
    }
    Ok((entered, steps))
}

/// The sorted candidate set `entered` (+ `add`), a visited-state key.
fn key(entered: &[usize], add: Option<usize>) -> Vec<usize> {
    let mut k: Vec<usize> = entered.iter().copied().chain(add).collect();
    k.sort_unstable();
    k
}

/// The step on column `c` with partial F `f`; `after` is the model after the step, whose
/// candidate terms are `entered`.
pub(super) fn record(
    ctx: &Context<'_>,
    action: StepAction,
    c: usize,
    f: f64,
    after: &fit::Fit,
    entered: &[usize],
) -> Step {
    Step {
        action,
        label: ctx.labels[c].clone(),
        partial_f: f,
        r_squared: after.r_squared,
        s2: after.s2,
        pse: after.pse,
        press: after.press,
        terms: ctx.terms(entered),
    }
}
