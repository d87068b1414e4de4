//! The statistics tail every estimator shares: parameter covariance from the triangular QR
//! factor, ordinary and coloured-residual standard errors with the negative-variance
//! fallback, and the fit statistics.
//!
//! * Covariance from `R^-1`: with `H_s = H D^-1` the column-scaled regressors (`D` the column
//!   norms) and `H_s = Q R`, `(H'H)^-1 = D^-1 R^-1 R^-T D^-1`; no normal equations are formed
//!   ([`information_inverse`]).
//! * Ordinary covariance `s^2 (H'H)^-1`, `s^2 = v'v / (N - p)`; coloured-residual covariance
//!   (Morelli 1999, SIDPAC `r_colores`; Morelli & Klein, *Aircraft System Identification*,
//!   sec. 5.2) `(H'H)^-1 [sum_i sum_j h_i R(i-j) h_j'] (H'H)^-1` ([`colored_covariance`],
//!   [`sandwich`]).
//! * The truncated lag sum is not guaranteed positive semi-definite: a parameter whose
//!   coloured variance comes out negative reports its ordinary standard error and is named in
//!   the fallback list ([`standard_errors`]), whichever method produced the covariance.
//! * Fit statistics ([`FitStatistics`]): `s^2`, the RMS residual `sqrt(v'v / N)` and
//!   `R^2 = 1 - v'v / sum (z - mean z)^2` (NaN for a constant output).

use faer::{Mat, MatRef, Par};

/// Residual variance, RMS residual and R^2 of one regression.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FitStatistics {
    /// `s^2 = v'v / (N - p)`.
    pub(crate) residual_variance: f64,
    /// `sqrt(v'v / N)`.
    pub(crate) residual_rms: f64,
    /// `1 - v'v / sum (z - mean z)^2`, NaN when `z` is constant.
    pub(crate) r_squared: f64,
    /// `N - p`.
    pub(crate) dof: f64,
}

impl FitStatistics {
    /// The statistics of output `z` fitted with `p` parameters leaving residual sum of squares
    /// `rss`.
    pub(crate) fn new(z: &[f64], rss: f64, p: usize) -> Self {
        let n_rows = z.len();
        let dof = (n_rows - p) as f64;
        let s2 = rss / dof;
        let zmean = z.iter().sum::<f64>() / n_rows as f64;
        let sst: f64 = z.iter().map(|v| (v - zmean) * (v - zmean)).sum();
        let r_squared = if sst > 0.0 { 1.0 - rss / sst } else { f64::NAN };
        FitStatistics {
            residual_variance: s2,
            residual_rms: (rss / n_rows as f64).sqrt(),
            r_squared,
            dof,
        }
    }
}

/// `v'v` summed in order (one accumulator).
pub(crate) fn sum_of_squares(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

/// `R^-1` of the upper-triangular `r`.
pub(crate) fn upper_triangular_inverse(r: MatRef<'_, f64>) -> Mat<f64> {
    let p = r.ncols();
    let mut r_inv = Mat::<f64>::zeros(p, p);
    faer::linalg::triangular_inverse::invert_upper_triangular(r_inv.as_mut(), r, Par::Seq);
    r_inv
}

/// `(H_s'H_s)^-1 = R^-1 R^-T` (column-scaled coordinates) from `r_inv = R^-1`, and the same
/// unscaled by the column scale factors, `(H'H)^-1 = D^-1 R^-1 R^-T D^-1`.
pub(crate) fn information_inverse(r_inv: &Mat<f64>, norms: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let p = r_inv.ncols();
    let p_s = r_inv * r_inv.transpose();
    let unscaled = Mat::<f64>::from_fn(p, p, |i, j| p_s[(i, j)] / (norms[i] * norms[j]));
    (p_s, unscaled)
}

/// Morelli's coloured-residual covariance `P [sum_i sum_j h_i R(i-j) h_j'] P` with the lag
/// rule of [`super::residual_autocovariance`] (`cols` the columns `h` of the regression,
/// lags within `segments`). With `norms`, `P` is the column-scaled `(H_s'H_s)^-1` and the
/// middle is scaled to match before the product is unscaled; without, `P` is `(H'H)^-1`.
/// Returns the covariance, the lag `L` and whether the lag sum was cut at [`super::MAX_LAG`].
pub(crate) fn colored_covariance<C: AsRef<[f64]>>(
    cols: &[C],
    residuals: &[f64],
    segments: &[usize],
    dof: f64,
    p_mat: &Mat<f64>,
    norms: Option<&[f64]>,
) -> (Mat<f64>, usize, bool) {
    let (acov, max_lag, lag_truncated) = super::residual_autocovariance(residuals, segments, dof);
    let mut mid = super::colored_middle(cols, &acov, segments);
    let cov = match norms {
        Some(norms) => {
            let p = cols.len();
            for a in 0..p {
                for c in 0..p {
                    mid[(a, c)] /= norms[a] * norms[c];
                }
            }
            let cov_cs = sandwich(p_mat, &mid);
            Mat::<f64>::from_fn(p, p, |i, j| cov_cs[(i, j)] / (norms[i] * norms[j]))
        }
        None => sandwich(p_mat, &mid),
    };
    (cov, max_lag, lag_truncated)
}

/// `P M P`, the coloured-residual covariance from the inverse information `P` and the middle
/// matrix `M`.
pub(crate) fn sandwich(p: &Mat<f64>, mid: &Mat<f64>) -> Mat<f64> {
    p * mid * p
}

/// `s^2 P`, the ordinary covariance.
pub(crate) fn scaled(p: &Mat<f64>, s2: f64) -> Mat<f64> {
    Mat::<f64>::from_fn(p.nrows(), p.ncols(), |i, j| s2 * p[(i, j)])
}

/// Standard errors of one parameter vector.
#[derive(Debug, Clone)]
pub(crate) struct StdErrors {
    /// `sqrt(diag(Cov))` (a negative rounding of a variance reads 0).
    pub(crate) ordinary: Vec<f64>,
    /// `sqrt(diag(Cov_colored))`, the ordinary one where that variance is negative.
    pub(crate) colored: Vec<f64>,
    /// Names of the parameters whose coloured variance was negative.
    pub(crate) fallback: Vec<String>,
}

/// Ordinary and coloured-residual standard errors from the two covariances (the leading
/// `names.len()` parameters), with the negative-variance fallback.
pub(crate) fn standard_errors(
    cov: MatRef<'_, f64>,
    cov_colored: MatRef<'_, f64>,
    names: &[String],
) -> StdErrors {
    let p = names.len();
    let ordinary: Vec<f64> = (0..p).map(|j| cov[(j, j)].max(0.0).sqrt()).collect();
    let mut fallback = Vec::new();
    let colored: Vec<f64> = (0..p)
        .map(|j| {
            let v = cov_colored[(j, j)];
            if v >= 0.0 {
                v.sqrt()
            } else {
                fallback.push(names[j].clone());
                ordinary[j]
            }
        })
        .collect();
    StdErrors {
        ordinary,
        colored,
        fallback,
    }
}

/// A matrix as rows.
pub(crate) fn mat_to_rows(m: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}
