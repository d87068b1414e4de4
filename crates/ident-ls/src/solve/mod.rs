//! Linear least squares by QR (faer), with ordinary and coloured-residual standard errors and
//! regressor diagnostics. This is the solver every method of `ident-ls` shares.
//!
//! # Coloured residuals (Morelli 1999, SIDPAC `r_colores`)
//! With residuals `v` that are correlated in time, the parameter covariance is
//! `Cov = (H'H)^-1 [sum_i sum_j h_i R(i-j) h_j'] (H'H)^-1`, `h_i` the i-th row of `H` and
//! `R(k)` the residual autocovariance estimate `R(k) = sum_t v_t v_(t+k) / (N - p)`
//! (SIDPAC divides by `N`; `N - p` makes the lag-0 term equal the ordinary `s^2`, so on white
//! residuals both standard errors agree). Lags are paired only within one manoeuvre
//! (segment). The double sum is computed as `H' G` with `G` the columns of `H` filtered by
//! `R(-L..L)`: `O(N L p)` time and `O(N p)` memory, no `N x N` matrix.
//!
//! The lag sum is truncated at `L`: with `rho(k) = R(k)/R(0)` and the threshold
//! `tau = max(0.05, 2/sqrt(N))` (the level below which `rho` is indistinguishable from zero),
//! `k_d` is the first lag from which `|rho|` stays below `tau` over the next `max(5, k_d)`
//! lags, and `L = min(2 k_d, MAX_LAG, longest segment - 1)`, [`MAX_LAG`] = 1000.
//! When no such `k_d` exists below the cap, the sum runs to the cap: the complete Morelli
//! sum (as `r_colores`) when the cap is the segment length, and a warning
//! ([`LsSolution::lag_truncated`]) when the cap is `MAX_LAG`. Should the truncated sum give a negative variance
//! (possible, the truncated estimate is not guaranteed positive semi-definite), that
//! parameter's coloured standard error is the ordinary one and
//! [`LsSolution::colored_fallback`] says so.

use crate::error::IdentError;
use faer::{Mat, MatRef, Par};
use stats::mat_to_rows;
use std::borrow::Cow;

pub(crate) mod stats;

/// Largest residual-autocorrelation lag in the coloured-residual correction.
pub const MAX_LAG: usize = 1000;

/// Condition number (column-scaled) above which regressors are reported as collinear (error).
pub const COLLINEAR_CONDITION: f64 = 1e10;
/// Condition number (column-scaled) above which a warning is given.
pub const WARN_CONDITION: f64 = 100.0;
/// Variance-inflation factor above which a warning is given.
pub const WARN_VIF: f64 = 10.0;

/// The solution of one linear regression `z = H theta + v`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LsSolution {
    /// Regressor (parameter) names, in column order.
    pub names: Vec<String>,
    /// Estimates.
    pub theta: Vec<f64>,
    /// Ordinary standard errors, `sqrt(diag(s^2 (H'H)^-1))`.
    pub std_error: Vec<f64>,
    /// Standard errors corrected for coloured residuals (Morelli's method).
    pub std_error_colored: Vec<f64>,
    /// Ordinary covariance `s^2 (H'H)^-1`, row-major.
    pub covariance: Vec<Vec<f64>>,
    /// Coloured-residual covariance, row-major.
    pub covariance_colored: Vec<Vec<f64>>,
    /// `(H'H)^-1`, row-major.
    pub hth_inv: Vec<Vec<f64>>,
    /// Residuals `z - H theta`.
    pub residuals: Vec<f64>,
    /// The output `z` the equation was fitted to (the model is `z - residuals`).
    pub output: Vec<f64>,
    /// Residual variance `s^2 = v'v / (N - p)`.
    pub residual_variance: f64,
    /// Root-mean-square residual `sqrt(v'v / N)`.
    pub residual_rms: f64,
    /// Coefficient of determination `1 - v'v / sum (z - mean z)^2` (NaN if `z` is constant).
    pub r_squared: f64,
    /// Condition number of `H` with its columns scaled to unit norm.
    pub condition_number: f64,
    /// Number of rows.
    pub samples: usize,
    /// Largest lag in the coloured-residual sum.
    pub max_lag: usize,
    /// True when the residual autocorrelation had not decayed by [`MAX_LAG`] (the lag sum was
    /// cut short of the record length).
    pub lag_truncated: bool,
    /// Names of parameters whose coloured variance came out negative (ordinary used instead).
    pub colored_fallback: Vec<String>,
    /// Diagnostics of the non-constant regressors.
    pub diagnostics: Diagnostics,
}

/// Correlations and variance-inflation factors of the non-constant regressors (a constant
/// column such as the bias has neither).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Diagnostics {
    /// Names of the non-constant regressors.
    pub regressors: Vec<String>,
    /// Their (centred) correlation matrix, row-major.
    pub correlation: Vec<Vec<f64>>,
    /// Variance-inflation factors `diag(corr^-1)` (`1/(1 - R_j^2)` of each regressor on the
    /// others and a constant).
    pub vif: Vec<f64>,
    /// The largest VIF (1 when there is at most one non-constant regressor).
    pub max_vif: f64,
}

impl LsSolution {
    /// An empty solution (a slot [`least_squares_shared`] fills).
    fn placeholder() -> Self {
        LsSolution {
            names: Vec::new(),
            theta: Vec::new(),
            std_error: Vec::new(),
            std_error_colored: Vec::new(),
            covariance: Vec::new(),
            covariance_colored: Vec::new(),
            hth_inv: Vec::new(),
            residuals: Vec::new(),
            output: Vec::new(),
            residual_variance: f64::NAN,
            residual_rms: f64::NAN,
            r_squared: f64::NAN,
            condition_number: f64::NAN,
            samples: 0,
            max_lag: 0,
            lag_truncated: false,
            colored_fallback: Vec::new(),
            diagnostics: Diagnostics::default(),
        }
    }

