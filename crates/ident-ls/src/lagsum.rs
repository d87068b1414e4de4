//! Lag sums of the coloured-residual correction by FFT: the residual autocovariance at every
//! lag up to a cap ([`lagged_products`]), and the quadratic forms of columns with a symmetric
//! lag kernel ([`quadratic_forms`]), each in O(N log N) instead of O(N L). Both work within
//! segments (manoeuvres): no lag crosses a boundary. These are the kernels under the
//! coloured-residual standard errors of every estimator (Morelli 1999); they are public so
//! that they can be tested and used alone.

use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::sync::{Arc, LazyLock, Mutex};

/// Lag sums of one series shorter than this are summed directly (exact and cheaper).
pub(crate) const DIRECT_MAX_LAG: usize = 48;
/// The quadratic forms of [`quadratic_forms`] are summed directly below this many lags: each
/// lag costs two passes over every column there, against a fixed number of transforms by FFT
/// (measured crossover on a 5000-sample, 5-column problem: about 12 lags).
const FORMS_DIRECT_MAX_LAG: usize = 12;

fn fft_len(n: usize) -> usize {
    n.next_power_of_two().max(16)
}

/// One planner for the process: a plan depends only on the length (and the CPU), so sharing
/// it changes no result, and planning (twiddles, radix choice) is paid once per length instead
/// of once per call or per thread. The lock is held only to look a plan up.
static PLANNER: LazyLock<Mutex<RealFftPlanner<f64>>> =
    LazyLock::new(|| Mutex::new(RealFftPlanner::new()));

fn planner() -> std::sync::MutexGuard<'static, RealFftPlanner<f64>> {
    // a panic while planning leaves the cache as it was: usable
    PLANNER.lock().unwrap_or_else(|e| e.into_inner())
}

fn forward_plan(n: usize) -> Arc<dyn RealToComplex<f64>> {
    planner().plan_fft_forward(n)
}

fn inverse_plan(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    planner().plan_fft_inverse(n)
}

/// `sum over segments of sum_t v[t] v[t+k]`, for k = 0..=cap (unnormalised).
pub fn lagged_products(v: &[f64], segments: &[usize], cap: usize) -> Vec<f64> {
    let mut out = vec![0.0; cap + 1];
    let mut start = 0;
    for &len in segments {
        let seg = &v[start..start + len];
        start += len;
        let kmax = cap.min(len.saturating_sub(1));
        if kmax < DIRECT_MAX_LAG {
            for (k, o) in out.iter_mut().enumerate().take(kmax + 1) {
                *o += crate::solve::dot(&seg[..len - k], &seg[k..]);
            }
            continue;
        }
        let n = fft_len(len + kmax + 1);
        let fwd = forward_plan(n);
        let inv = inverse_plan(n);
        let mut buf = vec![0.0; n];
        buf[..len].copy_from_slice(seg);
        let mut spec = fwd.make_output_vec();
        if fwd.process(&mut buf, &mut spec).is_err() {
            continue;
        }
        for z in spec.iter_mut() {
            *z = Complex::new(z.norm_sqr(), 0.0);
        }
        let mut r = inv.make_output_vec();
        if inv.process(&mut spec, &mut r).is_err() {
            continue;
        }
        let scale = 1.0 / n as f64;
        for k in 0..=kmax {
            out[k] += r[k] * scale;
        }
    }
    out
}

/// The quadratic forms `M[a][c] = sum_t sum_s h_a[t] acov[|t - s|] h_c[s]` over `|t - s| <= L`
/// within each segment (no lag crosses a boundary), `L = acov.len() - 1`, for the columns
/// `cols` (each of the segments' total length). Returned row-major, `p x p`, symmetric.
///
/// Short kernels are summed directly. Long ones go through the frequency domain: with the
/// kernel laid out circularly on `n >= len + L` points, the circular convolution equals the
/// truncated lag sum at every sample of the segment, and by Parseval
/// `M[a][c] = (1/n) sum_f Re(H_a(f) conj(H_c(f))) K(f)` with `K` real (the kernel is
/// symmetric). That is `p + 1` forward transforms per segment and no inverse one.
pub fn quadratic_forms(cols: &[Vec<f64>], acov: &[f64], segments: &[usize]) -> Vec<f64> {
    let p = cols.len();
    let l = acov.len().saturating_sub(1);
    let mut mid = vec![0.0; p * p];
    let longest = segments.iter().copied().max().unwrap_or(0);
    let mut g = vec![0.0; longest];
    let mut start = 0;
    for &len in segments {
        let range = start..start + len;
        start += len;
        let lk = l.min(len.saturating_sub(1));
        if lk < FORMS_DIRECT_MAX_LAG {
            let g = &mut g[..len];
            for c in 0..p {
                let h = &cols[c][range.clone()];
                let r0 = acov[0];
                g.iter_mut().zip(h).for_each(|(gi, hi)| *gi = r0 * hi);
                for (k, &rk) in acov.iter().enumerate().take(lk + 1).skip(1) {
                    g[k..]
                        .iter_mut()
                        .zip(&h[..len - k])
                        .for_each(|(gi, hi)| *gi += rk * hi);
                    g[..len - k]
                        .iter_mut()
                        .zip(&h[k..])
                        .for_each(|(gi, hi)| *gi += rk * hi);
                }
                for a in 0..p {
                    mid[a * p + c] += crate::solve::dot(&cols[a][range.clone()], g);
                }
            }
            continue;
        }
        let n = fft_len(len + lk);
        let fwd = forward_plan(n);
        let mut buf = vec![0.0; n];
        buf[0] = acov[0];
        for k in 1..=lk {
            buf[k] = acov[k];
            buf[n - k] = acov[k];
        }
        let mut kern = fwd.make_output_vec();
        let mut scratch = fwd.make_scratch_vec();
        if fwd
            .process_with_scratch(&mut buf, &mut kern, &mut scratch)
            .is_err()
        {
            continue;
        }
        let bins = kern.len();
        let mut spectra = vec![Complex::new(0.0, 0.0); p * bins];
        let mut failed = false;
        for (c, spec) in spectra.chunks_exact_mut(bins).enumerate() {
            buf[..len].copy_from_slice(&cols[c][range.clone()]);
            buf[len..].iter_mut().for_each(|v| *v = 0.0);
            failed |= fwd
                .process_with_scratch(&mut buf, spec, &mut scratch)
                .is_err();
        }
        if failed {
            continue;
        }
        // Bins 0 and n/2 appear once in the full spectrum, the others twice (conjugate pairs).
        let weight = |f: usize| if f == 0 || 2 * f == n { 1.0 } else { 2.0 };
        let scale = 1.0 / n as f64;
        for a in 0..p {
            let ha = &spectra[a * bins..(a + 1) * bins];
            for c in a..p {
                let hc = &spectra[c * bins..(c + 1) * bins];
                let mut acc = 0.0;
                for f in 0..bins {
                    let cross = ha[f].re * hc[f].re + ha[f].im * hc[f].im;
                    acc += weight(f) * cross * kern[f].re;
                }
                mid[a * p + c] += acc * scale;
                if c != a {
                    mid[c * p + a] += acc * scale;
                }
            }
        }
    }
    mid
}
