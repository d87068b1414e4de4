//! The damped-sinusoid estimator used for both the reference and the model time histories.
//!
//! The model is
//!
//! ```text
//! y(t) = e^{sigma tau} (a cos(omega tau) + b sin(omega tau)) + c0 + c1 tau,   tau = t - t[0]
//! ```
//!
//! fitted by least squares with variable projection: for each `(sigma, omega)` the linear
//! coefficients `a, b, c0, c1` are solved by a Householder QR of the column-scaled basis
//! (written out for these narrow matrices; conditioning checked), and a Levenberg-Marquardt
//! iteration on `(sigma, omega)` minimises the projected residual with its exact Jacobian
//! (Golub and Pereyra), each step itself a QR least-squares problem, never the normal
//! equations. The start is the best point of a small grid around the peak of the
//! Hann-windowed, zero-padded FFT of the detrended signal (and around the zero-crossing
//! frequency), of damping ratios -0.15 to 0.7, and down to -0.7 for a signal that grows (an
//! unstable phugoid's). The iteration stops when the step (before its cost is evaluated) or
//! the gain is negligible, or when the frequency has stayed below a tenth of a cycle per record,
//! without climbing back to twice its lowest value, for fifteen accepted steps: the response
//! does not oscillate (a small rise below that floor does not restart the count; see
//! `DRIFT_PATIENCE`).
//!
//! Standard errors of the nonlinear parameters come from the projected Jacobian at the optimum
//! (`s^2 (J^T J)^-1` through the inverse of its `R` factor), propagated linearly to the period,
//! the damping ratio and the time to half or double amplitude.

use crate::error::ValidationError;
use faer::linalg::solvers::SolveLstsq;
use faer::Mat;
use realfft::RealFftPlanner;

/// Fewest samples the estimator accepts.
pub const MIN_SAMPLES: usize = 20;
/// Fewest oscillation cycles the fitted frequency must complete within the record.
pub const MIN_CYCLES: f64 = 1.0;
/// The oscillatory part must exceed the fit residual RMS by this factor.
pub const MIN_SIGNAL_TO_RESIDUAL: f64 = 3.0;
/// `omega T` (a tenth of the fewest cycles accepted) below which an iteration counts as
/// drifting out of the oscillations: a response that does not oscillate drives `omega` towards
/// zero and would use every iteration.
const DRIFT_OMEGA_T: f64 = 0.1 * 2.0 * std::f64::consts::PI * MIN_CYCLES;
/// Consecutive drifting iterations after which the iteration stops: an accepted step counts
/// when `omega T` is below the floor and below [`DRIFT_CLIMB`] times the lowest `omega T`
/// since the path last stood above the floor. So a step that raises `omega` a little while it
/// stays low (the jitter of a path drifting to zero) does not restart the count, and a
/// response without a cycle costs at most this many iterations once it has reached the
/// floor; a climb back by that factor (a heavily damped oscillation whose path dips below the
/// floor, even falls for several steps, and recovers) does. Before issue 19 only consecutive
/// *falling* steps counted, so jitter reset the count and such a fit ran to the 200-iteration
/// cap; counting every step below the floor instead lost fits. The unit test
/// `drift_rule_keeps_every_fit_of_the_old_rule` checks on 1200 random records (half of them
/// without a cycle) that the rule loses no fit of the old one and changes none. (The start
/// grid on every k-th sample needs at least 100 samples: with 50 it picked the wrong basin
/// on 24 of 3000 random records.)
const DRIFT_PATIENCE: usize = 15;
/// A climb to this factor above the lowest `omega T` since the path went below the floor
/// counts as recovering (restarts the count of [`DRIFT_PATIENCE`]); smaller rises are jitter.
const DRIFT_CLIMB: f64 = 2.0;
/// A climb must also exceed the lowest `omega T` by this much (a hundredth of the floor) to
/// count as recovering: a path that has fallen to `omega T ~ 1e-6` (an unstable model's
/// divergence, which no sinusoid fits) doubles and halves from step to step, and by the ratio
/// alone each doubling restarted the count, so such a fit ran to the 200-iteration cap (one
/// model of Table 1 did, 200 of the 303 iterations of a run's 13 fits).
const DRIFT_JITTER: f64 = 0.01 * DRIFT_OMEGA_T;
#[cfg(test)]
thread_local! {
    /// Iterations of the last fit on this thread (for the tests of the stop rule).
    static LAST_ITERATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    /// Trial steps the last fit on this thread evaluated after its start (for the test of the
    /// negligible-step stop).
    static LAST_TRIALS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}
/// Largest `|sigma| T` accepted (keeps `e^{sigma tau}` representable and the basis well scaled).
const MAX_SIGMA_T: f64 = 60.0;
/// Smallest `|R_ii|` of the column-normalised basis before it is called rank deficient.
const MIN_DIAG_R: f64 = 1e-9;

/// Whether the oscillation decays or grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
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
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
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

/// Samples the start grid of [`fit_damped_sinusoid`] is evaluated on (at least).
const GRID_SAMPLES: usize = 100;
/// On a uniform time grid the basis is built by complex recurrence, re-anchored by a direct
/// evaluation every this many samples (rounding stays below 1e-14 relative).
const ANCHOR_EVERY: usize = 32;
/// Points of the start grid whose costs are computed side by side ([`Problem::costs`]).
const GRID_LANES: usize = 4;
/// Segments of the basis recurrence computed side by side ([`Problem::basis`]).
const BASIS_LANES: usize = 4;

/// The variable-projection problem on scaled parameters `u = (sigma T, omega T)`.
struct Problem<'a> {
    tau: Vec<f64>,
    y: &'a [f64],
    span: f64,
    /// The sample spacing when the times are uniform (within 1e-9 of it).
    uniform_dt: Option<f64>,
    /// QR of the trend columns `[1, tau/T]` (column-scaled), which no `(sigma, omega)` moves,
    /// with `Q' y`: factored once, each solve only adds the two oscillatory columns.
    trend: Option<Householder<2>>,
    trend_norms: [f64; 2],
}

/// The linear part at one `(sigma, omega)`: the basis, its Householder QR (column-scaled),
/// the coefficients and the residual; enough to form the exact projected Jacobian.
struct LinearSolution {
    coeffs: [f64; 4],
    residual: Vec<f64>,
    cost: f64,
    /// `e^{sigma tau} cos(omega tau)` and `e^{sigma tau} sin(omega tau)`.
    ec: Vec<f64>,
    es: Vec<f64>,
    /// The QR of the two oscillatory columns on the rows after the trend's two: reflector `k`
    /// acts on rows `2 + k..` ([`Householder::reflector`]), with squared norm `osc.vv[k]`.
    osc: Householder<2>,
    /// The triangular factor of the column-scaled basis in the order `[1, tau/T, ec, es]`,
    /// and the column norms in that order.
    r: [[f64; 4]; 4],
    norms: [f64; 4],
}

/// Euclidean norm.
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Applies the Householder reflection `I - 2 v v' / vv` to `col` (of the same length as `v`).
fn reflect(v: &[f64], vv: f64, col: &mut [f64]) {
    if vv > 0.0 {
        let d: f64 = v.iter().zip(col.iter()).map(|(p, q)| p * q).sum();
        let f = 2.0 * d / vv;
        col.iter_mut().zip(v).for_each(|(c, p)| *c -= f * p);
    }
}

