//! The damped-sinusoid estimator used for both the reference and the model time histories.
//!
//! The model is
//!
//! ```text
//! y(t) = e^{sigma tau} (a cos(omega tau) + b sin(omega tau)) + c0 + c1 tau,   tau = t - t[0]
//! ```
//!
//! fitted by least squares with variable projection: for each `(sigma, omega)` the linear
//! coefficients `a, b, c0, c1` are solved by QR (faer, column-scaled, conditioning checked),
//! and a Levenberg-Marquardt iteration on `(sigma, omega)` minimises the projected residual
//! (each step itself a QR least-squares problem, never the normal equations). The start is the
//! best point of a small grid around the peak of the Hann-windowed, zero-padded FFT of the
//! detrended signal (and around the zero-crossing frequency).
//!
//! Standard errors of the nonlinear parameters come from the projected Jacobian at the optimum
//! (`s^2 (J^T J)^-1` through the inverse of its `R` factor), propagated linearly to the period,
//! the damping ratio and the time to half or double amplitude.

use crate::error::ValidationError;
use faer::linalg::solvers::SolveLstsq;
use faer::{Mat, Par};
use realfft::RealFftPlanner;
use serde::Serialize;

/// Fewest samples the estimator accepts.
pub const MIN_SAMPLES: usize = 20;
/// Fewest oscillation cycles the fitted frequency must complete within the record.
pub const MIN_CYCLES: f64 = 1.0;
/// The oscillatory part must exceed the fit residual RMS by this factor.
pub const MIN_SIGNAL_TO_RESIDUAL: f64 = 3.0;
/// Largest `|sigma| T` accepted (keeps `e^{sigma tau}` representable and the basis well scaled).
const MAX_SIGMA_T: f64 = 60.0;
/// Smallest `|R_ii|` of the column-normalised basis before it is called rank deficient.
const MIN_DIAG_R: f64 = 1e-9;

/// Whether the oscillation decays or grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AmplitudeChange {
    /// Stable (`sigma < 0`): the amplitude halves in `amplitude_time_s`.
    Halving,
    /// Unstable or neutral (`sigma >= 0`): the amplitude doubles in `amplitude_time_s`
    /// (infinite when `sigma` is exactly zero).
    Doubling,
}

impl AmplitudeChange {
    /// The Part 60 name of the quantity: `"time to half amplitude"` or `"time to double amplitude"`.
    pub fn quantity(self) -> &'static str {
        match self {
            AmplitudeChange::Halving => "time to half amplitude",
            AmplitudeChange::Doubling => "time to double amplitude",
        }
    }
}

/// A fitted damped sinusoid with trend.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SinusoidFit {
    /// Time origin `t[0]` of the fit, s.
    pub t0_s: f64,
    /// Real part `sigma` of the eigenvalue, 1/s (negative when stable).
    pub sigma_per_s: f64,
    /// Damped frequency `omega`, rad/s.
    pub omega_rad_s: f64,
    /// Period `2 pi / omega`, s.
    pub period_s: f64,
    /// Damping ratio `-sigma / sqrt(sigma^2 + omega^2)`.
    pub damping_ratio: f64,
    /// Whether `amplitude_time_s` is a halving or a doubling time.
    pub amplitude_change: AmplitudeChange,
    /// `ln 2 / |sigma|`: time to half amplitude (stable) or to double amplitude (unstable), s.
    pub amplitude_time_s: f64,
    /// Coefficient `a` of `e^{sigma tau} cos(omega tau)`.
    pub cos_coeff: f64,
    /// Coefficient `b` of `e^{sigma tau} sin(omega tau)`.
    pub sin_coeff: f64,
    /// Trend offset `c0`.
    pub offset: f64,
    /// Trend slope `c1`, per s.
    pub slope_per_s: f64,
    /// RMS of the fit residual, in the unit of the signal.
    pub residual_rms: f64,
    /// RMS of the fitted oscillatory part (without the trend), in the unit of the signal.
    pub oscillation_rms: f64,
    /// Cycles of the fitted frequency within the record.
    pub cycles: f64,
    /// Standard error of `period_s` (linearised, from the residual), s; `None` when the
    /// Jacobian at the optimum is degenerate.
    pub period_std_s: Option<f64>,
    /// Standard error of `damping_ratio`.
    pub damping_std: Option<f64>,
    /// Standard error of `amplitude_time_s`, s.
    pub amplitude_time_std_s: Option<f64>,
    /// Levenberg-Marquardt iterations used.
    pub iterations: usize,
}

