//! The measurement-noise side of output error (Jategaonkar 2015, sec. 4.3-4.5; Morelli &
//! Klein 1997):
//!
//! * the output-error covariance `R = (1/N) sum e_k e_k'` ([`NoiseCovariance::Full`]) or its
//!   diagonal ([`NoiseCovariance::Diagonal`]), and `det(R)`, the cost;
//! * whitening by `W = L^-1`, `L L' = R` (Cholesky): the weighted cost `sum |W e_k|^2` and the
//!   whitened sensitivities `W S_k` of the Gauss-Newton step;
//! * the coloured-residual middle matrix `sum_i sum_j g_i' C(j - i) g_j` of the whitened
//!   sensitivities `g` and residuals (`C(l) = (1/N) sum_t eps_t eps_(t+l)'`, pairs within one
//!   record, the lag as in [`crate::solve`]).

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::sensitivities::Solver;
use super::NoiseCovariance;
use crate::error::IdentError;
use crate::solve::residual_autocovariance;
use faer::Mat;

/// Cholesky factor `L` (lower, row-major) of the `n x n` matrix `r` and `W = L^-1`.
pub(super) fn whitening(r: &[f64], n: usize) -> Result<Vec<f64>, IdentError> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = r[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if !(s > 0.0) {
                    return Err(IdentError::Numerical(format!(
                        "output error: the output-error covariance is not positive definite (pivot {s:e} for output {i}); an output is fitted exactly or constant"
                    )));
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    let mut w = vec![0.0; n * n];
    for c in 0..n {
        for i in 0..n {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for k in 0..i {
                s -= l[i * n + k] * w[k * n + c];
            }
            w[i * n + c] = s / l[i * n + i];
        }
    }
    Ok(w)
}

pub(super) fn det(r: &[f64], n: usize) -> f64 {
    let m = Mat::<f64>::from_fn(n, n, |i, j| r[i * n + j]);
    m.determinant()
}

impl Solver<'_> {
    /// `R = (1/N) sum e e'` (or its diagonal).
    pub(super) fn covariance(&self, e: &[f64]) -> Vec<f64> {
        let nx = self.p.model.nx;
        let mut r = vec![0.0; nx * nx];
        for k in 0..self.nt {
            let ek = &e[k * nx..(k + 1) * nx];
            for i in 0..nx {
                for j in 0..nx {
                    r[i * nx + j] += ek[i] * ek[j];
                }
            }
        }
        for v in r.iter_mut() {
            *v /= self.nt as f64;
        }
        if self.opts.noise_covariance == NoiseCovariance::Diagonal {
            for i in 0..nx {
                for j in 0..nx {
                    if i != j {
                        r[i * nx + j] = 0.0;
                    }
                }
            }
        }
        r
    }

    pub(super) fn weighted_cost(&self, e: &[f64], w: &[f64]) -> f64 {
        let nx = self.p.model.nx;
        let mut c = 0.0;
        for k in 0..self.nt {
            let ek = &e[k * nx..(k + 1) * nx];
            for i in 0..nx {
                let mut s = 0.0;
                for j in 0..=i {
                    s += w[i * nx + j] * ek[j];
                }
                c += s * s;
            }
        }
        c
    }

    /// Whitened sensitivities `W S_k` (N*nx x np) as a matrix, and whitened residuals.
    pub(super) fn whitened(&self, s: &[f64], e: &[f64], w: &[f64]) -> (Mat<f64>, Vec<f64>) {
        let (nx, np) = (self.p.model.nx, self.np);
        let mut j = Mat::<f64>::zeros(self.nt * nx, np);
        let mut r = vec![0.0; self.nt * nx];
        for k in 0..self.nt {
            for i in 0..nx {
                let row = k * nx + i;
                let mut ri = 0.0;
                for l in 0..=i {
                    let wil = w[i * nx + l];
                    if wil == 0.0 {
                        continue;
                    }
                    ri += wil * e[k * nx + l];
                    let src = &s[(k * nx + l) * np..(k * nx + l + 1) * np];
                    for (p, v) in src.iter().enumerate() {
                        j[(row, p)] += wil * v;
                    }
                }
                r[row] = ri;
            }
        }
        (j, r)
    }
}

/// `sum_i sum_j g_i' C(j - i) g_j` within records, `g_k` the whitened sensitivities of sample
/// k (`nx x np`, rows `k*nx..` of `jm`) and `C(l) = (1/N) sum_t eps_t eps_(t+l)'` of the
/// whitened residuals; the lag limit as in [`crate::solve`] (largest over the channels).
/// The lag sums are [`crate::lagsum::lagged_cross_products`] and
/// [`crate::lagsum::cross_quadratic_forms`] (by FFT beyond a few lags).
pub(super) fn colored_middle(
    jm: &Mat<f64>,
    eps: &[f64],
    segs: &[usize],
    nx: usize,
    np: usize,
) -> (Mat<f64>, usize) {
    let nt: usize = segs.iter().sum();
    let channels: Vec<Vec<f64>> = (0..nx)
        .map(|c| (0..nt).map(|k| eps[k * nx + c]).collect())
        .collect();
    let mut lag = 0;
    for ch in &channels {
        let (_, l, _) = residual_autocovariance(ch, segs, nt as f64);
        lag = lag.max(l);
    }
    // C(l), l = 0..=lag: nx x nx, within segments.
    let mut cl = crate::lagsum::lagged_cross_products(&channels, segs, lag);
    for c in cl.iter_mut() {
        for v in c.iter_mut() {
            *v /= nt as f64;
        }
    }
    // Column i * np + a: channel i's whitened sensitivity to parameter a.
    let cols: Vec<Vec<f64>> = (0..nx * np)
        .map(|c| {
            let (i, a) = (c / np, c % np);
            (0..nt).map(|k| jm[(k * nx + i, a)]).collect()
        })
        .collect();
    let m = crate::lagsum::cross_quadratic_forms(&cols, nx, np, &cl, segs);
    (Mat::<f64>::from_fn(np, np, |a, b| m[a * np + b]), lag)
}