/// [`reflect`] of two columns by one reflector, bit for bit: each dot product is still summed
/// in index order from `-0.0` (where `Sum for f64` starts), but the two sums run in one loop.
/// A sum in index order is a chain of dependent additions, the fit's bottleneck; two
/// independent chains side by side take the time of one (issue 19).
fn reflect2(v: &[f64], vv: f64, a: &mut [f64], b: &mut [f64]) {
    if a.len() != v.len() || b.len() != v.len() {
        // (not used so: every caller passes columns as long as the reflector)
        reflect(v, vv, a);
        reflect(v, vv, b);
        return;
    }
    if vv > 0.0 {
        let (mut da, mut db) = (-0.0f64, -0.0f64);
        for ((p, x), y) in v.iter().zip(a.iter()).zip(b.iter()) {
            da += p * x;
            db += p * y;
        }
        let (fa, fb) = (2.0 * da / vv, 2.0 * db / vv);
        a.iter_mut().zip(v).for_each(|(c, p)| *c -= fa * p);
        b.iter_mut().zip(v).for_each(|(c, p)| *c -= fb * p);
    }
}

/// The basis coefficients in the order `(ec, es, 1, tau/T)` from the triangular factor `r`,
/// `Q' b` and the column norms of the scaled basis in the order `[1, tau/T, ec, es]`: back
/// substitution, then the column scaling undone.
fn coefficients(r: &[[f64; 4]; 4], qtb: [f64; 4], norms: [f64; 4]) -> [f64; 4] {
    let mut theta = [0.0; 4];
    for k in (0..4).rev() {
        let mut acc = qtb[k];
        for j in k + 1..4 {
            acc -= r[k][j] * theta[j];
        }
        theta[k] = acc / r[k][k];
    }
    let theta = [theta[2], theta[3], theta[0], theta[1]];
    let norms_osc_first = [norms[2], norms[3], norms[0], norms[1]];
    std::array::from_fn(|j| theta[j] / norms_osc_first[j])
}

/// `sum_i a_j[i] b_j[i]` for each of the `L` pairs, each summed in index order from `-0.0`
/// (as `Sum for f64` and [`reflect`] sum it), the `L` chains in one loop. The slices of one
/// call are all of one length (the shortest is used).
fn sums_of_products<const L: usize>(a: &[&[f64]; L], b: &[&[f64]; L]) -> [f64; L] {
    let n = a.iter().chain(b).map(|v| v.len()).min().unwrap_or(0);
    let a: [&[f64]; L] = std::array::from_fn(|j| &a[j][..n]);
    let b: [&[f64]; L] = std::array::from_fn(|j| &b[j][..n]);
    let mut acc = [-0.0f64; L];
    for i in 0..n {
        for j in 0..L {
            acc[j] += a[j][i] * b[j][i];
        }
    }
    acc
}

/// The Euclidean norms of two vectors, each as [`norm`] sums it, in one loop.
fn norm2(a: &[f64], b: &[f64]) -> (f64, f64) {
    if a.len() != b.len() {
        return (norm(a), norm(b));
    }
    let (mut sa, mut sb) = (-0.0f64, -0.0f64);
    for (x, y) in a.iter().zip(b) {
        sa += x * x;
        sb += y * y;
    }
    (sa.sqrt(), sb.sqrt())
}

/// Householder QR of a tall matrix with `N` columns, and `Q'` applied to a right-hand side.
/// The matrices here are narrow (2 or 4 columns), where a written-out QR costs less than
/// faer's blocked one.
struct Householder<const N: usize> {
    /// The triangular factor.
    r: [[f64; N]; N],
    /// The factored columns: reflector `k` is stored in place, on rows `start + k..` of column
    /// `k` ([`Householder::reflector`]; no copy of it is made, issue 19).
    cols: [Vec<f64>; N],
    /// The first row factored (rows before it are left as they were).
    start: usize,
    /// `vv[k]` is the squared norm of reflector `k` (0: the identity).
    vv: [f64; N],
    /// `Q' b`, whole (rows before `start` as given).
    qtb: Vec<f64>,
}

impl<const N: usize> Householder<N> {
    /// Factors `cols` (each as long as `b`, at least `N` rows); `None` when a diagonal of `R` is not
    /// above `min_diag` times the norm of its original column, or is not finite.
    fn factor(cols: [Vec<f64>; N], b: Vec<f64>, min_diag: f64) -> Option<Self> {
        let col_norms: [f64; N] =
            std::array::from_fn(|j| cols[j].iter().map(|v| v * v).sum::<f64>().sqrt());
        Self::factor_against(cols, b, 0, min_diag, col_norms)
    }

    /// [`Householder::factor`] of rows `start..` of `cols` and `b`, with the diagonal judged
    /// against `reference` norms (those of the whole columns when these rows are the trailing
    /// rows of a larger problem).
    fn factor_against(
        mut cols: [Vec<f64>; N],
        mut b: Vec<f64>,
        start: usize,
        min_diag: f64,
        col_norms: [f64; N],
    ) -> Option<Self> {
        let mut r = [[0.0; N]; N];
        let mut vv = [0.0; N];
        for k in 0..N {
            let p = start + k;
            let norm = cols[k][p..].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0 && norm >= min_diag * col_norms[k]) {
                return None;
            }
            let alpha = if cols[k][p] > 0.0 { -norm } else { norm };
            // the reflector `v` in place of the column's rows `p..` (the column is not read
            // again: `R`'s diagonal is `alpha`)
            cols[k][p] -= alpha;
            let (done, rest) = cols.split_at_mut(k + 1);
            let v = &done[k][p..];
            vv[k] = v.iter().map(|x| x * x).sum();
            r[k][k] = alpha;
            if k + 2 == N {
                // the last column and `b` side by side (the same bits as one after the other)
                reflect2(v, vv[k], &mut rest[0][p..], &mut b[p..]);
            } else {
                for col in rest.iter_mut() {
                    reflect(v, vv[k], &mut col[p..]);
                }
                reflect(v, vv[k], &mut b[p..]);
            }
            for (j, col) in rest.iter().enumerate() {
                r[k][k + 1 + j] = col[p];
            }
        }
        Some(Householder {
            r,
            cols,
            start,
            vv,
            qtb: b,
        })
    }

    /// Reflector `k` (acting on rows `start + k..`).
    fn reflector(&self, k: usize) -> &[f64] {
        &self.cols[k][self.start + k..]
    }

    /// The least-squares solution `R^-1 (Q' b)_(..N)` (back substitution).
    fn solution(&self) -> [f64; N] {
        let mut x = [0.0; N];
        for k in (0..N).rev() {
            let mut acc = self.qtb[self.start + k];
            for j in k + 1..N {
                acc -= self.r[k][j] * x[j];
            }
            x[k] = acc / self.r[k][k];
        }
        x
    }
}

