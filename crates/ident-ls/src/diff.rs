//! Smoothed numerical differentiation (Savitzky-Golay local polynomial fits).
//!
//! Each sample's derivative is the slope, at that sample, of a polynomial of degree
//! [`Differentiation::poly_order`] fitted by least squares to the `2m + 1` samples around it,
//! `m = round(half_window_s / dt)` (at least 1). The first and last `m` samples use the
//! first / last `2m + 1` samples with the polynomial's slope evaluated off-centre (one-sided,
//! less accurate and noisier than the interior).
//!
//! The interior filter is linear-phase; its gain relative to an ideal differentiator,
//! `|H(w)| / w`, is 1 at low frequency and falls to `1/sqrt(2)` (-3 dB) at the cut-off
//! [`Differentiation::cutoff_rad_s`]. For the quadratic (or linear) fit the low-frequency
//! gain error is `1 - |H|/w = (w dt)^2 (3m^2 + 3m - 1) / 30 + O(w^4)`, and in the continuous
//! limit `|H|/w = 3 (sin x - x cos x) / x^3` with `x = w m dt`, so the cut-off is close to
//! `1.81 / (m dt)` rad/s.
//!
//! The [`Default`] (quadratic fit, `half_window_s = 0.05`) gives
//! * at 20 Hz (m = 1, the central difference): cut-off 27.8 rad/s, gain error 1.0 % at
//!   5 rad/s, 4.1 % at 10 rad/s;
//! * at 25 Hz (m = 1, 3 points, the central difference): cut-off 34.8 rad/s (5.5 Hz), gain
//!   error 0.7 % at 5 rad/s, 2.7 % at 10 rad/s;
//! * at 50 Hz (m = 3, 7 points): cut-off 26.5 rad/s (4.2 Hz), 1.2 % at 5 rad/s, 4.7 % at 10 rad/s;
//! * at 100 Hz (m = 5, 11 points): cut-off 33.3 rad/s (5.3 Hz), 0.7 % at 5 rad/s, 3.0 % at 10 rad/s;
//!
//! that is, within 5 % over the rigid-body band (up to 10 rad/s) and attenuating
//! sensor noise above about 4-5 Hz. [`used`] describes what a method differentiated, for the
//! reports.

use crate::error::IdentError;
use crate::lock_cache as lock;
use faer::linalg::solvers::SolveLstsq;
use faer::Mat;
use std::sync::{Arc, Mutex};

/// Settings of the smoothed differentiator (see the module documentation for its response).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Differentiation {
    /// Half-width of the fitting window, s (`m = round(half_window_s / dt)`, at least 1,
    /// raised if needed so that `2m + 1 > poly_order + 1`).
    pub half_window_s: f64,
    /// Degree of the local polynomial (2 = quadratic; 1 gives the same interior slope as 2,
    /// 4 a flatter pass band with a higher cut-off and more noise).
    pub poly_order: usize,
}

impl Default for Differentiation {
    fn default() -> Self {
        Differentiation {
            half_window_s: 0.05,
            poly_order: 2,
        }
    }
}

/// Slope weights of a degree-`p` least-squares polynomial through points `0..n` evaluated at
/// position `at` (in samples): derivative = sum w_k y_k (per sample step).
///
/// A window of more than [`SLOPE_WEIGHTS_MAX_POINTS`] points (a long half window at a high
/// rate) takes [`compute_slope_weights_thin`]: the pseudo-inverse against the `n x n`
/// identity costs `8 n^2` bytes and `O(n^2 p)` work per position, so `O(n^3)` per record
/// (`aeroid identify` of the ATTAS records with a 10 s half window, 501 points at 25 Hz:
/// 0.40 s before, 0.01 s now; docs/PERFORMANCE.md).
///
/// The weights depend only on `(n, p, at)`, and every record of a run asks for the same few
/// (11 positions at 100 Hz with the default window): the weights of windows up to
/// [`SLOPE_WEIGHTS_MAX_POINTS`] points are kept for the process ([`SLOPE_WEIGHTS`]), as
/// computed the first time, so a later call gets the same bits. (Keeping them per thread
/// instead, tried before, doubled the peak memory of 12 x 100 seeds through glibc's
/// per-thread caches of small blocks; this one list raises that peak by about 5 MB, 45-51
/// against 40-46 MB, for 6 % less time; docs/PERFORMANCE.md, issue 19.)
fn slope_weights(n: usize, p: usize, at: usize) -> Arc<[f64]> {
    if n > SLOPE_WEIGHTS_MAX_POINTS {
        return compute_slope_weights_thin(n, p, at).into();
    }
    let key = (n, p, at);
    let kept = |cache: &[KeptWeights]| {
        cache
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, w)| w.clone())
    };
    if let Some(w) = kept(&lock(&SLOPE_WEIGHTS)) {
        return w;
    }
    // Computed outside the lock; a thread that computed the same weights meanwhile computed
    // the same bits, and the first one kept is the one returned from then on.
    let w: Arc<[f64]> = compute_slope_weights(n, p, at).into();
    let mut cache = lock(&SLOPE_WEIGHTS);
    if let Some(first) = kept(&cache) {
        return first;
    }
    if cache.len() < SLOPE_WEIGHTS_KEPT {
        cache.push((key, w.clone()));
    }
    w
}