    /// Index of a parameter by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Collinearity warnings (condition number above [`WARN_CONDITION`], VIFs above
    /// [`WARN_VIF`]), with the numbers, for equation `equation`.
    pub fn collinearity_warnings(&self, equation: &str) -> Vec<String> {
        let mut w = Vec::new();
        let d = &self.diagnostics;
        let high: Vec<String> = d
            .regressors
            .iter()
            .zip(&d.vif)
            .filter(|(_, v)| **v > WARN_VIF)
            .map(|(n, v)| format!("{n} {v:.1}"))
            .collect();
        if self.condition_number > WARN_CONDITION || !high.is_empty() {
            let mut s = format!(
                "equation `{equation}`: regressors nearly collinear: condition number of the column-scaled regressor matrix {:.1} (warning above {WARN_CONDITION})",
                self.condition_number
            );
            if high.is_empty() {
                s.push_str(&format!(", max VIF {:.1}", d.max_vif));
            } else {
                s.push_str(&format!(", VIF above {WARN_VIF}: {}", high.join(", ")));
            }
            if let Some((i, j, r)) = strongest_correlation(d) {
                s.push_str(&format!(
                    "; strongest correlation {} / {} r = {r:.3}",
                    d.regressors[i], d.regressors[j]
                ));
            }
            s.push_str("; their estimates and standard errors are unreliable");
            w.push(s);
        }
        if self.lag_truncated {
            w.push(format!(
                "equation `{equation}`: residual autocorrelation has not decayed within {} lags; the coloured-residual standard errors may be too small",
                self.max_lag
            ));
        }
        if !self.colored_fallback.is_empty() {
            w.push(format!(
                "equation `{equation}`: coloured-residual variance of {} came out negative (truncated lag sum); the ordinary standard error is reported there",
                self.colored_fallback.join(", ")
            ));
        }
        w
    }
}

fn strongest_correlation(d: &Diagnostics) -> Option<(usize, usize, f64)> {
    let n = d.regressors.len();
    let mut best: Option<(usize, usize, f64)> = None;
    for i in 0..n {
        for j in i + 1..n {
            let r = d.correlation[i][j];
            if best.is_none_or(|(_, _, b)| r.abs() > b.abs()) {
                best = Some((i, j, r));
            }
        }
    }
    best
}

/// Solves `z = H theta + v` for one record (see [`least_squares_segments`]).
///
/// ```
/// use ident_ls::{faer::Mat, least_squares};
///
/// // z = 2 x - 1, exactly: theta = (2, -1), standard errors at rounding level.
/// let x: Vec<f64> = (0..20).map(|i| (i as f64 * 0.3).sin()).collect();
/// let h = Mat::<f64>::from_fn(20, 2, |i, j| if j == 0 { x[i] } else { 1.0 });
/// let z: Vec<f64> = x.iter().map(|x| 2.0 * x - 1.0).collect();
/// let sol = least_squares(h.as_ref(), &z, &["x".into(), "bias".into()])?;
/// assert!((sol.theta[0] - 2.0).abs() < 1e-12 && (sol.theta[1] + 1.0).abs() < 1e-12);
/// assert!(sol.std_error[0] < 1e-10);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
pub fn least_squares(
    h: MatRef<'_, f64>,
    z: &[f64],
    names: &[String],
) -> Result<LsSolution, IdentError> {
    least_squares_segments(h, z, names, &[h.nrows()], "regression")
}

/// Solves `z = H theta + v` by QR of the column-scaled `H` (never the normal equations).
/// `segments` are the lengths of the stacked manoeuvres (they sum to the rows of `H`);
/// residual autocorrelation is estimated and applied within segments only.
/// `equation` names the regression in errors.
///
/// Errors: fewer rows than columns + 1 ([`IdentError::TooFewSamples`]), a zero column or a
/// column-scaled condition number above [`COLLINEAR_CONDITION`] ([`IdentError::Collinear`],
/// naming the regressors of the near-null direction), non-finite data.
pub fn least_squares_segments(
    h: MatRef<'_, f64>,
    z: &[f64],
    names: &[String],
    segments: &[usize],
    equation: &str,
) -> Result<LsSolution, IdentError> {
    solve_with(h, z, names, segments, equation, ResidualModel::Colored)
}

/// How the residuals' correlation in time enters the second standard error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ResidualModel {
    /// Morelli's coloured-residual covariance, the middle matrix in column-scaled
    /// coordinates (least squares).
    Colored,
    /// The same sum applied to the unscaled `(H'H)^-1` (instrumental variables, where the
    /// residuals are not those of the solved regression).
    ColoredUnscaled,
    /// Uncorrelated residuals (frequency domain): the coloured covariance is the ordinary one
    /// and no lag sum is taken.
    White,
}

/// [`least_squares_segments`] with the residual model chosen: QR solve, residuals, then the
/// shared statistics tail.
pub(crate) fn solve_with(
    h: MatRef<'_, f64>,
    z: &[f64],
    names: &[String],
    segments: &[usize],
    equation: &str,
    model: ResidualModel,
) -> Result<LsSolution, IdentError> {
    let qr = qr_solve(h, z, names, segments, equation)?;
    let residuals = residuals_of(z, &qr.cols, &qr.theta);
    let rss = dot(&residuals, &residuals);
    Ok(finish(names, z, qr, residuals, rss, segments, model))
}

/// The QR solution of `z = H theta + v` before any statistics.
pub(crate) struct QrSolution<'a> {
    /// Estimates.
    pub(crate) theta: Vec<f64>,
    /// The columns of `H` (borrowed where `H` stores them contiguously, else copies).
    pub(crate) cols: Vec<Cow<'a, [f64]>>,
    /// The column scale factors `D` (`H_s = H D^-1`).
    pub(crate) norms: Vec<f64>,
    /// `R^-1`, `R` the triangular factor of `H_s`.
    pub(crate) r_inv: Mat<f64>,
    /// Condition number of `H_s`.
    pub(crate) condition_number: f64,
}

/// Checks the shapes and sizes of a regression.
fn check_dimensions(
    h: MatRef<'_, f64>,
    z: &[f64],
    names: &[String],
    segments: &[usize],
    equation: &str,
) -> Result<(), IdentError> {
    let (n_rows, p) = (h.nrows(), h.ncols());
    if names.len() != p || z.len() != n_rows || segments.iter().sum::<usize>() != n_rows {
        return Err(IdentError::Numerical(format!(
            "least squares `{equation}`: {} names, {} outputs and segments summing to {} for a {n_rows} x {p} matrix",
            names.len(),
            z.len(),
            segments.iter().sum::<usize>()
        )));
    }
    if p == 0 {
        return Err(IdentError::Spec(format!(
            "equation `{equation}` has no regressors"
        )));
    }
    if n_rows <= p {
        return Err(IdentError::TooFewSamples {
            equation: equation.to_string(),
            samples: n_rows,
            regressors: names.to_vec(),
        });
    }
    if aero_model::fastmath::first_non_finite(z).is_some() {
        return Err(IdentError::Numerical(format!(
            "least squares `{equation}`: non-finite output value"
        )));
    }
    Ok(())
}

