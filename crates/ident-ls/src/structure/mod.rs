//! # Model structure determination: which candidate regressors belong in the model
//!
//! Two procedures of NASA SIDPAC, both choosing columns of a regressor matrix `H` (`N x p`)
//! for an output `z`, starting from columns that are always in the model (the bias):
//!
//! * **Stepwise regression** ([`Selection::Stepwise`], SIDPAC `swr`; Morelli & Klein,
//!   *Aircraft System Identification*, 2006, sec. 5.4). Each step, the candidate not in the
//!   model with the largest partial correlation with the current residual (equivalently the
//!   largest partial F when added) enters if its partial F
//!   `F = (SSR_without - SSR_with) / s^2_with` exceeds `f_to_enter`; then every candidate
//!   term in the model whose partial F (the same ratio, for dropping it) is below
//!   `f_to_remove` leaves, the smallest first. It stops when nothing changes; a model (set of
//!   terms) already visited is never entered again, and at most `2 * candidates + 10`
//!   add/remove rounds are taken (a warning if the cap is reached). Defaults 4 / 4
//!   ([`Selection::stepwise`]).
//! * **Multivariate orthogonal functions** ([`Selection::Orthogonal`], SIDPAC `mof` /
//!   `offit`; Morelli, "Global nonlinear aerodynamic modeling using multivariate orthogonal
//!   functions", J. Aircraft 32(2), 1995). The always-in columns are orthogonalised first,
//!   then the candidates by modified Gram-Schmidt, at each stage taking the remaining
//!   candidate whose orthogonalised function `p_j` reduces the residual most (largest
//!   `(p_j' z)^2 / (p_j' p_j)`); this orders them. The model order is the one of minimum PSE
//!   (ties: the lower order); the chosen functions are retransformed to the original
//!   regressors by solving the least-squares problem on the chosen original columns by QR
//!   ([`StructureResult::fit`]), which is the retransformation done without the triangular
//!   back-mapping.
//! * **Pruning by PSE** ([`Prune::Pse`], the default of both): the model either procedure
//!   ends at loses, one at a time, every candidate term whose removal lowers PSE (a term
//!   stays only while its partial F exceeds `sigma_max^2 / s^2`, about `1 / (1 - R^2)`; see
//!   `prune.rs`). Stepwise regression's F test at SIDPAC's 4 lets each of `k` irrelevant
//!   candidates in with a chance of about 5 %, and an ordered function that explained much
//!   when it entered can be made redundant by later ones; both leave here. [`Prune::None`]
//!   gives the procedures as SIDPAC runs them.
//!
//! ## Statistics of every step ([`Step`])
//!
//! With `e` the residuals, `SSR = e'e`, `p` the number of terms, `N` the rows:
//!
//! * `s^2 = SSR / (N - p)`; `R^2 = 1 - SSR / sum (z - mean z)^2`.
//! * `PRESS = sum_i (e_i / (1 - h_ii))^2`, `h_ii = sum_k Q_ik^2` the hat-matrix diagonal from
//!   the thin `Q` (the sum of squared leave-one-out prediction errors, without refitting).
//! * `PSE = SSR / N + sigma_max^2 p / N` (Morelli 1991, SIDPAC), with
//!   `sigma_max^2 = sum (z - mean z)^2 / N` the variance of `z` about its mean, the upper
//!   bound SIDPAC uses: the mean squared fit error plus a penalty on the number of terms.
//!
//! Every fit is a QR of the column-scaled regressors (modified Gram-Schmidt, reorthogonalised
//! once, giving `Q` itself), never the normal equations; the final model is solved by
//! [`crate::least_squares`] (standard errors, diagnostics).
//!
//! ## Correlated candidates
//!
//! * A candidate whose orthogonalised norm (against the model) is below
//!   [`COLLINEAR_NORM_RATIO`] of its own norm, or whose correlation with a column already in
//!   the model exceeds [`COLLINEAR_CORRELATION`] in magnitude, is never selected, and a
//!   warning names it, the model column and their correlation.
//! * Every pair of candidates correlated above [`AMBIGUOUS_CORRELATION`] gives a warning that
//!   the data do not determine the choice between them.
//!
//! Correlations are centred (Pearson); constant columns (the bias) have none. Everything is
//! deterministic: no threads, fixed orders, ties broken by the lower column index.
//!
//! [`expand_candidates`] turns generated candidate texts (`poly(alpha, 3)`,
//! `spline(alpha, [0.1, 0.2])`) into expressions.

mod candidates;
mod fit;
mod orthogonal;
mod prune;
mod spec;
mod stepwise;

pub use spec::{determine, EquationStructure, StructureSpec};

pub use candidates::expand_candidates;