impl Problem<'_> {
    fn new(tau: Vec<f64>, y: &[f64], span: f64) -> Problem<'_> {
        let m = tau.len();
        // the spacing of these samples (a decimated grid ends before `span`)
        let dt = if m > 1 {
            tau[m - 1] / (m - 1) as f64
        } else {
            0.0
        };
        let uniform = m > 1
            && dt > 0.0
            && tau
                .iter()
                .enumerate()
                .all(|(i, &t)| (t - i as f64 * dt).abs() <= 1e-9 * dt);
        let trend_cols = [
            vec![1.0; m],
            tau.iter().map(|&t| t / span).collect::<Vec<f64>>(),
        ];
        let trend_norms = [0, 1].map(|j| trend_cols[j].iter().map(|v| v * v).sum::<f64>().sqrt());
        let trend = (m >= 4 && trend_norms.iter().all(|n| n.is_finite() && *n > 0.0))
            .then(|| {
                let scaled = [0, 1].map(|j| {
                    trend_cols[j]
                        .iter()
                        .map(|v| v / trend_norms[j])
                        .collect::<Vec<f64>>()
                });
                Householder::factor_against(scaled, y.to_vec(), 0, MIN_DIAG_R, [1.0; 2])
            })
            .flatten();
        Problem {
            tau,
            y,
            span,
            uniform_dt: uniform.then_some(dt),
            trend,
            trend_norms,
        }
    }

    /// `e^{sigma tau} (cos, sin)(omega tau)` at every sample.
    fn basis(&self, sigma: f64, omega: f64, ec: &mut [f64], es: &mut [f64]) {
        let direct = |t: f64| {
            let e = (sigma * t).exp();
            let (s, c) = (omega * t).sin_cos();
            (e * c, e * s)
        };
        match self.uniform_dt {
            Some(dt) => {
                let e = (sigma * dt).exp();
                let (s, c) = (omega * dt).sin_cos();
                let (step_re, step_im) = (e * c, e * s);
                // Each segment of ANCHOR_EVERY samples starts at a direct evaluation and
                // runs the recurrence from it; the recurrence is a chain of dependent
                // multiplications, so BASIS_LANES segments run side by side (issue 19): every
                // sample gets the same operations, so the same bits, as one segment after
                // the other.
                let m = self.tau.len();
                let mut s0 = 0;
                while s0 * ANCHOR_EVERY < m {
                    let mut lanes = [(0.0, 0.0); BASIS_LANES];
                    for (j, lane) in lanes.iter_mut().enumerate() {
                        let i = (s0 + j) * ANCHOR_EVERY;
                        if i < m {
                            *lane = direct(self.tau[i]);
                            (ec[i], es[i]) = *lane;
                        }
                    }
                    for k in 1..ANCHOR_EVERY {
                        for (j, (re, im)) in lanes.iter_mut().enumerate() {
                            let i = (s0 + j) * ANCHOR_EVERY + k;
                            if i < m {
                                (*re, *im) =
                                    (*re * step_re - *im * step_im, *re * step_im + *im * step_re);
                                ec[i] = *re;
                                es[i] = *im;
                            }
                        }
                    }
                    s0 += BASIS_LANES;
                }
            }
            None => {
                for (i, &t) in self.tau.iter().enumerate() {
                    (ec[i], es[i]) = direct(t);
                }
            }
        }
    }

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
        let trend = self.trend.as_ref()?;
        let mut ec = vec![0.0; m];
        let mut es = vec![0.0; m];
        self.basis(sigma, omega, &mut ec, &mut es);
        // The oscillatory columns, scaled, through the trend's reflectors; their first two rows
        // are then R's entries beside the trend, the rest a 2-column problem of its own.
        let (n_c, n_s) = norm2(&ec, &es);
        if !(n_c.is_finite() && n_c > 0.0 && n_s.is_finite() && n_s > 0.0) {
            return None;
        }
        let mut osc = [
            ec.iter().map(|v| v / n_c).collect::<Vec<f64>>(),
            es.iter().map(|v| v / n_s).collect::<Vec<f64>>(),
        ];
        for k in 0..2 {
            let [c0, c1] = &mut osc;
            reflect2(trend.reflector(k), trend.vv[k], &mut c0[k..], &mut c1[k..]);
        }
        let mut r = [[0.0; 4]; 4];
        r[0][0] = trend.r[0][0];
        r[0][1] = trend.r[0][1];
        r[1][1] = trend.r[1][1];
        for i in 0..2 {
            r[i][2] = osc[0][i];
            r[i][3] = osc[1][i];
        }
        // the rows after the trend's two, factored in place
        let sub = Householder::factor_against(osc, trend.qtb.clone(), 2, MIN_DIAG_R, [1.0; 2])?;
        r[2][2] = sub.r[0][0];
        r[2][3] = sub.r[0][1];
        r[3][3] = sub.r[1][1];
        let qtb = [trend.qtb[0], trend.qtb[1], sub.qtb[2], sub.qtb[3]];
        let norms = [self.trend_norms[0], self.trend_norms[1], n_c, n_s];
        let ramp = |t: f64| t / self.span;
        let coeffs = coefficients(&r, qtb, norms);
        let mut residual = Vec::with_capacity(m);
        let mut cost = 0.0;
        for i in 0..m {
            let f =
                coeffs[0] * ec[i] + coeffs[1] * es[i] + coeffs[2] + coeffs[3] * ramp(self.tau[i]);
            let ri = self.y[i] - f;
            cost += ri * ri;
            residual.push(ri);
        }
        cost.is_finite().then_some(LinearSolution {
            coeffs,
            residual,
            cost,
            ec,
            es,
            osc: sub,
            r,
            norms,
        })
    }

    /// The costs [`Problem::solve`] finds at `L` points, bit for bit, with each lane's
    /// index-order sums (norms, reflections, the sub-problem's QR, the cost) run side by side
    /// with the others' instead of one solve after the other: a sum in index order is a chain
    /// of dependent additions, the fit's bottleneck, and independent chains overlap (issue
    /// 19; the start grid's points are independent). Every operation of a lane is the one
    /// `solve` makes, in the same order, so a change to `solve` must be made here too (the
    /// test `grid_costs_side_by_side_equal_the_solves_one_at_a_time` fails otherwise). A lane
    /// that `solve` would reject at any stage before the cost sends all `L` points to `solve`
    /// one at a time.
    fn costs<const L: usize>(&self, us: [[f64; 2]; L]) -> [Option<f64>; L] {
        let alone = || us.map(|u| self.solve(u).map(|s| s.cost));
        let m = self.tau.len();
        let valid = |u: &[f64; 2]| {
            u[0].is_finite() && u[1].is_finite() && u[0].abs() <= MAX_SIGMA_T && u[1] > 0.0
        };
        let Some(trend) = self.trend.as_ref() else {
            return alone();
        };
        if m < 4 || !us.iter().all(valid) {
            return alone();
        }
        let mut ec: [Vec<f64>; L] = std::array::from_fn(|_| vec![0.0; m]);
        let mut es: [Vec<f64>; L] = std::array::from_fn(|_| vec![0.0; m]);
        for j in 0..L {
            let (sigma, omega) = (us[j][0] / self.span, us[j][1] / self.span);
            self.basis(sigma, omega, &mut ec[j], &mut es[j]);
        }
        let n_c = sums_of_products(
            &ec.each_ref().map(|v| &v[..]),
            &ec.each_ref().map(|v| &v[..]),
        )
        .map(f64::sqrt);
        let n_s = sums_of_products(
            &es.each_ref().map(|v| &v[..]),
            &es.each_ref().map(|v| &v[..]),
        )
        .map(f64::sqrt);
        let good = |n: f64| n.is_finite() && n > 0.0;
        if !(n_c.iter().all(|&n| good(n)) && n_s.iter().all(|&n| good(n))) {
            return alone();
        }
        let mut c0: [Vec<f64>; L] =
            std::array::from_fn(|j| ec[j].iter().map(|v| v / n_c[j]).collect());
        let mut c1: [Vec<f64>; L] =
            std::array::from_fn(|j| es[j].iter().map(|v| v / n_s[j]).collect());
        // the trend's reflectors on both columns of every lane
        for k in 0..2 {
            let v = trend.reflector(k);
            let vv = trend.vv[k];
            if vv > 0.0 {
                let vs = [v; L];
                let d0 = sums_of_products(&vs, &c0.each_ref().map(|c| &c[k..]));
                let d1 = sums_of_products(&vs, &c1.each_ref().map(|c| &c[k..]));
                for j in 0..L {
                    let (f0, f1) = (2.0 * d0[j] / vv, 2.0 * d1[j] / vv);
                    c0[j][k..].iter_mut().zip(v).for_each(|(c, p)| *c -= f0 * p);
                    c1[j][k..].iter_mut().zip(v).for_each(|(c, p)| *c -= f1 * p);
                }
            }
        }
        let mut r = [[[0.0; 4]; 4]; L];
        for j in 0..L {
            r[j][0][0] = trend.r[0][0];
            r[j][0][1] = trend.r[0][1];
            r[j][1][1] = trend.r[1][1];
            for i in 0..2 {
                r[j][i][2] = c0[j][i];
                r[j][i][3] = c1[j][i];
            }
        }
        // `Householder::factor_against` of rows 2.. of (c0, c1) against `Q' b` of the trend,
        // with reference norms 1, lane by lane side by side
        let mut b: [Vec<f64>; L] = std::array::from_fn(|_| trend.qtb.clone());
        for k in 0..2 {
            let p = 2 + k;
            let norm = {
                let cols: [&[f64]; L] =
                    std::array::from_fn(|j| if k == 0 { &c0[j][p..] } else { &c1[j][p..] });
                sums_of_products(&cols, &cols).map(f64::sqrt)
            };
            if !norm
                .iter()
                .all(|&n| n.is_finite() && n > 0.0 && n >= MIN_DIAG_R * 1.0)
            {
                return alone();
            }
            let mut vv = [0.0; L];
            for j in 0..L {
                let c = if k == 0 { &mut c0[j] } else { &mut c1[j] };
                let alpha = if c[p] > 0.0 { -norm[j] } else { norm[j] };
                c[p] -= alpha;
                r[j][2 + k][2 + k] = alpha;
            }
            {
                let cols: [&[f64]; L] =
                    std::array::from_fn(|j| if k == 0 { &c0[j][p..] } else { &c1[j][p..] });
                let sq = sums_of_products(&cols, &cols);
                vv.copy_from_slice(&sq);
            }
            if k == 0 {
                // reflector 0 of each lane on its second column and its b
                let vs: [&[f64]; L] = std::array::from_fn(|j| &c0[j][p..]);
                let d1 = sums_of_products(&vs, &c1.each_ref().map(|c| &c[p..]));
                let db = sums_of_products(&vs, &b.each_ref().map(|c| &c[p..]));
                for j in 0..L {
                    if vv[j] > 0.0 {
                        let (f1, fb) = (2.0 * d1[j] / vv[j], 2.0 * db[j] / vv[j]);
                        let v = &c0[j][p..];
                        c1[j][p..].iter_mut().zip(v).for_each(|(c, q)| *c -= f1 * q);
                        b[j][p..].iter_mut().zip(v).for_each(|(c, q)| *c -= fb * q);
                    }
                }
                for j in 0..L {
                    r[j][2][3] = c1[j][p];
                }
            } else {
                let vs: [&[f64]; L] = std::array::from_fn(|j| &c1[j][p..]);
                let db = sums_of_products(&vs, &b.each_ref().map(|c| &c[p..]));
                for j in 0..L {
                    if vv[j] > 0.0 {
                        let fb = 2.0 * db[j] / vv[j];
                        let v = &c1[j][p..];
                        b[j][p..].iter_mut().zip(v).for_each(|(c, q)| *c -= fb * q);
                    }
                }
            }
        }
        let coeffs: [[f64; 4]; L] = std::array::from_fn(|j| {
            let qtb = [trend.qtb[0], trend.qtb[1], b[j][2], b[j][3]];
            let norms = [self.trend_norms[0], self.trend_norms[1], n_c[j], n_s[j]];
            coefficients(&r[j], qtb, norms)
        });
        // the cost, as `solve` sums it (from 0.0, in index order), lanes side by side
        let mut cost = [0.0; L];
        let ramp = |t: f64| t / self.span;
        for i in 0..m {
            let g = ramp(self.tau[i]);
            for j in 0..L {
                let c = &coeffs[j];
                let f = c[0] * ec[j][i] + c[1] * es[j][i] + c[2] + c[3] * g;
                let ri = self.y[i] - f;
                cost[j] += ri * ri;
            }
        }
        cost.map(|c| c.is_finite().then_some(c))
    }

    /// The exact Jacobian of the projected residual with respect to `u` (Golub and Pereyra):
    /// `dr/du_k = -(P dPhi_k c + (Phi^+)' dPhi_k' r)`, `P` the projector onto the complement of
    /// the basis `Phi`, formed with the Householder factors of the solution (no new basis).
    fn jacobian(&self, sol: &LinearSolution) -> [Vec<f64>; 2] {
        let m = self.tau.len();
        let [c0, c1, _, _] = sol.coeffs;
        let r = &sol.residual;
        let Some(trend) = self.trend.as_ref() else {
            return [vec![f64::NAN; m], vec![f64::NAN; m]];
        };
        // w_k = (dPhi/du_k) c and z_k = (dPhi/du_k)' r (only the two oscillatory columns
        // move), both k in one pass: each of the four sums of z still runs in index order
        // from 0, the chains side by side.
        let mut cols: [Vec<f64>; 2] = [vec![0.0; m], vec![0.0; m]];
        let mut zs = [[0.0; 4]; 2];
        {
            let [w0, w1] = &mut cols;
            for i in 0..m {
                let g = self.tau[i] / self.span;
                let (ec, es) = (sol.ec[i], sol.es[i]);
                // z in the column order of R: [1, tau/T, ec, es]
                w0[i] = g * (c0 * ec + c1 * es);
                zs[0][2] += g * ec * r[i];
                zs[0][3] += g * es * r[i];
                w1[i] = g * (c1 * ec - c0 * es);
                zs[1][2] -= g * es * r[i];
                zs[1][3] += g * ec * r[i];
            }
        }
        // y_k = R^{-T} D^{-1} z_k (forward substitution).
        let ys = zs.map(|z| {
            let mut y = [0.0; 4];
            for j in 0..4 {
                let mut acc = z[j] / sol.norms[j];
                for i in 0..j {
                    acc -= sol.r[i][j] * y[i];
                }
                y[j] = acc / sol.r[j][j];
            }
            y
        });
        // Q_full [y; (Q_full' w)_(4..)] = P w + Q y: the trend's reflectors, then the
        // oscillatory columns' (on the rows after the trend's two), and back; the two columns
        // side by side (`reflect2`, the same bits as one column after the other).
        let [w0, w1] = &mut cols;
        for j in 0..2 {
            reflect2(trend.reflector(j), trend.vv[j], &mut w0[j..], &mut w1[j..]);
        }
        for j in 0..2 {
            let (v, vv) = (sol.osc.reflector(j), sol.osc.vv[j]);
            reflect2(v, vv, &mut w0[2 + j..], &mut w1[2 + j..]);
        }
        w0[..4].copy_from_slice(&ys[0]);
        w1[..4].copy_from_slice(&ys[1]);
        for j in (0..2).rev() {
            let (v, vv) = (sol.osc.reflector(j), sol.osc.vv[j]);
            reflect2(v, vv, &mut w0[2 + j..], &mut w1[2 + j..]);
        }
        for j in (0..2).rev() {
            reflect2(trend.reflector(j), trend.vv[j], &mut w0[j..], &mut w1[j..]);
        }
        for w in cols.iter_mut() {
            w.iter_mut().for_each(|v| *v = -*v);
        }
        cols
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
    // A plan depends only on the length: one planner for the process plans each length once.
    static PLANNER: std::sync::LazyLock<std::sync::Mutex<RealFftPlanner<f64>>> =
        std::sync::LazyLock::new(|| std::sync::Mutex::new(RealFftPlanner::new()));
    let fft = PLANNER
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .plan_fft_forward(nfft);
    let mut input = fft.make_input_vec();
    hann_window(m, |window| {
        for ((slot, &v), &w) in input.iter_mut().zip(d).zip(window) {
            *slot = v * w;
        }
    });
    let mut spec = fft.make_output_vec();
    fft.process(&mut input, &mut spec).ok()?;
    let df = 1.0 / (nfft as f64 * dt);
    let kmin = ((0.5 / span) / df).ceil().max(1.0) as usize;
    if kmin + 2 >= spec.len() {
        return None;
    }
    let kmax = largest_magnitude(&spec[..spec.len() - 1], kmin)?;
    let mag = |k: usize| spec[k].norm();
    let mut k = kmax as f64;
    if kmax > kmin {
        let (a, b, c) = (
            mag(kmax - 1).max(1e-300).ln(),
            mag(kmax).max(1e-300).ln(),
            mag(kmax + 1).max(1e-300).ln(),
        );
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            k += (0.5 * (a - c) / den).clamp(-0.5, 0.5);
        }
    }
    let w = 2.0 * std::f64::consts::PI * k * df;
    (w.is_finite() && w > 0.0).then_some(w)
}