/// The columns of `h` as contiguous vectors and their scale factors: RMS `2^200` after
/// scaling (a uniform, exact factor away from unit norm: the same condition number). faer's
/// Householder norms keep a `x * sqrt(min_positive)` accumulator whose squares are
/// subnormal, and very slow, for entries below 1; the large scale keeps every intermediate
/// normal (down to the collinearity limit 1e-10). A zero column is an error naming it.
fn scaled_columns<'a>(
    h: MatRef<'a, f64>,
    names: &[String],
    equation: &str,
) -> Result<(Columns<'a>, Vec<f64>), IdentError> {
    let (n_rows, p) = (h.nrows(), h.ncols());
    let cols: Vec<Cow<'a, [f64]>> = (0..p).map(|j| column(h, j)).collect();
    let mut norms = vec![0.0; p];
    for (j, nj) in norms.iter_mut().enumerate() {
        // A NaN or an infinity makes the sum of squares NaN or infinite (its terms are never
        // negative), so only then is the column searched: one pass instead of two.
        let squares = dot(&cols[j], &cols[j]);
        if !squares.is_finite() {
            if aero_model::fastmath::first_non_finite(&cols[j]).is_some() {
                return Err(IdentError::Numerical(format!(
                    "least squares `{equation}`: non-finite value in regressor {}",
                    names[j]
                )));
            }
            // Finite values whose sum of squares overflows (values near 1e154 and above, or
            // somewhat smaller ones over very many rows): a unit or scale error, named as such
            // rather than as the collinearity the zero scaled column would report.
            let largest = cols[j].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            return Err(IdentError::Numerical(format!(
                "least squares `{equation}`: regressor {} has values up to {largest:e}, whose sum of squares overflows; rescale it (check its units)",
                names[j]
            )));
        }
        *nj = squares.sqrt();
        if *nj == 0.0 {
            return Err(IdentError::Collinear {
                equation: equation.to_string(),
                regressors: vec![names[j].clone()],
                condition_number: f64::INFINITY,
            });
        }
    }
    let root_n = (n_rows as f64).sqrt();
    for nj in norms.iter_mut() {
        *nj /= root_n * SCALE;
    }
    Ok((cols, norms))
}

/// The columns of a regression matrix, borrowed where it stores them contiguously.
type Columns<'a> = Vec<Cow<'a, [f64]>>;

/// The uniform scale of the columns and the output (see [`scaled_columns`]).
const SCALE: f64 = f64::from_bits((1023 + 200) << 52); // 2^200, exact

/// The scale factor of the output `z` (its RMS over [`SCALE`]).
fn output_scale(z: &[f64]) -> f64 {
    let root_n = (z.len() as f64).sqrt();
    let rms = dot(z, z).sqrt() / root_n;
    if rms > 0.0 {
        rms / SCALE
    } else {
        1.0 / SCALE
    }
}

/// QR (Householder, faer, in place) of the augmented `[H_s | z_s]`: its `R` holds `R`
/// (`p x p`) and `Q'z_s` (column `p`), so one factorisation gives `theta_s = R^-1 Q'z_s`
/// without forming `Q`. Returns the first `p` rows of the `(p+1) x (p+1)` upper triangle.
fn augmented_r<C: AsRef<[f64]>>(cols: &[C], norms: &[f64], z: &[f64], z_scale: f64) -> Mat<f64> {
    augmented_r_many(cols, norms, &[z], &[z_scale])
}

/// [`augmented_r`] of `[H_s | z_1,s | ... | z_k,s]`: the first `p` rows of the `(p+k) x (p+k)`
/// upper triangle (`R` and, in column `p + i`, `Q'z_i,s`). Above [`BLOCKED_QR_MIN_ROWS`] rows
/// by row blocks ([`augmented_r_in_blocks`]). The unblocked sweep computes
/// reflector `j` from column `j` alone and applies it to each column on its right alone, and
/// reflector `j` touches rows `j..` only; so `R` and the first `p` rows of every output's
/// column are bit for bit those of the factorisation of `[H_s | z_i,s]` by itself. (That needs
/// every column of `H_s` to get its reflector: faer skips the reflector of a column already
/// within rounding of the span of those before it, and the rows shift. Such an `H` is rank
/// deficient, and the condition check rejects it before any solution is formed.)
fn augmented_r_many<C: AsRef<[f64]>>(
    cols: &[C],
    norms: &[f64],
    zs: &[&[f64]],
    z_scales: &[f64],
) -> Mat<f64> {
    let (n_rows, p, k) = (zs[0].len(), cols.len(), zs.len());
    if n_rows > BLOCKED_QR_MIN_ROWS {
        return augmented_r_in_blocks(cols, norms, zs, z_scales);
    }
    // `[H_s | z_s]` made column by column from [`scaled_value`] (no zeroed matrix
    // overwritten).
    let mut hz = Mat::<f64>::from_fn(n_rows, p + k, |i, j| {
        scaled_value(cols, norms, zs, z_scales, i, j)
    });
    {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::qr::no_pivoting::factor;
        // Block size 1: faer's unblocked Householder sweep, one reflector applied to the
        // columns on its right at a time. A regression has a few columns and thousands of
        // rows; the blocked form (recommended block size p + 1 here) spent most of its work
        // forming and applying the block reflector through matrix products sized for wide
        // matrices: 25.2 M instructions for Table 1's 36 regressions against 12.6 M fewer
        // unblocked (issue 19). The sums run in another order, so the last bits of the
        // estimates move (within 1e-12 relative on Table 1).
        let bs = 1;
        let mut q_coeff = Mat::<f64>::zeros(bs, (p + k).min(n_rows));
        let mut buf = MemBuffer::new(factor::qr_in_place_scratch::<f64>(
            n_rows,
            p + k,
            bs,
            Par::Seq,
            Default::default(),
        ));
        factor::qr_in_place(
            hz.as_mut(),
            q_coeff.as_mut(),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        );
    }
    // The upper triangle of hz is R_aug (below it: the Householder vectors); its first p
    // rows are what the solutions read.
    Mat::<f64>::from_fn(p, p + k, |i, j| if j >= i { hz[(i, j)] } else { 0.0 })
}

/// Row `i` of column `j` of the scaled `[H_s | z_1,s | ...]`: `h_j / d_j` as
/// `h_j * (1 / d_j)` for a regressor, `z_i / s_i` for an output (the one formula both QR forms
/// build their matrices with: [`augmented_r_many`] value by value, [`augmented_r_in_blocks`]
/// through [`scaled_rows`]).
#[inline(always)]
fn scaled_value<C: AsRef<[f64]>>(
    cols: &[C],
    norms: &[f64],
    zs: &[&[f64]],
    z_scales: &[f64],
    i: usize,
    j: usize,
) -> f64 {
    let p = cols.len();
    if j < p {
        cols[j].as_ref()[i] * (1.0 / norms[j])
    } else {
        zs[j - p][i] / z_scales[j - p]
    }
}