use crate::error::IdentError;
use crate::solve::{dot, LsSolution};
use faer::{Mat, MatRef};

/// Orthogonalised norm (relative to the column's own norm) below which a candidate is a
/// linear combination of the model (never selected).
pub const COLLINEAR_NORM_RATIO: f64 = 1e-8;
/// Correlation magnitude with a column of the model above which a candidate is never selected.
///
/// 0.99, not 0.95: `alpha` and `alpha^2` over a sweep `0 .. alpha_max` correlate at 0.97
/// (0.968 for a uniform sweep, whatever `alpha_max`), and both belong in many models.
pub const COLLINEAR_CORRELATION: f64 = 0.99;
/// Correlation magnitude between two candidates above which a warning says the data do not
/// determine the choice between them.
pub const AMBIGUOUS_CORRELATION: f64 = 0.9;

/// How regressors are selected.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Selection {
    /// Stepwise regression (SIDPAC `swr`) with partial-F thresholds.
    Stepwise {
        /// A candidate enters when its partial F exceeds this (SIDPAC 4).
        f_to_enter: f64,
        /// A term leaves when its partial F falls below this (SIDPAC 4).
        f_to_remove: f64,
    },
    /// Multivariate orthogonal functions (SIDPAC `mof`/`offit`), order by minimum PSE.
    Orthogonal,
}

impl Selection {
    /// Stepwise regression with SIDPAC's thresholds: F to enter 4, F to remove 4.
    pub fn stepwise() -> Selection {
        Selection::Stepwise {
            f_to_enter: 4.0,
            f_to_remove: 4.0,
        }
    }
}

/// What is done with the model a procedure ends at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Prune {
    /// Backward elimination while a removal lowers PSE (the default).
    #[default]
    Pse,
    /// Nothing: the procedure's model as it ends.
    None,
}

/// What a step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum StepAction {
    /// A term entered the model.
    Added,
    /// A term left the model (its partial F fell below `f_to_remove`).
    Removed,
    /// A term left the model because its removal lowers PSE ([`Prune::Pse`]).
    Pruned,
}

/// One step of a selection, with the statistics of the model after it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Step {
    /// Added or removed.
    pub action: StepAction,
    /// The label of the term added or removed.
    pub label: String,
    /// Its partial F, `(SSR_without - SSR_with) / s^2_with`.
    pub partial_f: f64,
    /// `R^2` of the model after the step.
    pub r_squared: f64,
    /// Residual variance `s^2 = SSR / (N - p)` after the step.
    pub s2: f64,
    /// Predicted squared error `SSR / N + sigma_max^2 p / N` after the step.
    pub pse: f64,
    /// `PRESS = sum (e_i / (1 - h_ii))^2` after the step.
    pub press: f64,
    /// The labels of the model's terms after the step (always-in first, then candidates in
    /// order of entry).
    pub terms: Vec<String>,
}

/// The outcome of [`select`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StructureResult {
    /// The chosen column indices: always-in first, then candidates in the order they entered
    /// the final model.
    pub selected: Vec<usize>,
    /// Their labels.
    pub selected_labels: Vec<String>,
    /// Every step taken (for [`Selection::Orthogonal`] also those beyond the chosen order).
    pub steps: Vec<Step>,
    /// Correlation and convergence warnings, with the names and numbers.
    pub warnings: Vec<String>,
    /// The least-squares solution on the selected columns ([`crate::least_squares`]);
    /// `None` when nothing is selected.
    pub fit: Option<LsSolution>,
}

