//! The small least-squares fits of the selection: modified Gram-Schmidt with one
//! reorthogonalisation ("twice is enough") on the unit-norm (column-scaled) regressors, which
//! gives the thin `Q` explicitly, hence the residuals, the hat-matrix diagonal and PRESS. No
//! normal equations; a column whose orthogonalised norm falls below [`super::COLLINEAR_NORM_RATIO`]
//! of its own norm is reported instead of fitted.

use super::COLLINEAR_NORM_RATIO;
use crate::solve::dot;

/// The regression data: every column of `H` (contiguous copies), the output and its spread.
pub(super) struct Data<'a> {
    /// The columns of `H`.
    pub(super) cols: Vec<Vec<f64>>,
    /// The output.
    pub(super) z: &'a [f64],
    /// `sum (z - mean z)^2`.
    pub(super) sst: f64,
}

impl<'a> Data<'a> {
    pub(super) fn new(cols: Vec<Vec<f64>>, z: &'a [f64]) -> Self {
        let n = z.len() as f64;
        let mean = z.iter().sum::<f64>() / n;
        let sst = z.iter().map(|v| (v - mean) * (v - mean)).sum();
        Data { cols, z, sst }
    }
    /// Number of rows `N`.
    pub(super) fn rows(&self) -> usize {
        self.z.len()
    }
    /// `sigma_max^2 = sum (z - mean z)^2 / N`, the PSE's upper bound on the noise variance.
    pub(super) fn sigma_max2(&self) -> f64 {
        self.sst / self.rows() as f64
    }
}

/// One fitted model.
pub(super) struct Fit {
    /// Orthonormal basis of the model's columns (thin `Q`), one vector per term.
    pub(super) q: Vec<Vec<f64>>,
    /// Residuals `z - H theta`.
    pub(super) residuals: Vec<f64>,
    /// Residual sum of squares `SSR = e'e`.
    pub(super) ssr: f64,
    /// `s^2 = SSR / (N - p)`.
    pub(super) s2: f64,
    /// `1 - SSR / sum (z - mean z)^2` (NaN for a constant `z`).
    pub(super) r_squared: f64,
    /// `PSE = SSR / N + sigma_max^2 p / N`.
    pub(super) pse: f64,
    /// `PRESS = sum (e_i / (1 - h_ii))^2`.
    pub(super) press: f64,
}

/// `v` (unit norm on entry) orthogonalised against the orthonormal `q`, twice.
pub(super) fn orthogonalise(v: &mut [f64], q: &[Vec<f64>]) {
    for _ in 0..2 {
        for qk in q {
            let c = dot(qk, v);
            v.iter_mut().zip(qk).for_each(|(x, y)| *x -= c * y);
        }
    }
}

/// Column `c` scaled to unit norm (a zero column stays zero).
pub(super) fn unit(c: &[f64]) -> Vec<f64> {
    let norm = dot(c, c).sqrt();
    if norm > 0.0 {
        c.iter().map(|v| v / norm).collect()
    } else {
        c.to_vec()
    }
}

/// Fits `z` on the columns `idx` of `data`. `Err(j)`: column `idx[j]` is (numerically) a
/// linear combination of the columns before it. The caller guarantees `N > idx.len()`.
pub(super) fn fit(data: &Data<'_>, idx: &[usize]) -> Result<Fit, usize> {
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(idx.len());
    for (j, &col) in idx.iter().enumerate() {
        let mut v = unit(&data.cols[col]);
        orthogonalise(&mut v, &q);
        let norm = dot(&v, &v).sqrt();
        if norm.is_nan() || norm < COLLINEAR_NORM_RATIO {
            return Err(j);
        }
        v.iter_mut().for_each(|x| *x /= norm);
        q.push(v);
    }
    Ok(finish(data, q))
}

/// The statistics of the model spanned by the orthonormal `q`.
pub(super) fn finish(data: &Data<'_>, q: Vec<Vec<f64>>) -> Fit {
    let n = data.rows();
    let p = q.len();
    let mut residuals = data.z.to_vec();
    orthogonalise(&mut residuals, &q);
    let ssr = dot(&residuals, &residuals);
    let mut press = 0.0;
    for i in 0..n {
        let hii: f64 = q.iter().map(|qk| qk[i] * qk[i]).sum();
        let d = 1.0 - hii;
        press += if d > 0.0 {
            (residuals[i] / d).powi(2)
        } else {
            f64::INFINITY
        };
    }
    let s2 = ssr / (n - p) as f64;
    let r_squared = if data.sst > 0.0 {
        1.0 - ssr / data.sst
    } else {
        f64::NAN
    };
    let pse = ssr / n as f64 + data.sigma_max2() * p as f64 / n as f64;
    Fit {
        q,
        residuals,
        ssr,
        s2,
        r_squared,
        pse,
        press,
    }
}

/// The partial F of a term: `(SSR_without - SSR_with) / s^2_with` (infinite for a perfect fit
/// with the term, zero when the term does not reduce the residual).
pub(super) fn partial_f(ssr_without: f64, with: &Fit) -> f64 {
    let reduction = (ssr_without - with.ssr).max(0.0);
    if with.s2 > 0.0 {
        reduction / with.s2
    } else if reduction > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}