impl SinusoidFit {
    /// The fitted curve at time `t_s`.
    pub fn value_at(&self, t_s: f64) -> f64 {
        let tau = t_s - self.t0_s;
        let e = (self.sigma_per_s * tau).exp();
        let (s, c) = (self.omega_rad_s * tau).sin_cos();
        e * (self.cos_coeff * c + self.sin_coeff * s) + self.offset + self.slope_per_s * tau
    }

    /// The amplitude time with a sign: positive for halving, negative for doubling. The
    /// difference of two signed times is what the time check compares, so a model that
    /// doubles where the reference halves is more than 100 % off.
    pub fn signed_amplitude_time_s(&self) -> f64 {
        match self.amplitude_change {
            AmplitudeChange::Halving => self.amplitude_time_s,
            AmplitudeChange::Doubling => -self.amplitude_time_s,
        }
    }
}

fn no_osc(reason: String) -> ValidationError {
    ValidationError::NoOscillation {
        signal: "the time history".into(),
        reason,
    }
}

/// The variable-projection problem on scaled parameters `u = (sigma T, omega T)`.
/// Samples the start grid of [`fit_damped_sinusoid`] is evaluated on (at least).
const GRID_SAMPLES: usize = 100;

struct Problem<'a> {
    tau: Vec<f64>,
    y: &'a [f64],
    span: f64,
}

struct LinearSolution {
    coeffs: [f64; 4],
    residual: Vec<f64>,
    cost: f64,
}

impl Problem<'_> {
    /// Solves for the linear coefficients at scaled parameters `u`; `None` when the basis is
    /// degenerate (zero frequency, overflow, rank deficiency). The m x 4 least-squares
    /// problem is solved by a Householder QR of the column-scaled basis (written out for
    /// four columns: faer's blocked QR costs more than the work on matrices this narrow).
    fn solve(&self, u: [f64; 2]) -> Option<LinearSolution> {
        if !(u[0].is_finite() && u[1].is_finite()) || u[0].abs() > MAX_SIGMA_T || u[1] <= 0.0 {
            return None;
        }
        let (sigma, omega) = (u[0] / self.span, u[1] / self.span);
        let m = self.tau.len();
        if m < 4 {
            return None;
        }
        let mut basis = [vec![0.0; m], vec![0.0; m], vec![1.0; m], vec![0.0; m]];
        for (i, &t) in self.tau.iter().enumerate() {
            let e = (sigma * t).exp();
            let (s, c) = (omega * t).sin_cos();
            basis[0][i] = e * c;
            basis[1][i] = e * s;
            basis[3][i] = t / self.span;
        }
        let mut norms = [0.0; 4];
        let mut a = basis.clone();
        for (j, nj) in norms.iter_mut().enumerate() {
            let n = a[j].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(n.is_finite() && n > 0.0) {
                return None;
            }
            *nj = n;
            a[j].iter_mut().for_each(|v| *v /= n);
        }
        let mut b = self.y.to_vec();
        let mut r = [[0.0; 4]; 4];
        for k in 0..4 {
            let norm = a[k][k..].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return None;
            }
            let alpha = if a[k][k] > 0.0 { -norm } else { norm };
            let mut v = a[k][k..].to_vec();
            v[0] -= alpha;
            let vv: f64 = v.iter().map(|x| x * x).sum();
            r[k][k] = alpha;
            if vv > 0.0 {
                let reflect = |col: &mut [f64]| {
                    let d: f64 = v.iter().zip(col.iter()).map(|(p, q)| p * q).sum();
                    let f = 2.0 * d / vv;
                    col.iter_mut().zip(&v).for_each(|(c, p)| *c -= f * p);
                };
                for col in a.iter_mut().skip(k + 1) {
                    reflect(&mut col[k..]);
                }
                reflect(&mut b[k..]);
            }
            for j in k + 1..4 {
                r[k][j] = a[j][k];
            }
        }
        if (0..4).any(|k| r[k][k].abs().is_nan() || r[k][k].abs() < MIN_DIAG_R) {
            return None;
        }
        let mut theta = [0.0; 4];
        for k in (0..4).rev() {
            let mut acc = b[k];
            for j in k + 1..4 {
                acc -= r[k][j] * theta[j];
            }
            theta[k] = acc / r[k][k];
        }
        let mut coeffs = [0.0; 4];
        for j in 0..4 {
            coeffs[j] = theta[j] / norms[j];
        }
        let mut residual = Vec::with_capacity(m);
        let mut cost = 0.0;
        for i in 0..m {
            let f = coeffs[0] * basis[0][i]
                + coeffs[1] * basis[1][i]
                + coeffs[2]
                + coeffs[3] * basis[3][i];
            let ri = self.y[i] - f;
            cost += ri * ri;
            residual.push(ri);
        }
        cost.is_finite().then_some(LinearSolution {
            coeffs,
            residual,
            cost,
        })
    }

    /// Central-difference Jacobian of the projected residual with respect to `u`.
    fn jacobian(&self, u: [f64; 2]) -> Option<Mat<f64>> {
        let m = self.tau.len();
        let mut jac = Mat::<f64>::zeros(m, 2);
        for k in 0..2 {
            let h = 1e-6 * u[k].abs().max(1.0);
            let mut up = u;
            let mut um = u;
            up[k] += h;
            um[k] -= h;
            let rp = self.solve(up)?;
            let rm = self.solve(um)?;
            for i in 0..m {
                jac[(i, k)] = (rp.residual[i] - rm.residual[i]) / (2.0 * h);
            }
        }
        Some(jac)
    }
}

