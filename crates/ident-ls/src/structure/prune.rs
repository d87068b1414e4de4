//! Backward elimination by the predicted squared error (the final pass of both procedures,
//! [`super::Prune::Pse`]).
//!
//! Removing term `j` from a model of `p` terms changes
//! `PSE = SSR / N + sigma_max^2 p / N` by `(F_j s^2 - sigma_max^2) / N`, with `F_j` the
//! term's partial F and `s^2` the model's residual variance: the removal lowers PSE exactly
//! when `F_j < sigma_max^2 / s^2`, which is about `1 / (1 - R^2)`. The pass removes the term
//! whose removal lowers PSE most, refits, and repeats until no removal lowers it. It is
//! Morelli's PSE criterion (Morelli 1995; Morelli & Klein 2006, sec. 5.4) applied to the
//! terms of the model a procedure ended at, rather than only to the order of the ordered
//! functions: a term that entered early, when it explained much, and was made redundant by
//! later terms (a hinge imitating a curvature that `alpha^2` then explains) leaves.

use super::fit::{self, partial_f};
use super::stepwise::record;
use super::{Context, Step, StepAction};
use crate::error::IdentError;

/// Removes candidate terms of `entered` while a removal lowers PSE (ties: the lower column
/// index); appends a [`StepAction::Pruned`] step for each.
pub(super) fn run(
    ctx: &Context<'_>,
    entered: &mut Vec<usize>,
    steps: &mut Vec<Step>,
) -> Result<(), IdentError> {
    let mut current = ctx.fit(entered)?;
    while !entered.is_empty() {
        let mut order = entered.clone();
        order.sort_unstable();
        let mut best: Option<(usize, fit::Fit)> = None;
        for &c in &order {
            let without: Vec<usize> = entered.iter().copied().filter(|&e| e != c).collect();
            let reduced = ctx.fit(&without)?;
            if best.as_ref().is_none_or(|(_, b)| reduced.pse < b.pse) {
                best = Some((c, reduced));
            }
        }
        match best {
            Some((c, reduced)) if reduced.pse < current.pse => {
                let f = partial_f(reduced.ssr, &current);
                entered.retain(|&e| e != c);
                current = reduced;
                steps.push(record(ctx, StepAction::Pruned, c, f, &current, entered));
            }
            _ => break,
        }
    }
    Ok(())
}
