//! Predicted scatter of the equation-error estimates from sensor noise, before flight: the
//! first-order (delta-method) covariance of [`crate::estimate`] itself on a noise-free record.
//!
//! Least squares `theta = (H'H)^-1 H'z` on measured data `H = H0 + dH`, `z = z0 + dz`, with
//! `H0`, `z0` built from the noise-free record and `theta0`, `r0 = z0 - H0 theta0` their
//! solution and residual (`H0' r0 = 0`), moves to first order in the noise by
//!
//! ```text
//! dtheta = P [ H0' (dz - dH theta0) + dH' r0 ],      P = (H0'H0)^-1
//! ```
//!
//! (the first term is the equation error the noise makes; the second is the noise times the
//! model-structure error `r0`, zero only for a model that fits the noise-free record
//! exactly). Every column of `H` and `z` is built from the measured channels by the
//! estimator's own path (derived signals, mid-sample records, differentiation, expressions,
//! fixed parameters moved to the output), so `dH` and `dz` are linear in the noise `n_c` of
//! each channel `c`: `dh_j = G_jc n_c`. With white noise of standard deviation `sigma_c`,
//! independent between channels,
//!
//! ```text
//! Cov(theta) = P ( sum_c sigma_c^2 K_c K_c' ) P,   K_c[i] = G_zc' h0_i - sum_j theta0_j G_jc' h0_i + G_ic' r0
//! ```
//!
//! To second order the noise also biases the estimates (errors in variables): the leading
//! term, the one that does not fall with the record length, is
//!
//! ```text
//! E[dtheta] = P E[dH' (dz - dH theta0)] = P sum_c sigma_c^2 sum_l G_c[l]' (g_zc[l] - G_c[l] theta0)
//! ```
//!
//! (`G_c[l]` the response of the columns to a unit impulse at sample `l` of channel `c`):
//! noise in a regressor pulls its coefficient towards zero, by about the ratio of the noise
//! variance to the part of the regressor's variance the other regressors do not explain, and
//! the others with it through their correlation. [`EquationScatter::bias`] reports it; when
//! it is comparable with the standard deviation the first-order scatter is no longer the whole
//! story either (the expansion is in the ratio of noise to excitation).
//!
//! The Jacobians `G_jc` are not formed from the code by hand: they are found by probing the
//! estimator's regression builder with impulses. Each constructed sample depends on the
//! channel's samples within a few differentiation windows (`w = 4 m + 5` samples, `m` the
//! differentiator's half width: the one-sided end fits reach `2 m`, a mid-sample record one
//! more), so impulses `w` samples apart do not overlap, and `w` pairs of central differences
//! (step `sigma_c`) per channel give every `G_jc` exactly (to rounding for linear terms; the
//! secant over one noise standard deviation for nonlinear expression terms). The reference
//! airspeed `V0` is held at the noise-free record's value (its noise moves the estimates by
//! about `sigma_V / (V0 sqrt(N))` relative, which is neglected).
//!
//! What the prediction leaves out, so what a Monte Carlo over noise seeds adds to it:
//! * second-order terms beyond the bias above (the variance's, and the bias's `O(1/N)` terms);
//! * noise fed back by a control law: it moves the airplane, which changes `H0` and `z0`
//!   consistently with the dynamics, so it adds no equation error to first order except
//!   through the model-structure error;
//! * nested derivatives (`deriv(deriv(x))`), whose reach exceeds the impulse spacing.
//!
//! Reference: the delta method for least squares with noisy regressors, e.g. Fuller,
//! *Measurement Error Models*, 1987, sec. 1.1; Morelli & Klein, *Aircraft System
//! Identification*, 2006, sec. 5.2 (equation error with noisy regressors).

use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{check_spec, reference_airspeed, EstimationSpec, FreeRegression};
use crate::units::Signal;

/// The predicted scatter of one equation's estimates.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EquationScatter {
    /// Equation name.
    pub equation: String,
    /// Free parameter names, in model order.
    pub names: Vec<String>,
    /// The estimates from the noise-free record (the mean the noise scatters about, to first
    /// order).
    pub noise_free: Vec<f64>,
    /// Predicted standard deviation of each estimate, SI.
    pub std_error: Vec<f64>,
    /// The second-order bias of each estimate from noise in the regressors (errors in
    /// variables, `P E[dH' (dz - dH theta0)]`; see the module documentation), SI: the mean of
    /// the estimates is about `noise_free + bias`.
    pub bias: Vec<f64>,
    /// The part of each variance from each noisy channel: `(channel, fraction)`, fractions
    /// summing to 1 per parameter (channels that move no estimate are left out).
    pub variance_share: Vec<Vec<(String, f64)>>,
}

impl EquationScatter {
    /// The predicted standard deviation of parameter `name`.
    pub fn std_error_of(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.std_error[i])
    }
}