/// Rows `rows` of column `j` of the scaled `[H_s | z_1,s | ...]` into `dst` ([`scaled_value`]
/// of each row).
fn scaled_rows<'d, C: AsRef<[f64]>>(
    cols: &[C],
    norms: &[f64],
    zs: &[&[f64]],
    z_scales: &[f64],
    j: usize,
    rows: std::ops::Range<usize>,
    dst: impl Iterator<Item = &'d mut f64>,
) {
    dst.zip(rows)
        .for_each(|(d, i)| *d = scaled_value(cols, norms, zs, z_scales, i, j));
}

/// Regressions with more rows than this are factorised in row blocks
/// ([`augmented_r_in_blocks`]); up to it (Table 1's 5000-sample records, ATTAS) in one sweep
/// as before, bit for bit.
const BLOCKED_QR_MIN_ROWS: usize = 1 << 16;

/// The rows of a block of [`augmented_r_in_blocks`] (a block of a few columns stays in cache).
const QR_BLOCK_ROWS: usize = 1024;

/// [`augmented_r_many`] by row blocks (TSQR, Demmel et al. 2012): the first `p` rows of the
/// triangle of the rows so far are stacked on the next block of rows of
/// `[H_s | z_1,s | ...]` and the stack factorised (faer's unblocked sweep, as the one-sweep
/// form); at the end they are those of the whole matrix, up to the signs of the rows, which
/// cancel in `R^-1 Q'z`. Neither the `n x (p + k)` copy of the scaled matrix nor a sweep over
/// it is needed: each block is built from the columns as it is reached.
///
/// Only the first `p` rows are carried: reflector `j < p` is formed from row `j` of the
/// carried triangle and the block's rows and touches only those, so the rows below `p` (the
/// outputs' residual parts) never enter the first `p`. That keeps the stack the same height
/// whatever the number of outputs, so each output's rows are bit for bit those of its own
/// factorisation, as in the one sweep. The sums run in another order than the one sweep:
/// results move by rounding only.
fn augmented_r_in_blocks<C: AsRef<[f64]>>(
    cols: &[C],
    norms: &[f64],
    zs: &[&[f64]],
    z_scales: &[f64],
) -> Mat<f64> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::qr::no_pivoting::factor;
    let (n_rows, p, k) = (zs[0].len(), cols.len(), zs.len());
    let q = p + k;
    let mut stack = Mat::<f64>::zeros(p + QR_BLOCK_ROWS, q);
    let mut r = Mat::<f64>::zeros(p, q);
    let mut q_coeff = Mat::<f64>::zeros(1, q);
    let mut buf = MemBuffer::new(factor::qr_in_place_scratch::<f64>(
        p + QR_BLOCK_ROWS,
        q,
        1,
        Par::Seq,
        Default::default(),
    ));
    // rows of the carried triangle on top of the stack (none before the first block)
    let mut top = 0;
    let mut t = 0;
    while t < n_rows {
        let rows = QR_BLOCK_ROWS.min(n_rows - t);
        let m = top + rows;
        for j in 0..q {
            let mut col = stack.col_mut(j);
            for i in 0..top {
                col[i] = r[(i, j)];
            }
            let below = col.subrows_mut(top, rows);
            scaled_rows(cols, norms, zs, z_scales, j, t..t + rows, below.iter_mut());
        }
        let size = m.min(q);
        factor::qr_in_place(
            stack.as_mut().subrows_mut(0, m),
            q_coeff.as_mut().subcols_mut(0, size),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        );
        let carried = size.min(p);
        for j in 0..q {
            for i in 0..p {
                r[(i, j)] = if i < carried && j >= i {
                    stack[(i, j)]
                } else {
                    0.0
                };
            }
        }
        top = carried;
        t += rows;
    }
    r
}

/// The condition number of `R` from its singular values; above [`COLLINEAR_CONDITION`] an
/// error naming the regressors of the near-null direction (the right singular vector of the
/// smallest singular value, entries within a factor 10 of its largest).
fn checked_condition(
    r: MatRef<'_, f64>,
    names: &[String],
    equation: &str,
) -> Result<f64, IdentError> {
    let p = r.ncols();
    let svd = r
        .svd()
        .map_err(|e| IdentError::Numerical(format!("SVD of R failed: {e:?}")))?;
    let s = svd.S().column_vector();
    let smax = s[0];
    let smin = s[p - 1];
    let cond = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    if cond.is_nan() || cond > COLLINEAR_CONDITION {
        let v = svd.V();
        let col = v.col(p - 1);
        let vmax = (0..p).map(|j| col[j].abs()).fold(0.0, f64::max);
        let involved: Vec<String> = (0..p)
            .filter(|&j| col[j].abs() >= 0.1 * vmax)
            .map(|j| names[j].clone())
            .collect();
        return Err(IdentError::Collinear {
            equation: equation.to_string(),
            regressors: involved,
            condition_number: cond,
        });
    }
    Ok(cond)
}

/// Checks, scales and solves `z = H theta + v` by QR; rank checked by the condition number.
pub(crate) fn qr_solve<'a>(
    h: MatRef<'a, f64>,
    z: &[f64],
    names: &[String],
    segments: &[usize],
    equation: &str,
) -> Result<QrSolution<'a>, IdentError> {
    check_dimensions(h, z, names, segments, equation)?;
    let p = h.ncols();
    let (cols, norms) = scaled_columns(h, names, equation)?;
    let z_scale = output_scale(z);
    let r_aug = augmented_r(&cols, &norms, z, z_scale);
    let r = r_aug.get(..p, ..p);
    let condition_number = checked_condition(r, names, equation)?;
    let r_inv = stats::upper_triangular_inverse(r);
    let theta = theta_of(&r_inv, &r_aug, p, z_scale, &norms);
    Ok(QrSolution {
        theta,
        cols,
        norms,
        r_inv,
        condition_number,
    })
}

/// `theta = D^-1 R^-1 (Q'z_s) s_z` from column `col` of the augmented triangle.
fn theta_of(
    r_inv: &Mat<f64>,
    r_aug: &Mat<f64>,
    col: usize,
    z_scale: f64,
    norms: &[f64],
) -> Vec<f64> {
    let p = r_inv.ncols();
    (0..p)
        .map(|j| (j..p).map(|k| r_inv[(j, k)] * r_aug[(k, col)]).sum::<f64>() * z_scale / norms[j])
        .collect()
}

