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
use serde::Serialize;

/// Largest residual-autocorrelation lag in the coloured-residual correction.
pub const MAX_LAG: usize = 1000;

/// Condition number (column-scaled) above which regressors are reported as collinear (error).
pub const COLLINEAR_CONDITION: f64 = 1e10;
/// Condition number (column-scaled) above which a warning is given.
pub const WARN_CONDITION: f64 = 100.0;
/// Variance-inflation factor above which a warning is given.
pub const WARN_VIF: f64 = 10.0;

/// The solution of one linear regression `z = H theta + v`.
#[derive(Debug, Clone, PartialEq, Serialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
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
pub fn least_squares(
    h: MatRef<'_, f64>,
    z: &[f64],
    names: &[String],
) -> Result<LsSolution, IdentError> {
    least_squares_segments(h, z, names, &[h.nrows()], "regression")
}

fn mat_to_rows(m: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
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
    if z.iter().any(|v| !v.is_finite()) {
        return Err(IdentError::Numerical(format!(
            "least squares `{equation}`: non-finite output value"
        )));
    }
    // Columns as contiguous vectors (one copy), then scaling to unit norm.
    let cols: Vec<Vec<f64>> = (0..p).map(|j| column(h, j)).collect();
    let mut norms = vec![0.0; p];
    for (j, nj) in norms.iter_mut().enumerate() {
        if cols[j].iter().any(|v| !v.is_finite()) {
            return Err(IdentError::Numerical(format!(
                "least squares `{equation}`: non-finite value in regressor {}",
                names[j]
            )));
        }
        *nj = dot(&cols[j], &cols[j]).sqrt();
        if *nj == 0.0 {
            return Err(IdentError::Collinear {
                equation: equation.to_string(),
                regressors: vec![names[j].clone()],
                condition_number: f64::INFINITY,
            });
        }
    }
    // Scale every column to RMS 2^200 (a uniform, exact factor away from unit norm: the same
    // condition number). faer's Householder norms keep a `x * sqrt(min_positive)`
    // accumulator whose squares are subnormal, and very slow, for entries below 1; the large
    // scale keeps every intermediate normal (down to the collinearity limit 1e-10).
    let big = 2f64.powi(200);
    let root_n = (n_rows as f64).sqrt();
    for nj in norms.iter_mut() {
        *nj /= root_n * big;
    }
    let z_scale = {
        let rms = dot(z, z).sqrt() / root_n;
        if rms > 0.0 {
            rms / big
        } else {
            1.0 / big
        }
    };
    // QR (Householder, faer, in place) of the augmented [H_s | z]: its R holds R (p x p) and
    // Q'z (column p), so one factorisation gives theta_s = R^-1 Q'z without forming Q.
    let mut hz = Mat::<f64>::zeros(n_rows, p + 1);
    for (j, c) in cols.iter().enumerate() {
        let inv = 1.0 / norms[j];
        hz.col_mut(j)
            .iter_mut()
            .zip(c)
            .for_each(|(d, v)| *d = *v * inv);
    }
    hz.col_mut(p)
        .iter_mut()
        .zip(z)
        .for_each(|(d, v)| *d = *v / z_scale);
    {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::qr::no_pivoting::factor;
        let bs = factor::recommended_block_size::<f64>(n_rows, p + 1)
            .min(p + 1)
            .max(1);
        let mut q_coeff = Mat::<f64>::zeros(bs, p + 1);
        let mut buf = MemBuffer::new(factor::qr_in_place_scratch::<f64>(
            n_rows,
            p + 1,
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
    // The upper triangle of hz is R_aug (below it: the Householder vectors).
    let r_aug = Mat::<f64>::from_fn(p + 1, p + 1, |i, j| if j >= i { hz[(i, j)] } else { 0.0 });
    drop(hz);
    let r = r_aug.get(..p, ..p);
    // Condition number from the singular values of the small p x p factor R.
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
    let mut r_inv = Mat::<f64>::zeros(p, p);
    faer::linalg::triangular_inverse::invert_upper_triangular(r_inv.as_mut(), r, Par::Seq);
    let theta: Vec<f64> = (0..p)
        .map(|j| (j..p).map(|k| r_inv[(j, k)] * r_aug[(k, p)]).sum::<f64>() * z_scale / norms[j])
        .collect();
    // Residuals.
    let mut residuals = z.to_vec();
    for (c, &tj) in cols.iter().zip(&theta) {
        residuals.iter_mut().zip(c).for_each(|(r, v)| *r -= v * tj);
    }
    let rss: f64 = dot(&residuals, &residuals);
    let dof = (n_rows - p) as f64;
    let s2 = rss / dof;
    let zmean = z.iter().sum::<f64>() / n_rows as f64;
    let sst: f64 = z.iter().map(|v| (v - zmean) * (v - zmean)).sum();
    let r_squared = if sst > 0.0 { 1.0 - rss / sst } else { f64::NAN };
    // (Hs'Hs)^-1 = R^-1 R^-T.
    let p_s = &r_inv * r_inv.transpose();
    // Coloured-residual middle matrix in scaled coordinates.
    let (acov, max_lag, lag_truncated) = residual_autocovariance(&residuals, segments, dof);
    let mut mid = colored_middle(&cols, &acov, segments);
    for a in 0..p {
        for c in 0..p {
            mid[(a, c)] /= norms[a] * norms[c];
        }
    }
    let cov_cs = &p_s * &mid * &p_s;
    let hth_inv = Mat::<f64>::from_fn(p, p, |i, j| p_s[(i, j)] / (norms[i] * norms[j]));
    let cov = Mat::<f64>::from_fn(p, p, |i, j| s2 * hth_inv[(i, j)]);
    let cov_c = Mat::<f64>::from_fn(p, p, |i, j| cov_cs[(i, j)] / (norms[i] * norms[j]));
    let std_error: Vec<f64> = (0..p).map(|j| cov[(j, j)].max(0.0).sqrt()).collect();
    let mut colored_fallback = Vec::new();
    let std_error_colored: Vec<f64> = (0..p)
        .map(|j| {
            let v = cov_c[(j, j)];
            if v >= 0.0 {
                v.sqrt()
            } else {
                colored_fallback.push(names[j].clone());
                std_error[j]
            }
        })
        .collect();
    let diagnostics = diagnostics_of_columns(&cols, names);
    Ok(LsSolution {
        names: names.to_vec(),
        theta,
        std_error,
        std_error_colored,
        covariance: mat_to_rows(cov.as_ref()),
        covariance_colored: mat_to_rows(cov_c.as_ref()),
        hth_inv: mat_to_rows(hth_inv.as_ref()),
        residual_variance: s2,
        residual_rms: (rss / n_rows as f64).sqrt(),
        residuals,
        r_squared,
        condition_number: cond,
        samples: n_rows,
        max_lag,
        lag_truncated,
        colored_fallback,
        diagnostics,
    })
}

/// Residual autocovariance `R(0..=L)` within segments (divided by `dof`), the lag `L` chosen
/// as documented in the module, and whether the decay search hit the cap.
pub fn residual_autocovariance(v: &[f64], segments: &[usize], dof: f64) -> (Vec<f64>, usize, bool) {
    let longest = segments.iter().copied().max().unwrap_or(0);
    let cap = MAX_LAG.min(longest.saturating_sub(1));
    // Short lags directly (most residuals decorrelate within a few), all lags up to the cap
    // by FFT once a longer sum is needed.
    let products = std::cell::OnceCell::new();
    let lag_cov = |k: usize| -> f64 {
        if k < crate::lagsum::DIRECT_MAX_LAG {
            let mut s = 0.0;
            let mut start = 0;
            for &len in segments {
                let seg = &v[start..start + len];
                if len > k {
                    s += dot(&seg[..len - k], &seg[k..]);
                }
                start += len;
            }
            s / dof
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

/// `sum_i sum_j h_i R(i-j) h_j'` within segments (see [`crate::lagsum::quadratic_forms`])
/// (`cols` are the columns of `H`).
pub(crate) fn colored_middle(cols: &[Vec<f64>], acov: &[f64], segments: &[usize]) -> Mat<f64> {
    let p = cols.len();
    let forms = crate::lagsum::quadratic_forms(cols, acov, segments);
    // Symmetrise (rounding of the direct sums).
    Mat::<f64>::from_fn(p, p, |a, c| 0.5 * (forms[a * p + c] + forms[c * p + a]))
}

/// Column `j` of `h` as a vector (a slice copy when the column is contiguous).
fn column(h: MatRef<'_, f64>, j: usize) -> Vec<f64> {
    let c = h.col(j);
    match c.try_as_col_major() {
        Some(cm) => cm.as_slice().to_vec(),
        None => c.iter().copied().collect(),
    }
}

/// Correlation matrix and VIFs of the non-constant columns of `h`.
pub fn regressor_diagnostics(h: MatRef<'_, f64>, names: &[String]) -> Diagnostics {
    let cols: Vec<Vec<f64>> = (0..h.ncols()).map(|j| column(h, j)).collect();
    diagnostics_of_columns(&cols, names)
}

fn diagnostics_of_columns(cols: &[Vec<f64>], names: &[String]) -> Diagnostics {
    let mut idx = Vec::new();
    let mut centred: Vec<Vec<f64>> = Vec::new();
    let mut sds = Vec::new();
    for (j, col) in cols.iter().enumerate() {
        let n = col.len();
        let mean = col.iter().sum::<f64>() / n as f64;
        let c: Vec<f64> = col.iter().map(|v| v - mean).collect();
        let sd = dot(&c, &c).sqrt();
        let scale = col.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if sd > 1e-12 * scale * (n as f64).sqrt() && sd > 0.0 {
            idx.push(j);
            centred.push(c);
            sds.push(sd);
        }
    }
    let q = idx.len();
    let mut corr = Mat::<f64>::zeros(q, q);
    for a in 0..q {
        for b in a..q {
            let r = dot(&centred[a], &centred[b]) / (sds[a] * sds[b]);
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
    let max_vif = vif.iter().copied().fold(1.0, f64::max);
    Diagnostics {
        regressors: idx.iter().map(|&j| names[j].clone()).collect(),
        correlation: mat_to_rows(corr.as_ref()),
        vif,
        max_vif,
    }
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
