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
use faer::linalg::solvers::{DenseSolveCore, SolveLstsq};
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
    // Column scaling to unit norm.
    let mut norms = vec![0.0; p];
    for (j, nj) in norms.iter_mut().enumerate() {
        let col = h.col(j);
        let mut s = 0.0;
        for i in 0..n_rows {
            let v = col[i];
            if !v.is_finite() {
                return Err(IdentError::Numerical(format!(
                    "least squares `{equation}`: non-finite value in regressor {}",
                    names[j]
                )));
            }
            s += v * v;
        }
        *nj = s.sqrt();
        if *nj == 0.0 {
            return Err(IdentError::Collinear {
                equation: equation.to_string(),
                regressors: vec![names[j].clone()],
                condition_number: f64::INFINITY,
            });
        }
    }
    let hs = Mat::<f64>::from_fn(n_rows, p, |i, j| h[(i, j)] / norms[j]);
    let qr = hs.qr();
    let r = qr.thin_R();
    // Condition number from the singular values of the small p x p factor R.
    let r_owned = r.to_owned();
    let svd = r_owned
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
    if !(cond <= COLLINEAR_CONDITION) {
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
    let zc = Mat::<f64>::from_fn(n_rows, 1, |i, _| z[i]);
    let theta_s = qr.solve_lstsq(&zc);
    let theta: Vec<f64> = (0..p).map(|j| theta_s[(j, 0)] / norms[j]).collect();
    // Residuals.
    let mut residuals = z.to_vec();
    for (j, &tj) in theta.iter().enumerate() {
        let col = h.col(j);
        for (i, ri) in residuals.iter_mut().enumerate() {
            *ri -= col[i] * tj;
        }
    }
    let rss: f64 = residuals.iter().map(|v| v * v).sum();
    let dof = (n_rows - p) as f64;
    let s2 = rss / dof;
    let zmean = z.iter().sum::<f64>() / n_rows as f64;
    let sst: f64 = z.iter().map(|v| (v - zmean) * (v - zmean)).sum();
    let r_squared = if sst > 0.0 { 1.0 - rss / sst } else { f64::NAN };
    // (Hs'Hs)^-1 = R^-1 R^-T.
    let mut r_inv = Mat::<f64>::zeros(p, p);
    faer::linalg::triangular_inverse::invert_upper_triangular(r_inv.as_mut(), r, Par::Seq);
    let p_s = &r_inv * r_inv.transpose();
    // Coloured-residual middle matrix in scaled coordinates.
    let (acov, max_lag, lag_truncated) = residual_autocovariance(&residuals, segments, dof);
    let mid = colored_middle(hs.as_ref(), &acov, segments);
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
    let diagnostics = regressor_diagnostics(h, names)?;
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
    let lag_cov = |k: usize| -> f64 {
        let mut s = 0.0;
        let mut start = 0;
        for &len in segments {
            let seg = &v[start..start + len];
            if len > k {
                for t in 0..len - k {
                    s += seg[t] * seg[t + k];
                }
            }
            start += len;
        }
        s / dof
    };
    let r0 = lag_cov(0);
    let mut acov = vec![r0];
    if !(r0 > 0.0) || cap == 0 {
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

/// `sum_i sum_j h_i R(i-j) h_j'` within segments, as `H' G` with `G = H` filtered by `R`.
fn colored_middle(hs: MatRef<'_, f64>, acov: &[f64], segments: &[usize]) -> Mat<f64> {
    let p = hs.ncols();
    let l = acov.len() - 1;
    let mut mid = Mat::<f64>::zeros(p, p);
    let mut g = vec![0.0; hs.nrows()];
    for c in 0..p {
        let col = hs.col(c);
        let mut start = 0;
        for &len in segments {
            for t in 0..len {
                let i = start + t;
                let mut s = acov[0] * col[i];
                let kmax = l.min(len - 1);
                for (k, &rk) in acov.iter().enumerate().take(kmax + 1).skip(1) {
                    if t >= k {
                        s += rk * col[i - k];
                    }
                    if t + k < len {
                        s += rk * col[i + k];
                    }
                }
                g[i] = s;
            }
            start += len;
        }
        for a in 0..p {
            let ca = hs.col(a);
            let mut s = 0.0;
            for (i, gi) in g.iter().enumerate() {
                s += ca[i] * gi;
            }
            mid[(a, c)] = s;
        }
    }
    // Symmetrise (rounding).
    for a in 0..p {
        for c in a + 1..p {
            let m = 0.5 * (mid[(a, c)] + mid[(c, a)]);
            mid[(a, c)] = m;
            mid[(c, a)] = m;
        }
    }
    mid
}

/// Correlation matrix and VIFs of the non-constant columns of `h`.
pub fn regressor_diagnostics(
    h: MatRef<'_, f64>,
    names: &[String],
) -> Result<Diagnostics, IdentError> {
    let n = h.nrows();
    let mut idx = Vec::new();
    let mut means = Vec::new();
    let mut sds = Vec::new();
    for j in 0..h.ncols() {
        let col = h.col(j);
        let mean = (0..n).map(|i| col[i]).sum::<f64>() / n as f64;
        let ss: f64 = (0..n).map(|i| (col[i] - mean).powi(2)).sum();
        let scale = (0..n).map(|i| col[i].abs()).fold(0.0, f64::max);
        let sd = ss.sqrt();
        if sd > 1e-12 * scale * (n as f64).sqrt() && sd > 0.0 {
            idx.push(j);
            means.push(mean);
            sds.push(sd);
        }
    }
    let q = idx.len();
    let mut corr = Mat::<f64>::zeros(q, q);
    for a in 0..q {
        for b in a..q {
            let ca = h.col(idx[a]);
            let cb = h.col(idx[b]);
            let s: f64 = (0..n)
                .map(|i| (ca[i] - means[a]) * (cb[i] - means[b]))
                .sum();
            let r = s / (sds[a] * sds[b]);
            corr[(a, b)] = r;
            corr[(b, a)] = r;
        }
    }
    let vif: Vec<f64> = if q == 0 {
        Vec::new()
    } else if q == 1 {
        vec![1.0]
    } else {
        let lu = corr.partial_piv_lu();
        let inv = lu.inverse();
        (0..q).map(|j| inv[(j, j)]).collect()
    };
    let max_vif = vif.iter().copied().fold(1.0, f64::max);
    Ok(Diagnostics {
        regressors: idx.iter().map(|&j| names[j].clone()).collect(),
        correlation: mat_to_rows(corr.as_ref()),
        vif,
        max_vif,
    })
}