/// Selects regressors: `always` = column indices always in the model (e.g. the bias),
/// `candidates` = the pool, of `h` (`N x p`, all columns, `labels[j]` names column `j`), output
/// `z`; `prune` what is done with the model the procedure ends at. See the module
/// documentation for the procedures and statistics.
///
/// # Errors
/// [`IdentError::Spec`]: sizes that do not match, no candidates, an index out of range,
/// repeated or in both lists; [`IdentError::TooFewSamples`] for fewer rows than always-in
/// columns + 1 (a candidate can enter only while rows exceed the terms + 1); [`IdentError::Numerical`]
/// for non-finite data; [`IdentError::Collinear`] when the always-in columns are collinear.
///
/// ```
/// use ident_ls::faer::Mat;
/// use ident_ls::structure::{select, Prune, Selection};
///
/// // z = 1 + 2 x1 + noise; candidates x1, x2, x3 (independent signals).
/// let n = 300;
/// let mut seed = 12345u64;
/// let mut noise = || {
///     seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
///     (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
/// };
/// let x = |k: f64, i: usize| (k * i as f64 * 0.05).sin();
/// let h = Mat::<f64>::from_fn(n, 4, |i, j| if j == 0 { 1.0 } else { x(j as f64 + 0.3, i) });
/// let z: Vec<f64> = (0..n).map(|i| 1.0 + 2.0 * h[(i, 1)] + 0.05 * noise()).collect();
/// let labels: Vec<String> = ["bias", "x1", "x2", "x3"].map(String::from).into();
///
/// let r = select(h.as_ref(), &z, &labels, &[0], &[1, 2, 3], &Selection::stepwise(), Prune::Pse)?;
/// assert_eq!(r.selected_labels, ["bias", "x1"]);
/// assert_eq!(r.steps[0].label, "x1");
/// let fit = r.fit.unwrap();
/// assert!((fit.theta[1] - 2.0).abs() < 0.01);
///
/// let r = select(h.as_ref(), &z, &labels, &[0], &[1, 2, 3], &Selection::Orthogonal, Prune::Pse)?;
/// assert_eq!(r.selected, [0, 1]);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
pub fn select(
    h: MatRef<'_, f64>,
    z: &[f64],
    labels: &[String],
    always: &[usize],
    candidates: &[usize],
    how: &Selection,
    prune: Prune,
) -> Result<StructureResult, IdentError> {
    check(h, z, labels, always, candidates)?;
    let cols: Vec<Vec<f64>> = (0..h.ncols())
        .map(|j| h.col(j).iter().copied().collect())
        .collect();
    let data = fit::Data::new(cols, z);
    let ctx = Context::new(&data, labels, always, candidates);
    let mut warnings = ctx.pair_warnings();
    let (mut entered, mut steps) = match *how {
        Selection::Stepwise {
            f_to_enter,
            f_to_remove,
        } => stepwise::run(&ctx, f_to_enter, f_to_remove, &mut warnings)?,
        Selection::Orthogonal => orthogonal::run(&ctx, &mut warnings)?,
    };
    if prune == Prune::Pse {
        prune::run(&ctx, &mut entered, &mut steps)?;
    }
    let selected: Vec<usize> = always.iter().chain(&entered).copied().collect();
    let selected_labels: Vec<String> = selected.iter().map(|&j| labels[j].clone()).collect();
    let fit = if selected.is_empty() {
        None
    } else {
        let sub = Mat::<f64>::from_fn(h.nrows(), selected.len(), |i, k| h[(i, selected[k])]);
        Some(crate::solve::least_squares(
            sub.as_ref(),
            z,
            &selected_labels,
        )?)
    };
    Ok(StructureResult {
        selected,
        selected_labels,
        steps,
        warnings,
        fit,
    })
}

/// The argument checks of [`select`].
fn check(
    h: MatRef<'_, f64>,
    z: &[f64],
    labels: &[String],
    always: &[usize],
    candidates: &[usize],
) -> Result<(), IdentError> {
    let (n, p) = (h.nrows(), h.ncols());
    if z.len() != n || labels.len() != p {
        return Err(IdentError::Spec(format!(
            "model structure: {} outputs and {} labels for a {n} x {p} regressor matrix",
            z.len(),
            labels.len()
        )));
    }
    if candidates.is_empty() {
        return Err(IdentError::Spec(
            "model structure: no candidate regressors".into(),
        ));
    }
    let mut seen = vec![false; p];
    for &j in always.iter().chain(candidates) {
        if j >= p {
            return Err(IdentError::Spec(format!(
                "model structure: column index {j} out of range (the regressor matrix has {p} columns)"
            )));
        }
        if seen[j] {
            let where_ = if always.contains(&j) && candidates.contains(&j) {
                "both always in the model and a candidate"
            } else {
                "listed twice"
            };
            return Err(IdentError::Spec(format!(
                "model structure: column {j} (`{}`) is {where_}",
                labels[j]
            )));
        }
        seen[j] = true;
    }
    if n <= always.len() {
        return Err(IdentError::TooFewSamples {
            equation: "model structure".into(),
            samples: n,
            regressors: always.iter().map(|&j| labels[j].clone()).collect(),
        });
    }
    if z.iter().any(|v| !v.is_finite()) {
        return Err(IdentError::Numerical(
            "model structure: non-finite output value".into(),
        ));
    }
    for &j in always.iter().chain(candidates) {
        if h.col(j).iter().any(|v| !v.is_finite()) {
            return Err(IdentError::Numerical(format!(
                "model structure: non-finite value in regressor `{}`",
                labels[j]
            )));
        }
    }
    Ok(())
}