/// [`least_squares_segments`] of several outputs `zs` on one regressor matrix `h` (the
/// equations `equations`, in order): one scaling, one factorisation of `[H_s | z_1,s | ...]`,
/// one condition check and one diagnostics pass, then each output's residuals and statistics.
/// Each solution is bit for bit the one [`least_squares_segments`] gives for its output alone
/// (see [`augmented_r_many`]), and so are the errors: a failure of the shared part (a zero or
/// collinear column) is the first equation's, returned as the outer error; an output's own
/// failure (its length, a non-finite value) is that equation's entry. Table 1's Z and M
/// equations share their five regressors (issue 19).
pub(crate) fn least_squares_shared(
    h: MatRef<'_, f64>,
    zs: &[&[f64]],
    names: &[&[String]],
    segments: &[usize],
    equations: &[&str],
) -> Result<Vec<Result<LsSolution, IdentError>>, IdentError> {
    assert!(
        !zs.is_empty() && zs.len() == equations.len() && zs.len() == names.len(),
        "one equation and one name list per output"
    );
    check_dimensions(h, zs[0], names[0], segments, equations[0])?;
    let p = h.ncols();
    let (cols, norms) = scaled_columns(h, names[0], equations[0])?;
    // Outputs that fail their own checks stay out of the factorisation.
    let checks: Vec<Result<(), IdentError>> = zs
        .iter()
        .zip(equations)
        .zip(names)
        .map(|((z, eq), names)| check_dimensions(h, z, names, segments, eq))
        .collect();
    let good: Vec<usize> = (0..zs.len()).filter(|&i| checks[i].is_ok()).collect();
    let good_z: Vec<&[f64]> = good.iter().map(|&i| zs[i]).collect();
    let z_scales: Vec<f64> = good_z.iter().map(|z| output_scale(z)).collect();
    let r_aug = augmented_r_many(&cols, &norms, &good_z, &z_scales);
    let r = r_aug.get(..p, ..p);
    let condition_number = checked_condition(r, names[0], equations[0])?;
    let r_inv = stats::upper_triangular_inverse(r);
    let (kept, correlation, vif) = column_diagnostics(&cols);
    let mut out: Vec<Result<LsSolution, IdentError>> = checks
        .into_iter()
        .map(|c| c.map(|()| LsSolution::placeholder()))
        .collect();
    for (g, &i) in good.iter().enumerate() {
        let z = zs[i];
        let theta = theta_of(&r_inv, &r_aug, p + g, z_scales[g], &norms);
        let residuals = residuals_of(z, &cols, &theta);
        let rss = dot(&residuals, &residuals);
        out[i] = Ok(finish_parts(
            names[i],
            z,
            Parts {
                theta,
                cols: &cols,
                norms: &norms,
                r_inv: &r_inv,
                condition_number,
                diagnostics: diagnostics_named(&kept, &correlation, &vif, names[i]),
            },
            residuals,
            rss,
            segments,
            ResidualModel::Colored,
        ));
    }
    Ok(out)
}

/// Residuals `z - H theta` (`cols` the columns of `H`).
pub(crate) fn residuals_of<C: AsRef<[f64]>>(z: &[f64], cols: &[C], theta: &[f64]) -> Vec<f64> {
    let mut residuals = z.to_vec();
    for (c, &tj) in cols.iter().zip(theta) {
        residuals
            .iter_mut()
            .zip(c.as_ref())
            .for_each(|(r, v)| *r -= v * tj);
    }
    residuals
}

/// The statistics tail shared by every regression method: fit statistics from `rss`,
/// covariances from `R^-1` ([`stats`]), standard errors with the negative-variance fallback,
/// and the regressor diagnostics of `qr.cols`.
pub(crate) fn finish(
    names: &[String],
    z: &[f64],
    qr: QrSolution<'_>,
    residuals: Vec<f64>,
    rss: f64,
    segments: &[usize],
    model: ResidualModel,
) -> LsSolution {
    let diagnostics = diagnostics_of_columns(&qr.cols, names);
    finish_parts(
        names,
        z,
        Parts {
            theta: qr.theta,
            cols: &qr.cols,
            norms: &qr.norms,
            r_inv: &qr.r_inv,
            condition_number: qr.condition_number,
            diagnostics,
        },
        residuals,
        rss,
        segments,
        model,
    )
}

/// What [`finish_parts`] needs of a QR solution (borrowed where outputs share it).
struct Parts<'a> {
    theta: Vec<f64>,
    cols: &'a [Cow<'a, [f64]>],
    norms: &'a [f64],
    r_inv: &'a Mat<f64>,
    condition_number: f64,
    diagnostics: Diagnostics,
}

/// [`finish`] with the diagnostics computed beforehand.
fn finish_parts(
    names: &[String],
    z: &[f64],
    qr: Parts<'_>,
    residuals: Vec<f64>,
    rss: f64,
    segments: &[usize],
    model: ResidualModel,
) -> LsSolution {
    let n_rows = z.len();
    let fit = stats::FitStatistics::new(z, rss, names.len());
    let (p_s, hth_inv) = stats::information_inverse(qr.r_inv, qr.norms);
    let cov = stats::scaled(&hth_inv, fit.residual_variance);
    let (cov_c, max_lag, lag_truncated) = match model {
        ResidualModel::Colored => {
            stats::colored_covariance(qr.cols, &residuals, segments, fit.dof, &p_s, Some(qr.norms))
        }
        ResidualModel::ColoredUnscaled => {
            stats::colored_covariance(qr.cols, &residuals, segments, fit.dof, &hth_inv, None)
        }
        ResidualModel::White => (cov.clone(), 0, false),
    };
    let se = match model {
        ResidualModel::White => {
            let ordinary = stats::standard_errors(cov.as_ref(), cov.as_ref(), names).ordinary;
            stats::StdErrors {
                colored: ordinary.clone(),
                ordinary,
                fallback: Vec::new(),
            }
        }
        _ => stats::standard_errors(cov.as_ref(), cov_c.as_ref(), names),
    };
    let diagnostics = qr.diagnostics;
    LsSolution {
        names: names.to_vec(),
        output: z.to_vec(),
        theta: qr.theta,
        std_error: se.ordinary,
        std_error_colored: se.colored,
        covariance: mat_to_rows(cov.as_ref()),
        covariance_colored: mat_to_rows(cov_c.as_ref()),
        hth_inv: mat_to_rows(hth_inv.as_ref()),
        residual_variance: fit.residual_variance,
        residual_rms: fit.residual_rms,
        residuals,
        r_squared: fit.r_squared,
        condition_number: qr.condition_number,
        samples: n_rows,
        max_lag,
        lag_truncated,
        colored_fallback: se.fallback,
        diagnostics,
    }
}