/// One kept weight vector of [`slope_weights`], by `(points, degree, position)`.
type KeptWeights = ((usize, usize, usize), Arc<[f64]>);

/// The slope weights of [`slope_weights`] kept so far.
static SLOPE_WEIGHTS: Mutex<Vec<KeptWeights>> = Mutex::new(Vec::new());

/// How many weight vectors [`SLOPE_WEIGHTS`] keeps (each at most
/// [`SLOPE_WEIGHTS_MAX_POINTS`] values; a process uses one window per sample rate, `2m + 1`
/// positions each); later ones are computed on every call.
const SLOPE_WEIGHTS_KEPT: usize = 1024;

/// Windows up to this many points take [`compute_slope_weights`], longer ones
/// [`compute_slope_weights_thin`]. The default half window of 0.05 s is 11 points at 100 Hz
/// and 101 at 1 kHz, so the usual windows keep the weights they always had, bit for bit.
const SLOPE_WEIGHTS_MAX_POINTS: usize = 129;

/// The slope weights of [`slope_weights`]: the second row of the pseudo-inverse of the scaled
/// Vandermonde matrix (by QR), divided by the scale.
fn compute_slope_weights(n: usize, p: usize, at: usize) -> Vec<f64> {
    let (v, scale) = scaled_vandermonde(n, p, at);
    let qr = v.qr();
    let pinv = qr.solve_lstsq(Mat::<f64>::identity(n, n));
    (0..n).map(|k| pinv[(1, k)] / scale).collect()
}

/// The weights of [`compute_slope_weights`] in `O(n p^2)`: with the thin QR `V = Q R` of the
/// scaled Vandermonde matrix, row 1 of `pinv(V) = R^-1 Q'` is `u' Q'` with `u'` row 1 of the
/// `(p + 1) x (p + 1)` triangle's inverse, so `w = Q u / scale`. The same weights to rounding
/// (test `thin_slope_weights_agree_with_the_pseudo_inverse_row`), without the `n x n`
/// right-hand side. `V` has full column rank (`n >= p + 1` distinct nodes), so `R`'s diagonal
/// has no zero.
fn compute_slope_weights_thin(n: usize, p: usize, at: usize) -> Vec<f64> {
    let (v, scale) = scaled_vandermonde(n, p, at);
    let qr = v.qr();
    let q = qr.compute_thin_Q();
    let r_inv = crate::solve::stats::upper_triangular_inverse(qr.thin_R());
    (0..n)
        .map(|k| (0..=p).map(|j| q[(k, j)] * r_inv[(1, j)]).sum::<f64>() / scale)
        .collect()
}

/// `V[k][j] = ((k - at) / scale)^j` for `k = 0..n`, `j = 0..=p`, with `scale = max(n / 2, 1)`
/// (the nodes scaled into about `[-2, 2]` so that `V` stays well conditioned), and the scale.
fn scaled_vandermonde(n: usize, p: usize, at: usize) -> (Mat<f64>, f64) {
    let scale = (n as f64 / 2.0).max(1.0);
    let v = Mat::<f64>::from_fn(n, p + 1, |k, j| {
        ((k as f64 - at as f64) / scale).powi(j as i32)
    });
    (v, scale)
}

/// The longest half window accepted, s (a smoothing window of minutes would remove the
/// dynamics it is meant to differentiate).
pub const MAX_HALF_WINDOW_S: f64 = 10.0;