/// The index (from `skip` on) of the largest `|z|` of `spec`, the last of equals, as
/// `max_by(total_cmp)` over every `z.norm()` finds it, with `hypot` on a few bins instead of
/// all of them (issue 19: it was a twentieth of a fit). `|z|^2` finds the largest modulus up
/// to rounding; every bin whose rounded `|z|` can equal the largest one has a `|z|^2` within
/// a few ulp of the largest `|z|^2`, so a margin of 1e-12 of it keeps them all, and the
/// `norm()`s of those are compared exactly as before. A NaN `|z|^2` falls back to every bin.
fn largest_magnitude(spec: &[realfft::num_complex::Complex<f64>], skip: usize) -> Option<usize> {
    let by_norm = || {
        spec.iter()
            .enumerate()
            .skip(skip)
            .map(|(k, z)| (k, z.norm()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    };
    let largest = spec
        .iter()
        .skip(skip)
        .map(|z| z.norm_sqr())
        .fold(0.0f64, |a, v| if v > a || v.is_nan() { v } else { a });
    if !largest.is_finite() {
        return by_norm();
    }
    let floor = largest * (1.0 - 1e-12);
    spec.iter()
        .enumerate()
        .skip(skip)
        .filter(|(_, z)| z.norm_sqr() >= floor)
        .map(|(k, z)| (k, z.norm()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
        .or_else(by_norm)
}

/// Calls `f` with the Hann window `0.5 - 0.5 cos(2 pi i / (m - 1))`, `i = 0..m`, kept per
/// thread for the last length asked (the fits of a campaign are all of one length).
fn hann_window<R>(m: usize, f: impl FnOnce(&[f64]) -> R) -> R {
    thread_local! {
        static WINDOW: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    WINDOW.with_borrow_mut(|w| {
        if w.len() != m {
            w.clear();
            w.extend((0..m).map(|i| {
                0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (m - 1) as f64).cos()
            }));
        }
        f(w)
    })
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
    fit_with(t_s, y, DriftRule::SinceAboveFloor)
}

/// When a path below the drift floor counts as having left the oscillations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DriftRule {
    /// [`DRIFT_PATIENCE`] accepted steps below the floor since it last stood above it.
    SinceAboveFloor,
    /// The rule before issue 19: that many consecutive steps below the floor and falling
    /// (kept to test that the new rule loses no fit of the old one).
    #[cfg(test)]
    ConsecutiveFalling,
}

fn fit_with(t_s: &[f64], y: &[f64], rule: DriftRule) -> Result<SinusoidFit, ValidationError> {
    #[cfg(test)]
    LAST_ITERATIONS.set(0);
    #[cfg(test)]
    LAST_TRIALS.set(0);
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
    let coarse = Problem::new(tau.iter().step_by(k).copied().collect(), &coarse_y, span);
    let problem = Problem::new(tau, y, span);
    // Damping ratios down to -0.7 when the signal grows (its last third's mean square above its
    // first third's): an oscillation growing faster than the other points (damping ratios
    // below about -0.2; an unstable phugoid's time to double amplitude is one of Part 60's
    // figures) is otherwise started in a slow drift's basin and ends "no cycle". A decaying
    // signal never starts there, and keeps its 48 points in their order.
    let third = m / 3;
    let mean_square = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64;
    let growing = mean_square(&d[m - third..]) > mean_square(&d[..third]);
    let zetas: &[f64] = if growing {
        &[
            -0.7, -0.5, -0.3, -0.15, -0.05, 0.0, 0.05, 0.15, 0.3, 0.5, 0.7,
        ]
    } else {
        &[-0.15, -0.05, 0.0, 0.05, 0.15, 0.3, 0.5, 0.7]
    };
    let points: Vec<[f64; 2]> = candidates
        .iter()
        .flat_map(|&w| {
            zetas.iter().map(move |&z| {
                let sigma = -z * w / (1.0f64 - z * z).sqrt();
                [sigma * span, w * span]
            })
        })
        .collect();
    // the grid's points GRID_LANES at a time (`Problem::costs`), compared in grid order
    let mut best: Option<([f64; 2], f64)> = None;
    for chunk in points.chunks(GRID_LANES) {
        let costs: Vec<Option<f64>> = match <[[f64; 2]; GRID_LANES]>::try_from(chunk) {
            Ok(us) => coarse.costs(us).to_vec(),
            Err(_) => chunk
                .iter()
                .map(|&u| coarse.solve(u).map(|s| s.cost))
                .collect(),
        };
        for (&u, cost) in chunk.iter().zip(costs) {
            if let Some(cost) = cost {
                if best.is_none_or(|(_, c)| cost < c) {
                    best = Some((u, cost));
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
    let mut drifting = 0;
    // the lowest `omega T` since the path last stood above the floor
    let mut low = f64::INFINITY;
    for it in 0..200 {
        iterations = it + 1;
        let jac = problem.jacobian(&sol);
        // J = Q [R; 0] once per iteration; each damping then solves the 4 x 2 problem
        // [R; sqrt(lambda) D] x ~ [Q' (-r); 0] (More's form of Levenberg-Marquardt, by QR).
        let dnorm = [0, 1].map(|k| jac[k].iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300));
        let minus_r: Vec<f64> = sol.residual.iter().map(|v| -v).collect();
        let Some(jqr) = Householder::factor(jac, minus_r, 0.0) else {
            break;
        };
        let (rj, qtb) = (jqr.r, &jqr.qtb);
        debug_assert_eq!(jqr.start, 0);
        let mut accepted = None;
        let mut converged = false;
        while lambda < 1e16 {
            let sl = lambda.sqrt();
            let cols = [
                vec![rj[0][0], 0.0, sl * dnorm[0], 0.0],
                vec![rj[0][1], rj[1][1], 0.0, sl * dnorm[1]],
            ];
            let Some(damped) = Householder::factor(cols, vec![qtb[0], qtb[1], 0.0, 0.0], 0.0)
            else {
                break;
            };
            let step = damped.solution();
            // A step below the stop rule's size, or one whose predicted reduction of the cost
            // is below the gain rule's 1e-15 of it, is convergence whether or not it lowers
            // the cost: at the optimum the cost changes by rounding alone, and raising the
            // damping until such a step was accepted took 7 to 16 extra solves per fit of
            // Table 1's models (and up to 30 before the damping cap; issue 19). The predicted
            // reduction is the linear model's, `|Q'(-r)|^2 - |Q'(-r) - R step|^2` over the
            // two rows of `R`; at a converged fit it is 1e-17 to 1e-19 of the cost, one
            // iteration earlier 1e-11 to 1e-13.
            let rs = [rj[0][0] * step[0] + rj[0][1] * step[1], rj[1][1] * step[1]];
            let predicted = qtb[0] * qtb[0] + qtb[1] * qtb[1]
                - (qtb[0] - rs[0]).powi(2)
                - (qtb[1] - rs[1]).powi(2);
            if negligible_step(step, u) || predicted <= 1e-15 * sol.cost {
                converged = true;
                break;
            }
            let trial = [u[0] + step[0], u[1] + step[1]];
            #[cfg(test)]
            LAST_TRIALS.set(LAST_TRIALS.get() + 1);
            match problem.solve(trial) {
                Some(s) if s.cost < sol.cost => {
                    accepted = Some((trial, s, step));
                    lambda = (lambda / 3.0).max(1e-12);
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if converged {
            break;
        }
        let Some((trial, s, step)) = accepted else {
            break;
        };
        let gain = sol.cost - s.cost;
        let small_step = negligible_step(step, u);
        // Drifting: below the floor and not climbing back (see DRIFT_PATIENCE).
        if trial[1] >= DRIFT_OMEGA_T {
            low = f64::INFINITY;
        }
        let counts = match rule {
            DriftRule::SinceAboveFloor => {
                low = low.min(trial[1]);
                trial[1] < DRIFT_OMEGA_T && trial[1] < DRIFT_CLIMB * low + DRIFT_JITTER
            }
            #[cfg(test)]
            DriftRule::ConsecutiveFalling => trial[1] < DRIFT_OMEGA_T && trial[1] < u[1],
        };
        drifting = if counts { drifting + 1 } else { 0 };
        u = trial;
        sol = s;
        if drifting >= DRIFT_PATIENCE {
            // The fit has left the oscillations for good: below a tenth of a cycle per record
            // a sinusoid is a polynomial, and the cycle check below rejects it.
            break;
        }
        if small_step || gain <= 1e-15 * sol.cost.max(f64::MIN_POSITIVE) {
            break;
        }
    }
    #[cfg(test)]
    LAST_ITERATIONS.set(iterations);
    let (sigma, omega) = (u[0] / span, u[1] / span);
    let cycles = omega * span / (2.0 * std::f64::consts::PI);
    if u[1] < DRIFT_OMEGA_T {
        return Err(no_osc(format!(
            "no cycle: the fitted period runs beyond ten times the record ({span:.3} s)"
        )));
    }
    if cycles < MIN_CYCLES {
        return Err(no_osc(format!(
            "no cycle: the fitted period {:.3} s is longer than the record {span:.3} s",
            2.0 * std::f64::consts::PI / omega
        )));
    }
    let residual_rms = (sol.cost / m as f64).sqrt();
    let [a, b, c0, c1s] = sol.coeffs;
    let oscillation_rms = (sol
        .ec
        .iter()
        .zip(&sol.es)
        .map(|(ec, es)| {
            let v = a * ec + b * es;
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
    let jac = problem.jacobian(&sol);
    if let Some(Householder { r, .. }) = Householder::factor(jac, vec![0.0; m], 0.0) {
        if r[0][0].abs() > 0.0 && r[1][1].abs() > 0.0 {
            // (J'J)^-1 = R^-1 R^-T with R^-1 of the 2 x 2 triangle.
            let (i00, i11) = (1.0 / r[0][0], 1.0 / r[1][1]);
            let i01 = -r[0][1] * i00 * i11;
            let k = s2 / (span * span);
            var_s = (i00 * i00 + i01 * i01) * k;
            var_w = i11 * i11 * k;
            cov_sw = i01 * i11 * k;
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

/// The stop rule's step size: below `1e-12 (1 + |u|)` in both scaled parameters.
fn negligible_step(step: [f64; 2], u: [f64; 2]) -> bool {
    step[0].abs() < 1e-12 * (1.0 + u[0].abs()) && step[1].abs() < 1e-12 * (1.0 + u[1].abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(m: usize, dt: f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..m).map(|i| i as f64 * dt).collect();
        let y = t
            .iter()
            .map(|&t| {
                (-0.03 * t).exp() * (0.4 * (0.16 * t).cos() - 0.7 * (0.16 * t).sin())
                    + 0.1
                    + 0.002 * t
                    + 0.01 * (3.1 * t).sin()
            })
            .collect();
        (t, y)
    }

    #[test]
    fn exact_projected_jacobian_equals_central_differences() {
        let (t, y) = record(300, 0.2);
        let span = t[t.len() - 1];
        // the same problem on a uniform grid (recurrence) and on a jittered copy (direct)
        let jittered: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, &v)| v + if i % 2 == 1 { 1e-4 } else { 0.0 })
            .collect();
        for tau in [t.clone(), jittered] {
            let p = Problem::new(tau, &y, span);
            let u = [-0.02 * span, 0.17 * span];
            let sol = p.solve(u).unwrap();
            let jac = p.jacobian(&sol);
            for k in 0..2 {
                let h = 1e-6 * u[k].abs();
                let (mut up, mut um) = (u, u);
                up[k] += h;
                um[k] -= h;
                let (rp, rm) = (p.solve(up).unwrap(), p.solve(um).unwrap());
                let scale = jac[k].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for i in 0..y.len() {
                    let fd = (rp.residual[i] - rm.residual[i]) / (2.0 * h);
                    assert!(
                        (fd - jac[k][i]).abs() < 1e-6 * scale,
                        "u_{k}, sample {i}: {fd} vs {}",
                        jac[k][i]
                    );
                }
            }
        }
    }

    /// Random records that oscillate (noisy, and noise-free heavily damped ones whose path can
    /// dip below the drift floor and climb back) and records that do not (sums of two
    /// exponentials, with and without noise).
    fn drift_records() -> Vec<(Vec<f64>, Vec<f64>)> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(19);
        let mut out = Vec::new();
        for i in 0..1200 {
            let m = 400;
            let span: f64 = rng.random_range(30.0..150.0);
            let dt = span / (m - 1) as f64;
            let t: Vec<f64> = (0..m).map(|k| k as f64 * dt).collect();
            let noise = [0.0, 0.0, 0.01, 0.05][i % 4];
            let (c0, c1) = (rng.random_range(-1.0..1.0), rng.random_range(-0.02..0.02));
            let y: Vec<f64> = if i % 6 == 5 {
                // an unstable model's divergence: a growing exponential (up to e^25 over the
                // record) and a slower one, no cycle
                let (r1, r2) = (
                    rng.random_range(1.0..25.0) / span,
                    rng.random_range(-2.0..2.0) / span,
                );
                let (a1, a2) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                t.iter()
                    .map(|&x| a1 * (r1 * x).exp() + a2 * (r2 * x).exp() + c0 + c1 * x)
                    .collect()
            } else if i % 3 == 2 {
                let (r1, r2) = (
                    rng.random_range(0.2..8.0) / span,
                    rng.random_range(0.2..8.0) / span,
                );
                let (a1, a2) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                t.iter()
                    .map(|&x| a1 * (-r1 * x).exp() + a2 * (-r2 * x).exp() + c0 + c1 * x)
                    .collect()
            } else {
                let cycles: f64 = rng.random_range(0.8..5.0);
                let w = 2.0 * std::f64::consts::PI * cycles / span;
                let zeta: f64 = rng.random_range(-0.1f64..0.9);
                let sigma = -zeta * w / (1.0 - zeta * zeta).sqrt();
                let ph: f64 = rng.random_range(0.0..6.3);
                t.iter()
                    .map(|&x| (sigma * x).exp() * (w * x + ph).cos() + c0 + c1 * x)
                    .collect()
            };
            let y = y
                .into_iter()
                .map(|v| v + noise * rng.sample::<f64, _>(rand_distr::StandardNormal))
                .collect();
            out.push((t, y));
        }
        out
    }

    /// `largest_magnitude` against the search it replaced, `max_by(total_cmp)` over every
    /// `z.norm()`: random spectra, spectra with exact ties of `|z|` (swapped and negated
    /// parts, the last of equals must win), near ties a few ulp apart, and NaN and
    /// overflowing `|z|^2` (the fallbacks).
    #[test]
    fn the_largest_magnitude_is_the_bin_every_norm_would_pick() {
        use rand::{RngExt, SeedableRng};
        use realfft::num_complex::Complex;
        let old = |spec: &[Complex<f64>], skip: usize| {
            spec.iter()
                .enumerate()
                .skip(skip)
                .max_by(|a, b| a.1.norm().total_cmp(&b.1.norm()))
                .map(|(k, _)| k)
        };
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1919);
        let mut cases = 0;
        for trial in 0..3000 {
            let n = rng.random_range(3..300);
            let mut spec: Vec<Complex<f64>> = (0..n)
                .map(|_| Complex::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)))
                .collect();
            let peak = rng.random_range(0..n);
            let z = Complex::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            spec[peak] = z;
            match trial % 6 {
                // exact ties of |z| at other bins
                1 => {
                    let other = rng.random_range(0..n);
                    spec[other] = Complex::new(z.im, -z.re);
                }
                2 => {
                    for k in 0..n {
                        if k % 3 == 0 {
                            spec[k] = Complex::new(-z.re, z.im);
                        }
                    }
                }
                // near ties, a few ulp of the real part apart
                3 => {
                    let other = rng.random_range(0..n);
                    let ulps = rng.random_range(-4i64..=4);
                    let re = f64::from_bits((z.re.to_bits() as i64 + ulps) as u64);
                    spec[other] = Complex::new(re, z.im);
                }
                4 => spec[rng.random_range(0..n)] = Complex::new(f64::NAN, 0.0),
                5 => spec[rng.random_range(0..n)] = Complex::new(3e200, -2e200),
                _ => {}
            }
            let skip = rng.random_range(0..n);
            assert_eq!(
                largest_magnitude(&spec, skip),
                old(&spec, skip),
                "trial {trial}"
            );
            cases += 1;
        }
        assert_eq!(cases, 3000);
    }

    /// Growing oscillations are fitted: damping ratios -0.2 to -0.6, periods of 20 to 60 s and
    /// four phases each, over 135 s, up to a growth of 1e10 over the record (72 records; one
    /// output-error model of Table 1 has a phugoid of damping ratio -0.63 and period 38 s, a
    /// growth of 1e7 over its fit). With the start grid's damping ratios from -0.15 up, 23 of
    /// them ended "no cycle" or in another basin: the grid's points were all far below the
    /// growth, so its best point lay in the basin of a slow drift.
    #[test]
    fn strongly_growing_oscillations_are_fitted() {
        let t: Vec<f64> = (0..1351).map(|k| k as f64 * 0.1).collect();
        let mut cases = 0;
        for zeta in [-0.2, -0.3, -0.4, -0.5, -0.6] {
            for period in [20.0, 30.0, 45.0, 60.0] {
                for phase in [0.0, 0.7, 1.9, 3.0] {
                    let w: f64 = 2.0 * std::f64::consts::PI / period;
                    let sigma = -zeta * w / (1.0f64 - zeta * zeta).sqrt();
                    let y: Vec<f64> = t
                        .iter()
                        .map(|&t| 0.3 * (sigma * t).exp() * (w * t + phase).cos() + 0.01 * t)
                        .collect();
                    if sigma * t[t.len() - 1] > 10.0 * std::f64::consts::LN_10 {
                        continue; // beyond a growth of 1e10 over the record
                    }
                    let fit = fit_damped_sinusoid(&t, &y).unwrap_or_else(|e| {
                        panic!("zeta {zeta}, period {period}, phase {phase}: {e}")
                    });
                    assert!(
                        (fit.omega_rad_s - w).abs() < 1e-9 * w
                            && (fit.sigma_per_s - sigma).abs() < 1e-9 * sigma,
                        "zeta {zeta}, period {period}, phase {phase}: {fit:?}"
                    );
                    assert_eq!(fit.amplitude_change, AmplitudeChange::Doubling);
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 72);
    }

    #[test]
    fn drift_rule_keeps_every_fit_of_the_old_rule() {
        let (mut fits, mut rejected) = (0, 0);
        let (mut old_iterations, mut new_iterations) = (0, 0);
        for (i, (t, y)) in drift_records().iter().enumerate() {
            let old = fit_with(t, y, DriftRule::ConsecutiveFalling);
            old_iterations += LAST_ITERATIONS.get();
            let new = fit_with(t, y, DriftRule::SinceAboveFloor);
            new_iterations += LAST_ITERATIONS.get();
            match (&old, &new) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a, b, "record {i}");
                    fits += 1;
                }
                (Ok(a), Err(e)) => {
                    panic!("record {i}: the old rule fitted {a:?}, the new one: {e}")
                }
                (Err(_), Ok(b)) => panic!("record {i}: only the new rule fitted {b:?}"),
                (Err(_), Err(_)) => rejected += 1,
            }
        }
        // what the new rule saves is measured by the `validate` bench; here only that it loses
        // nothing, on enough records of both kinds
        assert!(
            fits > 500 && rejected > 200,
            "{fits} fits, {rejected} rejected"
        );
        eprintln!("{fits} fits, {rejected} rejected; iterations: old rule {old_iterations}, new {new_iterations}");
        assert!(new_iterations < old_iterations);
    }

    #[test]
    fn a_diverging_record_without_a_cycle_is_rejected_well_before_the_iteration_cap() {
        let mut worst = 0;
        for (i, (t, y)) in drift_records().iter().enumerate().skip(5).step_by(6) {
            let fit = fit_with(t, y, DriftRule::SinceAboveFloor);
            assert!(fit.is_err(), "record {i}: {fit:?}");
            worst = worst.max(LAST_ITERATIONS.get());
        }
        // the patience after reaching the floor, plus the descent to it
        assert!(worst <= 60, "{worst} iterations");
    }

    #[test]
    fn a_converged_fit_stops_at_its_negligible_step_instead_of_raising_the_damping() {
        // Before issue 19 a converged fit raised the damping until a rounding-level step was
        // accepted: 7 to 16 trial solves more than its accepted steps (17 trials for 5
        // iterations on the second record with the step-size rule alone). Now a negligible
        // step, or one whose predicted gain is below rounding, ends the fit before it is
        // evaluated: trials are at most the accepted steps plus a couple of damping raises.
        for (m, dt) in [(300, 0.2), (400, 0.5), (1000, 0.05)] {
            let (t, y) = record(m, dt);
            let fit = fit_damped_sinusoid(&t, &y).unwrap();
            let (iterations, trials) = (LAST_ITERATIONS.get(), LAST_TRIALS.get());
            assert!(
                trials <= iterations + 3,
                "{m} samples: {trials} trials, {iterations} iterations"
            );
            // and the fit is the record's: 0.16 rad/s, sigma -0.03 1/s
            assert!((fit.omega_rad_s - 0.16).abs() < 2e-3, "{}", fit.omega_rad_s);
            assert!((fit.sigma_per_s + 0.03).abs() < 2e-3, "{}", fit.sigma_per_s);
        }
    }

    /// [`reflect2`] is [`reflect`] of each column, bit for bit.
    #[test]
    fn two_reflections_side_by_side_equal_one_after_the_other() {
        let v: Vec<f64> = (0..37)
            .map(|i| ((i * 7919) % 101) as f64 / 13.0 - 3.0)
            .collect();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        let a0: Vec<f64> = (0..37).map(|i| (i as f64 * 0.37).sin()).collect();
        let b0: Vec<f64> = (0..37).map(|i| (i as f64 * 1.3).cos() * 1e-3).collect();
        let (mut a1, mut b1) = (a0.clone(), b0.clone());
        reflect(&v, vv, &mut a1);
        reflect(&v, vv, &mut b1);
        let (mut a2, mut b2) = (a0.clone(), b0.clone());
        reflect2(&v, vv, &mut a2, &mut b2);
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a1), bits(&a2));
        assert_eq!(bits(&b1), bits(&b2));
        assert_ne!(bits(&a1), bits(&a0), "the reflection moved the column");
        let (n1, n2) = norm2(&a0, &b0);
        assert_eq!(
            (n1.to_bits(), n2.to_bits()),
            (norm(&a0).to_bits(), norm(&b0).to_bits())
        );
    }

    #[test]
    fn recurrence_basis_equals_the_direct_one() {
        let (t, y) = record(1000, 0.05);
        let span = t[t.len() - 1];
        let p = Problem::new(t.clone(), &y, span);
        assert!(p.uniform_dt.is_some());
        // the start grid's every-k-th samples end before the span, and are uniform too
        let coarse: Vec<f64> = t.iter().step_by(3).copied().collect();
        let cy: Vec<f64> = y.iter().step_by(3).copied().collect();
        assert!(Problem::new(coarse, &cy, span).uniform_dt.is_some());
        let (mut ec, mut es) = (vec![0.0; t.len()], vec![0.0; t.len()]);
        p.basis(-0.05, 0.9, &mut ec, &mut es);
        for (i, &ti) in t.iter().enumerate() {
            let e = (-0.05 * ti).exp();
            assert!((ec[i] - e * (0.9 * ti).cos()).abs() < 1e-14);
            assert!((es[i] - e * (0.9 * ti).sin()).abs() < 1e-14);
        }
    }

    /// The start grid's costs side by side are `solve`'s, bit for bit, at random points of
    /// random records (uniform and not, with invalid points and points whose basis
    /// overflows or degenerates among them), for two and four lanes.
    #[test]
    fn grid_costs_side_by_side_equal_the_solves_one_at_a_time() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(4);
        let bits = |c: Option<f64>| c.map(f64::to_bits);
        let mut compared = 0;
        let mut some = 0;
        for trial in 0..300 {
            let m = rng.random_range(4..160);
            let (mut t, y) = record(m, rng.random_range(0.05..1.0));
            if trial % 3 == 0 {
                // not uniform: a jittered grid
                for (i, v) in t.iter_mut().enumerate().skip(1) {
                    *v += 1e-3 * (i as f64).sin();
                }
            }
            let span = t[m - 1] - t[0];
            let tau: Vec<f64> = t.iter().map(|v| v - t[0]).collect();
            let p = Problem::new(tau, &y, span);
            let point = |rng: &mut rand::rngs::Xoshiro256PlusPlus| match rng.random_range(0..20) {
                0 => [f64::NAN, 3.0],
                1 => [70.0, 3.0],
                2 => [0.0, -1.0],
                3 => [0.0, 1e-300],
                _ => [rng.random_range(-40.0..40.0), rng.random_range(0.1..80.0)],
            };
            let us2 = [point(&mut rng), point(&mut rng)];
            let us4 = [
                point(&mut rng),
                point(&mut rng),
                point(&mut rng),
                point(&mut rng),
            ];
            let got2 = p.costs(us2);
            let got4 = p.costs(us4);
            for (u, c) in us2.iter().zip(got2).chain(us4.iter().zip(got4)) {
                let want = p.solve(*u).map(|s| s.cost);
                assert_eq!(bits(c), bits(want), "trial {trial}, m {m}, u {u:?}");
                compared += 1;
                some += usize::from(want.is_some());
            }
        }
        assert_eq!(compared, 1800);
        // most points give a cost, some do not
        assert!(some > 900 && some < 1800, "{some}");
    }

    /// The basis segments side by side give the bits of the recurrence run one segment after
    /// the other (the loop before issue 19), at lengths around the segment and lane sizes.
    #[test]
    fn basis_segments_side_by_side_equal_one_after_the_other() {
        for m in [4, 31, 32, 33, 100, 127, 128, 129, 400, 1000] {
            let (t, y) = record(m, 0.05);
            let span = t[m - 1];
            let p = Problem::new(t.clone(), &y, span);
            let dt = p.uniform_dt.unwrap();
            for (sigma, omega) in [(-0.05, 0.9), (0.2, 3.0), (0.0, 0.16)] {
                let (mut ec, mut es) = (vec![0.0; m], vec![0.0; m]);
                p.basis(sigma, omega, &mut ec, &mut es);
                let direct = |t: f64| {
                    let e = (sigma * t).exp();
                    let (s, c) = (omega * t).sin_cos();
                    (e * c, e * s)
                };
                let e = (sigma * dt).exp();
                let (s, c) = (omega * dt).sin_cos();
                let (step_re, step_im) = (e * c, e * s);
                let (mut re, mut im) = (1.0, 0.0);
                for (i, &ti) in t.iter().enumerate() {
                    if i % ANCHOR_EVERY == 0 {
                        (re, im) = direct(ti);
                    } else {
                        (re, im) = (re * step_re - im * step_im, re * step_im + im * step_re);
                    }
                    assert_eq!(ec[i].to_bits(), re.to_bits(), "m {m}, sample {i}");
                    assert_eq!(es[i].to_bits(), im.to_bits(), "m {m}, sample {i}");
                }
            }
        }
    }
}