/// Residual autocovariance `R(0..=L)` within segments (divided by `dof`), the lag `L` chosen
/// as documented in the module, and whether the decay search hit the cap.
pub(crate) fn residual_autocovariance(
    v: &[f64],
    segments: &[usize],
    dof: f64,
) -> (Vec<f64>, usize, bool) {
    let longest = segments.iter().copied().max().unwrap_or(0);
    let cap = MAX_LAG.min(longest.saturating_sub(1));
    // Short lags directly (most residuals decorrelate within a few), all lags up to the cap
    // by FFT once a longer sum is needed.
    let products = std::cell::OnceCell::new();
    // the direct lags, LAG_GROUP at a time (one pass over the residuals per group)
    let mut direct: Vec<f64> = Vec::with_capacity(crate::lagsum::DIRECT_MAX_LAG);
    let mut lag_cov = |k: usize| -> f64 {
        if k < crate::lagsum::DIRECT_MAX_LAG {
            while direct.len() <= k {
                let k0 = direct.len();
                let k1 = (k0 + LAG_GROUP).min(crate::lagsum::DIRECT_MAX_LAG);
                direct.extend(crate::lagsum::direct_lag_products(v, segments, k0..k1));
            }
            direct[k] / dof
        } else {
            products.get_or_init(|| crate::lagsum::lagged_products(v, segments, cap))[k] / dof
        }
    };
    let r0 = lag_cov(0);
    let mut acov = vec![r0];
    if r0.is_nan() || r0 <= 0.0 || cap == 0 {
        return (acov, 0, false);
    }
    let n: usize = segments.iter().sum();
    let tau = (2.0 / (n as f64).sqrt()).max(0.05);
    // Find k_d: first lag from which |rho| stays below tau over the next max(5, k_d) lags.
    let mut k_d: Option<usize> = None;
    let mut candidate = 0usize; // 0: no candidate yet
    let mut k = 1;
    while k <= cap {
        let rk = lag_cov(k);
        acov.push(rk);
        let small = (rk / r0).abs() < tau;
        if small {
            if candidate == 0 {
                candidate = k;
            }
            if k - candidate >= 5.max(candidate) {
                k_d = Some(candidate);
                break;
            }
        } else {
            candidate = 0;
        }
        k += 1;
    }
    let (l, truncated) = match k_d {
        Some(kd) => ((2 * kd).min(cap), false),
        // Not decayed: the full sum up to the cap. That is Morelli's complete sum when the
        // cap is the segment length; only a cap at MAX_LAG truncates.
        None => (cap, cap < longest.saturating_sub(1)),
    };
    while acov.len() <= l {
        let kk = acov.len();
        acov.push(lag_cov(kk));
    }
    acov.truncate(l + 1);
    (acov, l, truncated)
}

/// The direct lags of the residual autocovariance are computed this many at a time.
const LAG_GROUP: usize = 8;

/// Dot product with four accumulators (vectorisable; deterministic order).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `dot(a - ma, b - mb)` without the centred copies: each term is `(a_i - ma) * (b_i - mb)`,
/// the same doubles in the same four-accumulator order as [`dot`] of the centred vectors, so
/// the same bits (and no column-sized allocation per regressor).
#[inline]
fn centred_dot(a: &[f64], ma: f64, b: &[f64], mb: f64) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += (x[0] - ma) * (y[0] - mb);
        acc[1] += (x[1] - ma) * (y[1] - mb);
        acc[2] += (x[2] - ma) * (y[2] - mb);
        acc[3] += (x[3] - ma) * (y[3] - mb);
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += (x - ma) * (y - mb);
    }
    s
}

/// Per column of `cols` (each `n` long): its sum in index order from `-0.0` (the bits of
/// `iter().sum::<f64>()`) and its largest magnitude (`fold(0.0, max(|v|))`), the chains of
/// up to [`MOMENT_LANES`] columns side by side in one pass over the rows.
fn column_moments(cols: &[&[f64]], n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut sums = Vec::with_capacity(cols.len());
    let mut scales = Vec::with_capacity(cols.len());
    for group in cols.chunks(MOMENT_LANES) {
        // a group of fewer columns repeats its first column in the empty lanes
        let c: [&[f64]; MOMENT_LANES] =
            std::array::from_fn(|l| &group[l.min(group.len() - 1)][..n]);
        let mut s = [-0.0f64; MOMENT_LANES];
        let mut m = [0.0f64; MOMENT_LANES];
        for i in 0..n {
            for l in 0..MOMENT_LANES {
                let v = c[l][i];
                s[l] += v;
                m[l] = m[l].max(v.abs());
            }
        }
        sums.extend_from_slice(&s[..group.len()]);
        scales.extend_from_slice(&m[..group.len()]);
    }
    (sums, scales)
}

/// Columns whose sums [`column_moments`] runs side by side (two AVX2 vectors of chains).
const MOMENT_LANES: usize = 8;

/// Pairs whose cross products [`centred_gram`] accumulates in one pass over the rows.
const GRAM_PAIRS: usize = 4;

/// Rows of every column that [`centred_gram`] centres at a time (a multiple of four; five
/// columns of them are 10 KB, in the first-level cache).
const GRAM_ROWS: usize = 256;