/// What both procedures share: the data, the labels, the lists and the centred columns.
struct Context<'a> {
    data: &'a fit::Data<'a>,
    labels: &'a [String],
    always: &'a [usize],
    /// The candidates in ascending column order (the tie-break order).
    candidates: Vec<usize>,
    /// Centred unit-norm columns (`None` for a constant column), by column index.
    centred: Vec<Option<Vec<f64>>>,
}

impl<'a> Context<'a> {
    fn new(
        data: &'a fit::Data<'a>,
        labels: &'a [String],
        always: &'a [usize],
        candidates: &[usize],
    ) -> Self {
        let mut sorted = candidates.to_vec();
        sorted.sort_unstable();
        let centred = data
            .cols
            .iter()
            .enumerate()
            .map(|(j, c)| {
                if !(always.contains(&j) || candidates.contains(&j)) {
                    return None;
                }
                let mean = c.iter().sum::<f64>() / c.len() as f64;
                let v: Vec<f64> = c.iter().map(|x| x - mean).collect();
                let norm = dot(&v, &v).sqrt();
                let scale = dot(c, c).sqrt();
                (norm > 1e-12 * scale && norm > 0.0).then(|| v.iter().map(|x| x / norm).collect())
            })
            .collect();
        Context {
            data,
            labels,
            always,
            candidates: sorted,
            centred,
        }
    }

    /// Correlation of columns `a` and `b` (`None` when one is constant).
    fn correlation(&self, a: usize, b: usize) -> Option<f64> {
        match (&self.centred[a], &self.centred[b]) {
            (Some(x), Some(y)) => Some(dot(x, y)),
            _ => None,
        }
    }

    /// The always-in columns followed by `entered`.
    fn model(&self, entered: &[usize]) -> Vec<usize> {
        self.always.iter().chain(entered).copied().collect()
    }

    /// The labels of the always-in columns followed by `entered`.
    fn terms(&self, entered: &[usize]) -> Vec<String> {
        self.model(entered)
            .iter()
            .map(|&j| self.labels[j].clone())
            .collect()
    }

    /// Fits the always-in columns plus `entered` (an error when the always-in columns are
    /// collinear; a collinear candidate is excluded before it is fitted).
    fn fit(&self, entered: &[usize]) -> Result<fit::Fit, IdentError> {
        let idx = self.model(entered);
        fit::fit(self.data, &idx).map_err(|k| IdentError::Collinear {
            equation: "model structure".into(),
            regressors: idx[..=k].iter().map(|&j| self.labels[j].clone()).collect(),
            condition_number: f64::INFINITY,
        })
    }

    /// Whether candidate `c`, with orthogonalised norm ratio `ratio` against the model
    /// `model`, is too close to the model to be selected; if so the warning, once.
    fn blocked(&self, c: usize, ratio: f64, model: &[usize], warnings: &mut Vec<String>) -> bool {
        let strongest = model
            .iter()
            .filter_map(|&m| self.correlation(c, m).map(|r| (m, r)))
            .fold(None::<(usize, f64)>, |best, (m, r)| match best {
                Some((_, b)) if b.abs() >= r.abs() => best,
                _ => Some((m, r)),
            });
        let warning = if ratio.is_nan() || ratio < COLLINEAR_NORM_RATIO {
            let with = match strongest {
                Some((m, r)) => format!(
                    "; most correlated with `{}` (correlation {r:.4})",
                    self.labels[m]
                ),
                None => String::new(),
            };
            Some(format!(
                "candidate `{}` is a linear combination of the model terms ({}): orthogonalised norm {ratio:.2e} of its own{with}; not selected",
                self.labels[c],
                model.iter().map(|&m| format!("`{}`", self.labels[m])).collect::<Vec<_>>().join(", ")
            ))
        } else {
            match strongest {
                Some((m, r)) if r.abs() > COLLINEAR_CORRELATION => Some(format!(
                    "candidate `{}` is nearly collinear with `{}` in the model (correlation {r:.4}, limit {COLLINEAR_CORRELATION}); not selected",
                    self.labels[c], self.labels[m]
                )),
                _ => None,
            }
        };
        match warning {
            Some(w) => {
                if !warnings.contains(&w) {
                    warnings.push(w);
                }
                true
            }
            None => false,
        }
    }

    /// A warning for every candidate pair correlated above [`AMBIGUOUS_CORRELATION`].
    fn pair_warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        for (k, &a) in self.candidates.iter().enumerate() {
            for &b in &self.candidates[k + 1..] {
                if let Some(r) = self.correlation(a, b) {
                    if r.abs() > AMBIGUOUS_CORRELATION {
                        w.push(format!(
                            "candidates `{}` and `{}` are strongly correlated (correlation {r:.4}): the choice between them is not determined by the data",
                            self.labels[a], self.labels[b]
                        ));
                    }
                }
            }
        }
        w
    }
}