/// Least-squares fit of `a + b tau/T` (QR), returning the detrended signal.
fn detrend(tau: &[f64], y: &[f64], span: f64) -> Vec<f64> {
    let m = tau.len();
    let h = Mat::<f64>::from_fn(m, 2, |i, j| if j == 0 { 1.0 } else { tau[i] / span });
    let rhs = Mat::<f64>::from_fn(m, 1, |i, _| y[i]);
    let theta = h.qr().solve_lstsq(&rhs);
    (0..m)
        .map(|i| y[i] - theta[(0, 0)] - theta[(1, 0)] * tau[i] / span)
        .collect()
}

/// Frequency of the largest peak of the Hann-windowed, zero-padded spectrum above half a cycle
/// per record, rad/s (with parabolic interpolation of the log magnitude).
fn fft_peak(d: &[f64], dt: f64, span: f64) -> Option<f64> {
    let m = d.len();
    let nfft = (8 * m).next_power_of_two().max(1024);
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(nfft);
    let mut input = fft.make_input_vec();
    for (i, (slot, &v)) in input.iter_mut().zip(d).enumerate() {
        let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (m - 1) as f64).cos();
        *slot = v * w;
    }
    let mut spec = fft.make_output_vec();
    fft.process(&mut input, &mut spec).ok()?;
    let mag: Vec<f64> = spec.iter().map(|z| z.norm()).collect();
    let df = 1.0 / (nfft as f64 * dt);
    let kmin = ((0.5 / span) / df).ceil().max(1.0) as usize;
    if kmin + 2 >= mag.len() {
        return None;
    }
    let (kmax, _) = mag
        .iter()
        .enumerate()
        .take(mag.len() - 1)
        .skip(kmin)
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let mut k = kmax as f64;
    if kmax > kmin {
        let (a, b, c) = (
            mag[kmax - 1].max(1e-300).ln(),
            mag[kmax].max(1e-300).ln(),
            mag[kmax + 1].max(1e-300).ln(),
        );
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            k += (0.5 * (a - c) / den).clamp(-0.5, 0.5);
        }
    }
    let w = 2.0 * std::f64::consts::PI * k * df;
    (w.is_finite() && w > 0.0).then_some(w)
}

fn check_series(t_s: &[f64], y: &[f64]) -> Result<(), ValidationError> {
    if t_s.len() != y.len() {
        return Err(ValidationError::BadData {
            what: "the time history".into(),
            reason: format!("{} times but {} values", t_s.len(), y.len()),
        });
    }
    if let Some(k) = (0..y.len()).find(|&k| !t_s[k].is_finite() || !y[k].is_finite()) {
        return Err(ValidationError::BadData {
            what: "the time history".into(),
            reason: format!("non-finite sample at row {k}"),
        });
    }
    if let Some(k) = (1..t_s.len()).find(|&k| t_s[k] <= t_s[k - 1]) {
        return Err(ValidationError::BadData {
            what: "the time history".into(),
            reason: format!("time does not increase at row {k}"),
        });
    }
    Ok(())
}