impl Differentiation {
    /// Half-width `m` in samples at step `dt_s`.
    pub fn half_width(&self, dt_s: f64) -> usize {
        let m = if dt_s > 0.0 && self.half_window_s.is_finite() {
            (self.half_window_s / dt_s).round().max(1.0) as usize
        } else {
            1
        };
        m.max(self.poly_order.div_ceil(2))
    }

    fn check(&self) -> Result<(), IdentError> {
        if !(self.half_window_s.is_finite()
            && (0.0..=MAX_HALF_WINDOW_S).contains(&self.half_window_s))
        {
            return Err(IdentError::Spec(format!(
                "differentiation half_window_s = {} must be a number of seconds within 0..{MAX_HALF_WINDOW_S}",
                self.half_window_s
            )));
        }
        if self.poly_order == 0 || self.poly_order > 8 {
            return Err(IdentError::Spec(format!(
                "differentiation poly_order = {} must be between 1 and 8",
                self.poly_order
            )));
        }
        Ok(())
    }

    /// The interior (centred) weights, per second: `dy/dt(i) = sum_k w[k] y[i - m + k]`.
    pub(crate) fn interior_weights(&self, dt_s: f64) -> Vec<f64> {
        let m = self.half_width(dt_s);
        slope_weights(2 * m + 1, self.poly_order, m)
            .iter()
            .map(|w| w / dt_s)
            .collect()
    }

    /// The -3 dB cut-off of the interior filter's gain relative to an ideal differentiator,
    /// rad/s, at sample step `dt_s` (found numerically on the exact discrete response).
    ///
    /// The scan evaluates the response at up to 2 000 frequencies, and every record of a
    /// run asks for the same settings: the cut-offs found are kept for the process by
    /// `(half_window_s, poly_order, dt_s)` (their bits), so a later call gets the same value.
    pub fn cutoff_rad_s(&self, dt_s: f64) -> f64 {
        type Key = (u64, usize, u64);
        static CUTOFFS: Mutex<Vec<(Key, f64)>> = Mutex::new(Vec::new());
        const CUTOFFS_KEPT: usize = 256;
        let key = (
            self.half_window_s.to_bits(),
            self.poly_order,
            dt_s.to_bits(),
        );
        if let Some(&(_, wc)) = lock(&CUTOFFS).iter().find(|(k, _)| *k == key) {
            return wc;
        }
        let wc = self.scan_cutoff_rad_s(dt_s);
        let mut cache = lock(&CUTOFFS);
        if cache.len() < CUTOFFS_KEPT && !cache.iter().any(|(k, _)| *k == key) {
            cache.push((key, wc));
        }
        wc
    }

    /// [`Differentiation::cutoff_rad_s`], scanned and bisected on every call.
    fn scan_cutoff_rad_s(&self, dt_s: f64) -> f64 {
        let w = self.interior_weights(dt_s);
        let m = (w.len() - 1) / 2;
        let gain = |om: f64| -> f64 {
            let h: f64 = (1..=m)
                .map(|k| (w[m + k] - w[m - k]) * (k as f64 * om * dt_s).sin())
                .sum();
            h / om
        };
        let nyq = std::f64::consts::PI / dt_s;
        let target = std::f64::consts::FRAC_1_SQRT_2;
        let steps = 2000;
        let mut lo = nyq * 1e-6;
        for i in 1..=steps {
            let om = nyq * i as f64 / steps as f64;
            if gain(om) <= target {
                let mut hi = om;
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if gain(mid) > target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return 0.5 * (lo + hi);
            }
            lo = om;
        }
        nyq
    }

    /// Differentiates `y` sampled at step `dt_s`.
    pub fn differentiate(&self, y: &[f64], dt_s: f64) -> Result<Vec<f64>, IdentError> {
        let mut out = vec![0.0; y.len()];
        self.differentiate_into(y, dt_s, &mut out)?;
        Ok(out)
    }