/// [`centred_dot`] of every pair `a <= b` of `cols` (each `n` long) with means `means`, at
/// `[a * q + b]` (`q` columns; the lower triangle is zero), [`GRAM_PAIRS`] pairs per pass
/// over the rows: every pair keeps its four accumulators of [`centred_dot`] and gets the same
/// terms in the same order, so the same bits. The rows come [`GRAM_ROWS`] at a time, each
/// column centred once per block (`h_i - m`, the double every pair's term would compute)
/// instead of once per pair it is in; the accumulators carry from block to block.
fn centred_gram(cols: &[&[f64]], means: &[f64], n: usize) -> Vec<f64> {
    let q = cols.len();
    let cols: Vec<&[f64]> = cols.iter().map(|c| &c[..n]).collect();
    let pairs: Vec<(usize, usize)> = (0..q).flat_map(|a| (a..q).map(move |b| (a, b))).collect();
    let body = 4 * (n / 4);
    let mut acc = vec![[0.0f64; 4]; pairs.len()];
    let mut centred = vec![0.0; q * GRAM_ROWS];
    let mut r0 = 0;
    while r0 < body {
        let rows = GRAM_ROWS.min(body - r0);
        for (a, col) in cols.iter().enumerate() {
            centred[a * GRAM_ROWS..a * GRAM_ROWS + rows]
                .iter_mut()
                .zip(&col[r0..r0 + rows])
                .for_each(|(c, v)| *c = v - means[a]);
        }
        let block_of = |a: usize| &centred[a * GRAM_ROWS..a * GRAM_ROWS + rows];
        for (group, sums) in pairs.chunks(GRAM_PAIRS).zip(acc.chunks_mut(GRAM_PAIRS)) {
            // a group of fewer pairs repeats its last pair in the empty slots (not kept)
            let last = group.len() - 1;
            let x: [&[f64]; GRAM_PAIRS] = std::array::from_fn(|k| block_of(group[k.min(last)].0));
            let y: [&[f64]; GRAM_PAIRS] = std::array::from_fn(|k| block_of(group[k.min(last)].1));
            let mut local: [[f64; 4]; GRAM_PAIRS] = std::array::from_fn(|k| sums[k.min(last)]);
            for i in 0..rows / 4 {
                for k in 0..GRAM_PAIRS {
                    let (u, v) = (&x[k][4 * i..4 * i + 4], &y[k][4 * i..4 * i + 4]);
                    for j in 0..4 {
                        local[k][j] += u[j] * v[j];
                    }
                }
            }
            sums.iter_mut().zip(local).for_each(|(s, l)| *s = l);
        }
        r0 += rows;
    }
    let mut gram = vec![0.0; q * q];
    for (&(a, b), acc) in pairs.iter().zip(&acc) {
        let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        for i in body..n {
            s += (cols[a][i] - means[a]) * (cols[b][i] - means[b]);
        }
        gram[a * q + b] = s;
    }
    gram
}

/// `sum_i sum_j h_i R(i-j) h_j'` within segments (see [`crate::lagsum::quadratic_forms`])
/// (`cols` are the columns of `H`).
pub(crate) fn colored_middle<C: AsRef<[f64]>>(
    cols: &[C],
    acov: &[f64],
    segments: &[usize],
) -> Mat<f64> {
    let p = cols.len();
    let forms = crate::lagsum::quadratic_forms(cols, acov, segments);
    // Symmetrise (rounding of the direct sums).
    Mat::<f64>::from_fn(p, p, |a, c| 0.5 * (forms[a * p + c] + forms[c * p + a]))
}