/// The predicted standard deviations of the equation-error estimates of `spec` from the
/// noise-free `manoeuvres`, each channel `noise_std[(name, sigma)]` (a signal's name, SI)
/// measured with white noise of that standard deviation (see the module documentation).
///
/// ```
/// use ident_ls::{scatter::predict, EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
/// use std::collections::BTreeMap;
///
/// // qdot = -4 alpha - 6 de measured with noise 0.01 on qdot only: the prediction is the
/// // ordinary least-squares standard error sigma sqrt(diag (H'H)^-1).
/// let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.02).collect();
/// let alpha: Vec<f64> = t.iter().map(|t| 0.01 * (1.3 * t).sin()).collect();
/// let de: Vec<f64> = t.iter().map(|t| 0.02 * (0.7 * t).cos()).collect();
/// let qdot: Vec<f64> = alpha.iter().zip(&de).map(|(a, d)| -4.0 * a - 6.0 * d).collect();
/// let signals = BTreeMap::from([(Signal::Alpha, alpha), (Signal::Elevator, de), (Signal::Qdot, qdot)]);
/// let m = Manoeuvre::new("example", t, signals)?;
/// let spec = EstimationSpec {
///     equations: vec![EquationSpec {
///         name: "M".into(),
///         output: OutputKind::Qdot,
///         regressors: vec![Regressor::Alpha, Regressor::Elevator],
///     }],
///     ..Default::default()
/// };
/// let eq = &predict(&[m], &spec, &[("qdot".to_string(), 0.01)])?[0];
/// assert!((eq.noise_free[0] + 4.0).abs() < 1e-9);
/// assert!(eq.std_error[0] > 0.0);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
///
/// # Errors
/// Those of [`crate::estimate`] on the noise-free record (a missing signal, collinear
/// regressors, too few samples), a noise standard deviation that is negative or not finite,
/// or a noise on a channel that no record has and that is not a known [`Signal`] (each
/// naming the channel), or no manoeuvre. A known signal that the records lack is skipped.
pub fn predict(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    noise_std: &[(String, f64)],
) -> Result<Vec<EquationScatter>, IdentError> {
    check_spec(spec)?;
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to predict from".into()));
    }
    for (name, s) in noise_std {
        if !(s.is_finite() && *s >= 0.0) {
            return Err(IdentError::Spec(format!(
                "sensor noise of `{name}`: standard deviation {s} must be a finite number >= 0"
            )));
        }
        // A known signal the records lack adds nothing (a campaign passes every sensor's
        // noise); a name that is neither is a typo, never silently dropped.
        if manoeuvres.iter().all(|m| m.column(name).is_none()) && Signal::parse(name).is_err() {
            let mut known: Vec<&str> = manoeuvres[0].names();
            known.sort_unstable();
            return Err(IdentError::Spec(format!(
                "sensor noise of `{name}`: no record has that channel and it is not a known signal (the records have: {})",
                known.join(", ")
            )));
        }
    }
    // Hold V0 at the noise-free value (see the module documentation).
    let mut spec = spec.clone();
    spec.airspeed_ref_mps = reference_airspeed(manoeuvres, &spec);
    let base = build_all(manoeuvres, &spec)?;
    let mut eqs = Vec::with_capacity(base.len());
    for fr in &base {
        let r = &fr.regression;
        let qr = crate::solve::qr_solve(r.h.as_ref(), &r.z, &r.names, &r.segments, &r.equation)?;
        let p = r.names.len();
        // P = D^-1 R^-1 R^-T D^-1 (H_s = H D^-1 = Q R).
        let mut pm = vec![vec![0.0; p]; p];
        for (i, row) in pm.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                let s: f64 = (0..p).map(|k| qr.r_inv[(i, k)] * qr.r_inv[(j, k)]).sum();
                *v = s / (qr.norms[i] * qr.norms[j]);
            }
        }
        let resid: Vec<f64> = (0..r.z.len())
            .map(|k| r.z[k] - (0..p).map(|j| r.h[(k, j)] * qr.theta[j]).sum::<f64>())
            .collect();
        eqs.push(Work {
            theta: qr.theta,
            p: pm,
            resid,
            per_channel: Vec::new(),
        });
    }
    let dt_m: Vec<usize> = manoeuvres
        .iter()
        .map(|m| spec.differentiation.half_width(m.dt_s()))
        .collect();
    for (name, sigma) in noise_std {
        if *sigma == 0.0 || manoeuvres.iter().all(|m| m.column(name).is_none()) {
            continue;
        }
        let stride = dt_m.iter().map(|m| 4 * m + 5).max().unwrap_or(5);
        let mut kk: Vec<Vec<Vec<f64>>> = eqs
            .iter()
            .map(|w| vec![vec![0.0; w.theta.len()]; w.theta.len()])
            .collect();
        let mut bb: Vec<Vec<f64>> = eqs.iter().map(|w| vec![0.0; w.theta.len()]).collect();
        let mut moved = false;
        for residue in 0..stride {
            let probe = |sign: f64| -> Result<Vec<FreeRegression>, IdentError> {
                let mut ms = manoeuvres.to_vec();
                for m in &mut ms {
                    if let Some(col) = column_mut(m, name) {
                        for v in col.iter_mut().skip(residue).step_by(stride) {
                            *v += sign * sigma;
                        }
                    }
                }
                build_all(&ms, &spec)
            };
            let (up, dn) = (probe(1.0)?, probe(-1.0)?);
            for (e, ((fr0, fu), fd)) in base.iter().zip(&up).zip(&dn).enumerate() {
                let (r0, ru, rd) = (&fr0.regression, &fu.regression, &fd.regression);
                let w = &eqs[e];
                let p = w.theta.len();
                // K columns of this residue, keyed by (segment, impulse index).
                let mut cols: std::collections::BTreeMap<(usize, usize), Vec<f64>> =
                    Default::default();
                let mut row0 = 0;
                for (seg, &rows) in r0.segments.iter().enumerate() {
                    let n = manoeuvres[seg].len();
                    if residue >= n {
                        row0 += rows;
                        continue;
                    }
                    let jmax = (n - 1 - residue) / stride;
                    for k in 0..rows {
                        let g = row0 + k;
                        let dz = (ru.z[g] - rd.z[g]) / (2.0 * sigma);
                        let dh: Vec<f64> = (0..p)
                            .map(|j| (ru.h[(g, j)] - rd.h[(g, j)]) / (2.0 * sigma))
                            .collect();
                        if dz == 0.0 && dh.iter().all(|v| *v == 0.0) {
                            continue;
                        }
                        moved = true;
                        let jj = ((k as f64 - residue as f64) / stride as f64)
                            .round()
                            .clamp(0.0, jmax as f64) as usize;
                        let col = cols.entry((seg, jj)).or_insert_with(|| vec![0.0; p]);
                        let werr = dz - (0..p).map(|j| w.theta[j] * dh[j]).sum::<f64>();
                        for i in 0..p {
                            col[i] += r0.h[(g, i)] * werr + w.resid[g] * dh[i];
                            bb[e][i] += dh[i] * werr;
                        }
                    }
                    row0 += rows;
                }
                for col in cols.values() {
                    for i in 0..p {
                        for j in 0..p {
                            kk[e][i][j] += col[i] * col[j];
                        }
                    }
                }
            }
        }
        if moved {
            for ((w, k), b) in eqs.iter_mut().zip(kk).zip(bb) {
                w.per_channel.push((name.clone(), *sigma, k, b));
            }
        }
    }
    Ok(base
        .iter()
        .zip(eqs)
        .map(|(fr, w)| {
            let p = w.theta.len();
            // Cov_c = sigma_c^2 P K_c K_c' P, diagonal only.
            let var_of = |k: &[Vec<f64>], s: f64| -> Vec<f64> {
                (0..p)
                    .map(|i| {
                        let mut v = 0.0;
                        for a in 0..p {
                            for b in 0..p {
                                v += w.p[i][a] * k[a][b] * w.p[b][i];
                            }
                        }
                        s * s * v
                    })
                    .collect()
            };
            let parts: Vec<(String, Vec<f64>)> = w
                .per_channel
                .iter()
                .map(|(n, s, k, _)| (n.clone(), var_of(k, *s)))
                .collect();
            // bias = P sum_c sigma_c^2 b_c.
            let bias: Vec<f64> = (0..p)
                .map(|i| {
                    w.per_channel
                        .iter()
                        .map(|(_, s, _, b)| s * s * (0..p).map(|j| w.p[i][j] * b[j]).sum::<f64>())
                        .sum()
                })
                .collect();
            let total: Vec<f64> = (0..p)
                .map(|i| parts.iter().map(|(_, v)| v[i]).sum::<f64>())
                .collect();
            EquationScatter {
                equation: fr.regression.equation.clone(),
                names: fr.regression.names.clone(),
                noise_free: w.theta.clone(),
                std_error: total.iter().map(|v| v.max(0.0).sqrt()).collect(),
                bias,
                variance_share: (0..p)
                    .map(|i| {
                        parts
                            .iter()
                            .filter(|(_, v)| v[i] > 0.0)
                            .map(|(n, v)| (n.clone(), v[i] / total[i]))
                            .collect()
                    })
                    .collect(),
            }
        })
        .collect())
}

struct Work {
    theta: Vec<f64>,
    p: Vec<Vec<f64>>,
    resid: Vec<f64>,
    per_channel: Vec<Channel>,
}

/// What one noisy channel contributes: `(name, sigma, K_c K_c', b_c)`, with
/// `b_c = sum_l G_c[l]' (g_zc[l] - G_c[l] theta0)`.
type Channel = (String, f64, Vec<Vec<f64>>, Vec<f64>);

/// Every equation's free regression, built as [`crate::estimate`] builds them.
fn build_all(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> Result<Vec<FreeRegression>, IdentError> {
    crate::model::free_regressions(manoeuvres, spec).map(|(r, _)| r)
}

fn column_mut<'a>(m: &'a mut Manoeuvre, name: &str) -> Option<&'a mut Vec<f64>> {
    match Signal::parse(name) {
        Ok(s) => m.signals.get_mut(&s),
        Err(_) => m.named.get_mut(name),
    }
}