/// Fits `y(t) = e^{sigma tau}(a cos omega tau + b sin omega tau) + c0 + c1 tau` to the samples.
///
/// Errors (never NaN): [`ValidationError::BadData`] for mismatched lengths, non-finite samples
/// or non-increasing time; [`ValidationError::NoOscillation`] when the series is too short
/// (fewer than [`MIN_SAMPLES`]), flat (nothing left after removing a straight line), holds
/// less than [`MIN_CYCLES`] cycle of the fitted frequency, or its oscillatory part is not
/// clearly above the residual.
pub fn fit_damped_sinusoid(t_s: &[f64], y: &[f64]) -> Result<SinusoidFit, ValidationError> {
    check_series(t_s, y)?;
    let m = y.len();
    if m < MIN_SAMPLES {
        return Err(no_osc(format!(
            "too short: {m} samples, at least {MIN_SAMPLES} needed"
        )));
    }
    let t0 = t_s[0];
    let tau: Vec<f64> = t_s.iter().map(|t| t - t0).collect();
    let span = tau[m - 1];
    let scale = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let d = detrend(&tau, y, span);
    let d_rms = (d.iter().map(|v| v * v).sum::<f64>() / m as f64).sqrt();
    if d_rms.is_nan() || d_rms <= 1e-12 * scale.max(f64::MIN_POSITIVE) {
        return Err(no_osc(
            "flat signal: nothing is left after removing a straight line".into(),
        ));
    }
    let dt = span / (m - 1) as f64;
    let crossings = d.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
    let w_zc = std::f64::consts::PI * crossings as f64 / span;
    let w_fft = fft_peak(&d, dt, span);
    let mut candidates: Vec<f64> = Vec::with_capacity(8);
    if let Some(w0) = w_fft {
        candidates.extend([0.7, 0.85, 1.0, 1.15, 1.4].iter().map(|f| f * w0));
    }
    if w_zc > 0.0 {
        candidates.push(w_zc);
    }
    if candidates.is_empty() {
        return Err(no_osc(
            "no cycle: the signal neither crosses its trend nor has a spectral peak".into(),
        ));
    }
    // The start grid only picks the basin of the minimum; it is evaluated on every k-th
    // sample (at least GRID_SAMPLES of them), the refinement below on all of them.
    let k = (m / GRID_SAMPLES).max(1);
    let coarse_y: Vec<f64> = y.iter().step_by(k).copied().collect();
    let coarse = Problem {
        tau: tau.iter().step_by(k).copied().collect(),
        y: &coarse_y,
        span,
    };
    let problem = Problem { tau, y, span };
    let zetas = [-0.15, -0.05, 0.0, 0.05, 0.15, 0.3, 0.5, 0.7];
    let mut best: Option<([f64; 2], f64)> = None;
    for &w in &candidates {
        for &z in &zetas {
            let sigma = -z * w / (1.0f64 - z * z).sqrt();
            let u = [sigma * span, w * span];
            if let Some(sol) = coarse.solve(u) {
                if best.is_none_or(|(_, c)| sol.cost < c) {
                    best = Some((u, sol.cost));
                }
            }
        }
    }
    let Some((mut u, _)) = best else {
        return Err(no_osc(
            "no cycle: every starting frequency gives a degenerate fit".into(),
        ));
    };
    let mut sol = problem
        .solve(u)
        .ok_or_else(|| no_osc("degenerate start".into()))?;
    let mut lambda: f64 = 1e-3;
    let mut iterations = 0;
    for it in 0..200 {
        iterations = it + 1;
        let Some(jac) = problem.jacobian(u) else {
            break;
        };
        let dnorm = [0, 1].map(|k| {
            (0..m)
                .map(|i| jac[(i, k)] * jac[(i, k)])
                .sum::<f64>()
                .sqrt()
                .max(1e-300)
        });
        let mut accepted = None;
        while lambda < 1e16 {
            let sl = lambda.sqrt();
            let a = Mat::<f64>::from_fn(m + 2, 2, |i, k| {
                if i < m {
                    jac[(i, k)]
                } else if i - m == k {
                    sl * dnorm[k]
                } else {
                    0.0
                }
            });
            let b =
                Mat::<f64>::from_fn(m + 2, 1, |i, _| if i < m { -sol.residual[i] } else { 0.0 });
            let step = a.qr().solve_lstsq(&b);
            let trial = [u[0] + step[(0, 0)], u[1] + step[(1, 0)]];
            match problem.solve(trial) {
                Some(s) if s.cost < sol.cost => {
                    accepted = Some((trial, s, [step[(0, 0)], step[(1, 0)]]));
                    lambda = (lambda / 3.0).max(1e-12);
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        let Some((trial, s, step)) = accepted else {
            break;
        };
        let gain = sol.cost - s.cost;
        let small_step = step[0].abs() < 1e-12 * (1.0 + u[0].abs())
            && step[1].abs() < 1e-12 * (1.0 + u[1].abs());
        u = trial;
        sol = s;
        if small_step || gain <= 1e-15 * sol.cost.max(f64::MIN_POSITIVE) {
            break;
        }
    }
    let (sigma, omega) = (u[0] / span, u[1] / span);
    let cycles = omega * span / (2.0 * std::f64::consts::PI);
    if cycles < MIN_CYCLES {
        return Err(no_osc(format!(
            "no cycle: the fitted period {:.3} s is longer than the record {span:.3} s",
            2.0 * std::f64::consts::PI / omega
        )));
    }
    let residual_rms = (sol.cost / m as f64).sqrt();
    let [a, b, c0, c1s] = sol.coeffs;
    let oscillation_rms = (problem
        .tau
        .iter()
        .map(|&t| {
            let e = (sigma * t).exp();
            let (s, c) = (omega * t).sin_cos();
            let v = e * (a * c + b * s);
            v * v
        })
        .sum::<f64>()
        / m as f64)
        .sqrt();
    if oscillation_rms.is_nan() || oscillation_rms <= MIN_SIGNAL_TO_RESIDUAL * residual_rms {
        return Err(no_osc(format!(
            "the oscillatory part (rms {oscillation_rms:.3e}) is not above the fit residual (rms {residual_rms:.3e})"
        )));
    }
    // Covariance of (sigma, omega) from the projected Jacobian.
    let dof = (m as f64 - 6.0).max(1.0);
    let s2 = sol.cost / dof;
    let (mut var_s, mut var_w, mut cov_sw) = (f64::NAN, f64::NAN, f64::NAN);
    if let Some(jac) = problem.jacobian(u) {
        let qr = jac.qr();
        let r = qr.thin_R();
        if r[(0, 0)].abs() > 0.0 && r[(1, 1)].abs() > 0.0 {
            let mut r_inv = Mat::<f64>::zeros(2, 2);
            faer::linalg::triangular_inverse::invert_upper_triangular(r_inv.as_mut(), r, Par::Seq);
            let cov = &r_inv * r_inv.transpose();
            let k = s2 / (span * span);
            var_s = cov[(0, 0)] * k;
            var_w = cov[(1, 1)] * k;
            cov_sw = cov[(0, 1)] * k;
        }
    }
    let wn2 = sigma * sigma + omega * omega;
    let wn = wn2.sqrt();
    let damping_ratio = -sigma / wn;
    let period_s = 2.0 * std::f64::consts::PI / omega;
    let (change, amp_time) = if sigma < 0.0 {
        (AmplitudeChange::Halving, std::f64::consts::LN_2 / -sigma)
    } else {
        (AmplitudeChange::Doubling, std::f64::consts::LN_2 / sigma)
    };
    let std_or_nan = |v: f64| (v.is_finite() && v >= 0.0).then(|| v.sqrt());
    let dp_dw = -2.0 * std::f64::consts::PI / (omega * omega);
    let dz_ds = -omega * omega / (wn2 * wn);
    let dz_dw = sigma * omega / (wn2 * wn);
    let dt_ds = std::f64::consts::LN_2 / (sigma * sigma);
    let period_std_s = std_or_nan(dp_dw * dp_dw * var_w);
    let damping_std =
        std_or_nan(dz_ds * dz_ds * var_s + 2.0 * dz_ds * dz_dw * cov_sw + dz_dw * dz_dw * var_w);
    let amplitude_time_std_s = std_or_nan(dt_ds * dt_ds * var_s);
    Ok(SinusoidFit {
        t0_s: t0,
        sigma_per_s: sigma,
        omega_rad_s: omega,
        period_s,
        damping_ratio,
        amplitude_change: change,
        amplitude_time_s: amp_time,
        cos_coeff: a,
        sin_coeff: b,
        offset: c0,
        slope_per_s: c1s / span,
        residual_rms,
        oscillation_rms,
        cycles,
        period_std_s,
        damping_std,
        amplitude_time_std_s,
        iterations,
    })
}