    /// Differentiates `y` into `out` (same length).
    pub fn differentiate_into(
        &self,
        y: &[f64],
        dt_s: f64,
        out: &mut [f64],
    ) -> Result<(), IdentError> {
        self.check()?;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(IdentError::Spec(format!(
                "differentiation needs a positive sample step, got {dt_s} s"
            )));
        }
        let m = self.half_width(dt_s);
        let n = 2 * m + 1;
        if y.len() < n {
            // A time column in ns or us makes the step tiny and the window huge: say so.
            let hint = if dt_s < crate::quality::MIN_PLAUSIBLE_DT_S {
                "; the sample interval is implausibly short: is the time column in seconds?"
            } else {
                ""
            };
            return Err(IdentError::Spec(format!(
                "differentiation over {n} points (half window {} s at dt {dt_s:e} s) needs at least {n} samples, got {}{hint}",
                self.half_window_s,
                y.len()
            )));
        }
        if out.len() != y.len() {
            return Err(IdentError::Numerical(
                "differentiate_into: output length differs from input".into(),
            ));
        }
        let inv_dt = 1.0 / dt_s;
        let wc = slope_weights(n, self.poly_order, m);
        let len = y.len();
        interior_slopes(&wc, y, inv_dt, &mut out[m..len - m]);
        for at in 0..m {
            let w = slope_weights(n, self.poly_order, at);
            let head = &y[..n];
            out[at] = w.iter().zip(head).map(|(a, b)| a * b).sum::<f64>() * inv_dt;
            let w_tail = slope_weights(n, self.poly_order, n - 1 - at);
            let tail = &y[len - n..];
            out[len - 1 - at] = w_tail.iter().zip(tail).map(|(a, b)| a * b).sum::<f64>() * inv_dt;
        }
        Ok(())
    }
}

/// The interior slopes: `out[j] = (sum_k w[k] y[j + k]) * inv_dt` for `j = 0..out.len()`
/// (`y` holds `out.len() + w.len() - 1` samples or more), each sum from 0 in the order of
/// `k`. `LANES` outputs at a time, each with its own sum: the same operations in the same
/// order per output as one at a time (so the same bits), but independent sums side by side
/// instead of one chain after another.
fn interior_slopes(w: &[f64], y: &[f64], inv_dt: f64, out: &mut [f64]) {
    const LANES: usize = 4;
    let n = w.len();
    let mut blocks = out.chunks_exact_mut(LANES);
    let mut j = 0;
    for o in &mut blocks {
        let win = &y[j..j + n + LANES - 1];
        let mut s = [0.0f64; LANES];
        for (k, &wk) in w.iter().enumerate() {
            let v = &win[k..k + LANES];
            for l in 0..LANES {
                s[l] += wk * v[l];
            }
        }
        for l in 0..LANES {
            o[l] = s[l] * inv_dt;
        }
        j += LANES;
    }
    for o in blocks.into_remainder() {
        let mut s = 0.0;
        for (wk, v) in w.iter().zip(&y[j..j + n]) {
            s += wk * v;
        }
        *o = s * inv_dt;
        j += 1;
    }
}

/// The differentiator a method used at one sample rate, as reported (`derivatives` in the
/// JSON): the interior Savitzky-Golay filter, its -3 dB cut-off and its gain error at 1, 5
/// and 10 rad/s, and the signals it produced (`qdot from q`, `deriv(...)`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DerivativeUsed {
    /// `savitzky-golay`, or `mid-sample difference` for held inputs
    /// ([`crate::data::mid_sample`]).
    pub kind: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Degree of the local polynomial.
    pub poly_order: usize,
    /// Points in the window, `2m + 1`.
    pub points: usize,
    /// Half-width actually used, `m dt`, s.
    pub half_window_s: f64,
    /// -3 dB cut-off of the gain relative to an ideal differentiator, rad/s.
    pub cutoff_rad_s: f64,
    /// `1 - |H(w)|/w` at 1, 5 and 10 rad/s, %.
    pub gain_error_pct: [f64; 3],
    /// The signals differentiated (`qdot from q`, or a `deriv(...)` of an expression).
    pub signals: Vec<String>,
    /// Manoeuvres at this rate.
    pub manoeuvres: Vec<String>,
}

impl Differentiation {
    /// `1 - |H(w)| / w` of the interior filter at `omega_rad_s` (exact discrete response).
    pub fn gain_error(&self, dt_s: f64, omega_rad_s: f64) -> f64 {
        let w = self.interior_weights(dt_s);
        let m = (w.len() - 1) / 2;
        let h: f64 = (1..=m)
            .map(|k| (w[m + k] - w[m - k]) * (k as f64 * omega_rad_s * dt_s).sin())
            .sum();
        1.0 - h / omega_rad_s
    }
}