/// Column `j` of `h`: borrowed when it is contiguous (a `Mat`'s columns are), else a copy.
fn column(h: MatRef<'_, f64>, j: usize) -> Cow<'_, [f64]> {
    let c = h.col(j);
    match c.try_as_col_major() {
        Some(cm) => Cow::Borrowed(cm.as_slice()),
        None => Cow::Owned(c.iter().copied().collect()),
    }
}

fn diagnostics_of_columns<C: AsRef<[f64]>>(cols: &[C], names: &[String]) -> Diagnostics {
    let (idx, corr, vif) = column_diagnostics(cols);
    diagnostics_named(&idx, &corr, &vif, names)
}

/// [`Diagnostics`] from [`column_diagnostics`] with the regressors' names.
fn diagnostics_named(idx: &[usize], corr: &Mat<f64>, vif: &[f64], names: &[String]) -> Diagnostics {
    let max_vif = vif.iter().copied().fold(1.0, f64::max);
    Diagnostics {
        regressors: idx.iter().map(|&j| names[j].clone()).collect(),
        correlation: mat_to_rows(corr.as_ref()),
        vif: vif.to_vec(),
        max_vif,
    }
}

/// The indices of the non-constant columns, their correlation matrix and their VIFs.
///
/// Per column: the mean (the sum in index order, as `iter().sum()`), the largest magnitude,
/// and the centred cross products of every pair ([`centred_dot`]'s order). Columns of one
/// length go through [`column_moments`] and [`centred_gram`], which run the columns' chains
/// side by side in one pass each instead of a pass per column and per pair (a sum in index
/// order is a chain of dependent additions, and the pairs re-read their columns from memory;
/// issue 19); every value has the bits of the pass it replaces.
fn column_diagnostics<C: AsRef<[f64]>>(cols: &[C]) -> (Vec<usize>, Mat<f64>, Vec<f64>) {
    let cols: Vec<&[f64]> = cols.iter().map(|c| c.as_ref()).collect();
    let n = cols.first().map_or(0, |c| c.len());
    let same_length = cols.iter().all(|c| c.len() == n);
    let (sums, scales) = if same_length {
        column_moments(&cols, n)
    } else {
        cols.iter()
            .map(|c| {
                (
                    c.iter().sum::<f64>(),
                    c.iter().fold(0.0f64, |a, v| a.max(v.abs())),
                )
            })
            .unzip()
    };
    let means: Vec<f64> = cols
        .iter()
        .zip(&sums)
        .map(|(c, s)| s / c.len() as f64)
        .collect();
    let q_all = cols.len();
    // centred cross products of every pair (a <= b), row-major upper triangle
    let gram: Vec<f64> = if same_length {
        centred_gram(&cols, &means, n)
    } else {
        let mut g = vec![0.0; q_all * q_all];
        for a in 0..q_all {
            for b in a..q_all {
                g[a * q_all + b] = centred_dot(cols[a], means[a], cols[b], means[b]);
            }
        }
        g
    };
    let mut idx = Vec::new();
    let mut sds = Vec::new();
    for j in 0..q_all {
        let n = cols[j].len();
        let sd = gram[j * q_all + j].sqrt();
        let scale = scales[j];
        if sd > 1e-12 * scale * (n as f64).sqrt() && sd > 0.0 {
            idx.push(j);
            sds.push(sd);
        }
    }
    let q = idx.len();
    let mut corr = Mat::<f64>::zeros(q, q);
    for a in 0..q {
        for b in a..q {
            let r = gram[idx[a] * q_all + idx[b]] / (sds[a] * sds[b]);
            corr[(a, b)] = r;
            corr[(b, a)] = r;
        }
    }
    let vif: Vec<f64> = if q == 0 {
        Vec::new()
    } else if q == 1 {
        vec![1.0]
    } else {
        small_inverse_diagonal(&corr)
    };
    (idx, corr, vif)
}

/// Diagonal of the inverse of a small symmetric positive-definite matrix (Gauss-Jordan with
/// partial pivoting; `q` is the number of regressors, at most a few).
fn small_inverse_diagonal(m: &Mat<f64>) -> Vec<f64> {
    let q = m.nrows();
    let mut a: Vec<Vec<f64>> = (0..q)
        .map(|i| {
            let mut row: Vec<f64> = (0..q).map(|j| m[(i, j)]).collect();
            row.extend((0..q).map(|j| if i == j { 1.0 } else { 0.0 }));
            row
        })
        .collect();
    for col in 0..q {
        let piv = (col..q)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        let d = a[col][col];
        if d == 0.0 {
            return vec![f64::INFINITY; q];
        }
        for v in a[col].iter_mut() {
            *v /= d;
        }
        let pivot_row = a[col].clone();
        for (i, row) in a.iter_mut().enumerate() {
            if i != col {
                let f = row[col];
                if f != 0.0 {
                    row.iter_mut()
                        .zip(&pivot_row)
                        .for_each(|(x, p)| *x -= f * p);
                }
            }
        }
    }
    (0..q).map(|j| a[j][q + j]).collect()
}

#[cfg(test)]
mod tests {
    use super::{centred_dot, column_diagnostics, dot, least_squares};
    use faer::Mat;

    /// The diagnostics as they were computed before issue 19's one-pass form: a pass per
    /// column for its mean, scale and spread, and a pass per pair.
    fn column_diagnostics_by_pairs(cols: &[Vec<f64>]) -> (Vec<usize>, Mat<f64>, Vec<f64>) {
        let mut idx = Vec::new();
        let mut kept: Vec<(&[f64], f64)> = Vec::new();
        let mut sds = Vec::new();
        for (j, col) in cols.iter().enumerate() {
            let n = col.len();
            let mean = col.iter().sum::<f64>() / n as f64;
            let sd = centred_dot(col, mean, col, mean).sqrt();
            let scale = col.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if sd > 1e-12 * scale * (n as f64).sqrt() && sd > 0.0 {
                idx.push(j);
                kept.push((col, mean));
                sds.push(sd);
            }
        }
        let q = idx.len();
        let corr = Mat::<f64>::from_fn(q, q, |a, b| {
            let (a, b) = (a.min(b), a.max(b));
            let ((ca, ma), (cb, mb)) = (kept[a], kept[b]);
            centred_dot(ca, ma, cb, mb) / (sds[a] * sds[b])
        });
        let vif = match q {
            0 => Vec::new(),
            1 => vec![1.0],
            _ => super::small_inverse_diagonal(&corr),
        };
        (idx, corr, vif)
    }

    #[test]
    fn the_one_pass_diagnostics_have_the_bits_of_a_pass_per_column_and_pair() {
        let bits = |(idx, corr, vif): (Vec<usize>, Mat<f64>, Vec<f64>)| {
            let q = corr.nrows();
            let c: Vec<u64> = (0..q * q).map(|k| corr[(k / q, k % q)].to_bits()).collect();
            (idx, c, vif.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        };
        for n in [
            0usize, 1, 2, 3, 4, 5, 7, 8, 9, 17, 255, 256, 257, 1000, 1003, 2051,
        ] {
            for q in 0..=9 {
                let mut cols: Vec<Vec<f64>> =
                    (0..q).map(|j| series(n, 0.3 + 0.41 * j as f64)).collect();
                // a constant column, one of negative zeros, one with a NaN: dropped or NaN
                if q > 2 {
                    cols[1] = vec![2.5; n];
                }
                if q > 4 {
                    cols[3] = vec![-0.0; n];
                }
                if q > 6 && n > 2 {
                    cols[5][n / 2] = f64::NAN;
                }
                // two nearly collinear columns
                if q > 7 {
                    cols[7] = cols[0].iter().map(|v| 2.0 * v + 1e-9).collect();
                }
                assert_eq!(
                    bits(column_diagnostics(&cols)),
                    bits(column_diagnostics_by_pairs(&cols)),
                    "n = {n}, q = {q}"
                );
            }
        }
        // columns of different lengths (the pairwise path)
        let cols = vec![series(9, 1.0), series(7, 2.0), series(8, 3.0)];
        assert_eq!(
            bits(column_diagnostics(&cols)),
            bits(column_diagnostics_by_pairs(&cols))
        );
    }

    /// A deterministic, irregular series (no generator needed for a bit comparison).
    fn series(n: usize, k: f64) -> Vec<f64> {
        (0..n)
            .map(|i| (0.37 * k * i as f64 + k).sin() * 3.0 + 1.25 * k)
            .collect()
    }

    #[test]
    fn the_centred_dot_has_the_bits_of_dot_of_centred_copies_at_every_length() {
        for n in 0..=19 {
            let (a, b) = (series(n, 1.3), series(n, 0.7));
            let (ma, mb) = (1.6, -0.85);
            let ca: Vec<f64> = a.iter().map(|x| x - ma).collect();
            let cb: Vec<f64> = b.iter().map(|y| y - mb).collect();
            assert_eq!(
                centred_dot(&a, ma, &b, mb).to_bits(),
                dot(&ca, &cb).to_bits(),
                "length {n}"
            );
        }
    }

    #[test]
    fn the_centred_dot_stops_at_the_shorter_vector() {
        let (a, b) = (series(11, 1.3), series(7, 0.7));
        let ca: Vec<f64> = a[..7].iter().map(|x| x - 0.5).collect();
        let cb: Vec<f64> = b.iter().map(|y| y + 0.25).collect();
        assert_eq!(
            centred_dot(&a, 0.5, &b, -0.25).to_bits(),
            dot(&ca, &cb).to_bits()
        );
    }

    #[test]
    fn a_nan_or_infinite_regressor_value_is_named_and_so_are_values_whose_squares_overflow() {
        let n = 50;
        let names = vec!["a".to_string(), "b".to_string()];
        let z: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
            .into_iter()
            .enumerate()
        {
            let h = Mat::<f64>::from_fn(n, 2, |i, j| {
                if j == 1 && i == 7 + k {
                    bad
                } else {
                    ((i * (j + 2)) as f64 * 0.17).cos()
                }
            });
            let err = least_squares(h.as_ref(), &z, &names)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("non-finite value in regressor b"),
                "{bad}: {err}"
            );
        }
        // squares that overflow a finite column are not a non-finite value, and are named
        let h = Mat::<f64>::from_fn(n, 2, |i, j| {
            ((i * (j + 2)) as f64 * 0.17).cos() * if j == 1 { 1e200 } else { 1.0 }
        });
        let err = least_squares(h.as_ref(), &z, &names)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("regressor b has values up to") && err.contains("overflow"),
            "{err}"
        );
        // large values whose squares still fit are solved as any others
        let h = Mat::<f64>::from_fn(n, 2, |i, j| {
            ((i * (j + 2)) as f64 * 0.17).cos() * if j == 1 { 1e150 } else { 1.0 }
        });
        assert!(least_squares(h.as_ref(), &z, &names).is_ok());
    }
}
