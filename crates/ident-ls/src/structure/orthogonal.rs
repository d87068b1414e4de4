//! Multivariate orthogonal functions (SIDPAC `mof`/`offit`; Morelli 1995).

use super::fit::{self, orthogonalise, partial_f, unit};
use super::stepwise::record;
use super::{Context, Step, StepAction};
use crate::error::IdentError;
use crate::solve::dot;

/// Orders the candidates by modified Gram-Schmidt (largest residual reduction first), fits
/// every order and keeps the one of minimum PSE; returns the kept candidates in order and a
/// step for every ordered function.
pub(super) fn run(
    ctx: &Context<'_>,
    warnings: &mut Vec<String>,
) -> Result<(Vec<usize>, Vec<Step>), IdentError> {
    let n = ctx.data.rows();
    let base = ctx.fit(&[])?;
    let mut q = base.q.clone();
    let mut residual = base.residuals.clone();
    // The candidates orthogonalised against the always-in columns (unit norm on entry, so
    // the norm left is the ratio to the original norm).
    let mut remaining: Vec<(usize, Vec<f64>)> = ctx
        .candidates
        .iter()
        .map(|&c| {
            let mut w = unit(&ctx.data.cols[c]);
            orthogonalise(&mut w, &q);
            (c, w)
        })
        .collect();
    let mut order: Vec<usize> = Vec::new();
    while !remaining.is_empty() && ctx.always.len() + order.len() + 1 < n {
        let model = ctx.model(&order);
        remaining.retain(|(c, w)| !ctx.blocked(*c, dot(w, w).sqrt(), &model, warnings));
        // Ascending column order: a strictly larger reduction wins, ties keep the lower index.
        let mut best: Option<(f64, usize)> = None;
        for (k, (_, w)) in remaining.iter().enumerate() {
            let we = dot(w, &residual);
            let reduction = we * we / dot(w, w);
            if best.is_none_or(|(b, _)| reduction > b) {
                best = Some((reduction, k));
            }
        }
        let Some((_, k)) = best else { break };
        let (c, mut p) = remaining.remove(k);
        orthogonalise(&mut p, &q);
        let norm = dot(&p, &p).sqrt();
        p.iter_mut().for_each(|x| *x /= norm);
        let pe = dot(&p, &residual);
        residual.iter_mut().zip(&p).for_each(|(r, v)| *r -= pe * v);
        for (_, w) in remaining.iter_mut() {
            let pw = dot(&p, w);
            w.iter_mut().zip(&p).for_each(|(x, v)| *x -= pw * v);
        }
        q.push(p);
        order.push(c);
    }
    // Every order refitted on the original columns; PSE chooses.
    let mut steps = Vec::with_capacity(order.len());
    let mut previous = base;
    let mut best = (previous.pse, 0usize);
    for k in 1..=order.len() {
        let this: fit::Fit = ctx.fit(&order[..k])?;
        let f = partial_f(previous.ssr, &this);
        steps.push(record(
            ctx,
            StepAction::Added,
            order[k - 1],
            f,
            &this,
            &order[..k],
        ));
        if this.pse < best.0 {
            best = (this.pse, k);
        }
        previous = this;
    }
    order.truncate(best.1);
    Ok((order, steps))
}