/// What [`crate::estimate`] and the other time-domain methods differentiate for `spec` on
/// `manoeuvres`: each derivative output (`qdot`, `alphadot`, `vdot`) a manoeuvre has no
/// column for, and every `deriv(...)` of a derived signal or an expression, grouped by
/// sample rate. `outputs`: false for methods that do not differentiate their outputs (output
/// error integrates, FTR differentiates in the frequency domain).
pub fn used(
    manoeuvres: &[crate::data::Manoeuvre],
    spec: &crate::model::EstimationSpec,
    outputs: bool,
) -> Vec<DerivativeUsed> {
    use crate::model::{OutputKind, Regressor};
    use crate::units::Signal;
    let d = &spec.differentiation;
    let mut exprs: Vec<String> = spec.derived.iter().map(|n| n.expr.to_string()).collect();
    for eq in &spec.equations {
        if let OutputKind::Expr(e) = &eq.output {
            exprs.push(e.to_string());
        }
        for r in &eq.regressors {
            if let Regressor::Expr(e) = r {
                exprs.push(e.expr.to_string());
            }
        }
    }
    let derivs: Vec<String> = exprs.into_iter().filter(|e| e.contains("deriv(")).collect();
    let mut out: Vec<DerivativeUsed> = Vec::new();
    for m in manoeuvres {
        let dt = m.dt_s();
        let mut signals = Vec::new();
        if outputs {
            for (target, source, label) in [
                (Signal::Qdot, Signal::Q, "qdot from q"),
                (Signal::Alphadot, Signal::Alpha, "alphadot from alpha"),
                (Signal::Vdot, Signal::Airspeed, "vdot from airspeed"),
            ] {
                let output = match target {
                    Signal::Qdot => OutputKind::Qdot,
                    Signal::Alphadot => OutputKind::Alphadot,
                    _ => OutputKind::Vdot,
                };
                let needed = spec.equations.iter().any(|e| e.output == output)
                    || (target == Signal::Qdot
                        && spec.equations.iter().any(|e| e.output == OutputKind::Cm));
                if needed && m.signal(target).is_none() && m.signal(source).is_some() {
                    signals.push(label.to_string());
                }
            }
        }
        signals.extend(derivs.iter().cloned());
        if signals.is_empty() || !(dt.is_finite() && dt > 0.0) {
            continue;
        }
        let rate = 1.0 / dt;
        if let Some(u) = out
            .iter_mut()
            .find(|u| (u.sample_rate_hz - rate).abs() <= 1e-9 * rate)
        {
            for s in signals {
                if !u.signals.contains(&s) {
                    u.signals.push(s);
                }
            }
            u.manoeuvres.push(m.name.clone());
            continue;
        }
        let mh = d.half_width(dt);
        if outputs && !spec.settings.held_inputs.is_empty() {
            // Mid-sample two-point difference: gain sin(x)/x, x = w dt / 2.
            let sinc = |w: f64| {
                let x = 0.5 * w * dt;
                x.sin() / x
            };
            out.push(DerivativeUsed {
                kind: "mid-sample difference".into(),
                sample_rate_hz: rate,
                poly_order: 1,
                points: 2,
                half_window_s: 0.5 * dt,
                // sin(x)/x = 1/sqrt(2) at x = 1.391557.
                cutoff_rad_s: 2.0 * 1.391_557_4 / dt,
                gain_error_pct: [1.0, 5.0, 10.0].map(|w| 100.0 * (1.0 - sinc(w))),
                signals,
                manoeuvres: vec![m.name.clone()],
            });
            continue;
        }
        out.push(DerivativeUsed {
            kind: "savitzky-golay".into(),
            sample_rate_hz: rate,
            poly_order: d.poly_order,
            points: 2 * mh + 1,
            half_window_s: mh as f64 * dt,
            cutoff_rad_s: d.cutoff_rad_s(dt),
            gain_error_pct: [1.0, 5.0, 10.0].map(|w| 100.0 * d.gain_error(dt, w)),
            signals,
            manoeuvres: vec![m.name.clone()],
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{
        compute_slope_weights, compute_slope_weights_thin, interior_slopes, slope_weights,
        Differentiation, SLOPE_WEIGHTS_MAX_POINTS,
    };

    /// The interior sum one output at a time, from 0 in the order of the weights (the form
    /// `interior_slopes` replaced).
    fn slopes_one_at_a_time(w: &[f64], y: &[f64], inv_dt: f64, outputs: usize) -> Vec<f64> {
        (0..outputs)
            .map(|j| {
                let mut s = 0.0;
                for (wk, v) in w.iter().zip(&y[j..j + w.len()]) {
                    s += wk * v;
                }
                s * inv_dt
            })
            .collect()
    }

    #[test]
    fn interior_slopes_side_by_side_have_the_bits_of_one_at_a_time() {
        // noisy, signed, zero and large samples; windows of 3 to 129 points; every remainder
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in [3usize, 5, 7, 11, 21, 101, 129] {
            let w: Vec<f64> = (0..n).map(|_| next()).collect();
            for outputs in [1usize, 2, 3, 4, 5, 8, 13, 1000] {
                let y: Vec<f64> = (0..outputs + n - 1)
                    .map(|k| match k % 17 {
                        0 => 0.0,
                        5 => -0.0,
                        9 => 1e6 * next(),
                        _ => next(),
                    })
                    .collect();
                let mut got = vec![f64::NAN; outputs];
                interior_slopes(&w, &y, 100.0, &mut got);
                let want = slopes_one_at_a_time(&w, &y, 100.0, outputs);
                for (j, (a, b)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "n {n}, outputs {outputs}, j {j}");
                }
            }
        }
    }

    #[test]
    fn kept_weights_and_cut_offs_are_those_computed_afresh() {
        for (n, p) in [(11usize, 2usize), (11, 4), (7, 4), (3, 1)] {
            for at in 0..n {
                let fresh = compute_slope_weights(n, p, at);
                // the first call computes and keeps them, the second reads them back
                for _ in 0..2 {
                    let kept = slope_weights(n, p, at);
                    assert!(kept
                        .iter()
                        .zip(&fresh)
                        .all(|(a, b)| a.to_bits() == b.to_bits()));
                    assert_eq!(kept.len(), fresh.len());
                }
            }
        }
        for d in [
            Differentiation::default(),
            Differentiation {
                half_window_s: 0.2,
                poly_order: 4,
            },
        ] {
            for dt in [0.01, 0.04, 0.05] {
                let fresh = d.scan_cutoff_rad_s(dt);
                assert_eq!(d.cutoff_rad_s(dt).to_bits(), fresh.to_bits());
                assert_eq!(d.cutoff_rad_s(dt).to_bits(), fresh.to_bits());
            }
        }
        // different settings are different entries
        let a = Differentiation::default().cutoff_rad_s(0.01);
        let b = Differentiation::default().cutoff_rad_s(0.02);
        assert_ne!(a.to_bits(), b.to_bits());
    }

    #[test]
    fn thin_slope_weights_agree_with_the_pseudo_inverse_row() {
        let mut cases: Vec<(usize, usize, usize)> = Vec::new();
        for n in [3, 4, 7, 11, 21, 101, 201] {
            for p in 1..=4usize.min(n - 1) {
                for at in [0, 1, n / 2, n - 2, n - 1] {
                    cases.push((n, p, at));
                }
            }
        }
        // past the switch too, where the record takes the thin form
        let n = SLOPE_WEIGHTS_MAX_POINTS + 2;
        cases.extend([(n, 2, 0), (n, 2, n / 2), (n, 4, n - 1)]);
        for (n, p, at) in cases {
            let full = compute_slope_weights(n, p, at);
            let thin = compute_slope_weights_thin(n, p, at);
            let big = full.iter().fold(0.0f64, |a, w| a.max(w.abs()));
            for (k, (a, b)) in full.iter().zip(&thin).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-11 * big,
                    "n {n}, p {p}, at {at}, weight {k}: {a} vs {b}"
                );
            }
            // a record takes the full form up to the switch and the thin one past it
            let used = slope_weights(n, p, at);
            let want = if n > SLOPE_WEIGHTS_MAX_POINTS {
                &thin
            } else {
                &full
            };
            assert!(used
                .iter()
                .zip(want)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            // the weights differentiate a degree-p polynomial exactly (per sample step)
            let slope: f64 = thin
                .iter()
                .enumerate()
                .map(|(k, w)| w * (0.5 + 2.0 * (k as f64 - at as f64)))
                .sum();
            assert!(
                (slope - 2.0).abs() < 1e-9,
                "n {n}, p {p}, at {at}: slope {slope}"
            );
        }
    }
}
