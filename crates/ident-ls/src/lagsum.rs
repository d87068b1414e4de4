//! Lag sums of the coloured-residual correction by FFT: the residual autocovariance at every
//! lag up to a cap, and a column filtered by a symmetric lag kernel, each in O(N log N)
//! instead of O(N L). Both work within segments (manoeuvres): no lag crosses a boundary.

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

/// Kernels shorter than this are summed directly (exact and cheaper).
pub(crate) const DIRECT_MAX_LAG: usize = 48;

fn fft_len(n: usize) -> usize {
    n.next_power_of_two().max(16)
}

/// `sum over segments of sum_t v[t] v[t+k]`, for k = 0..=cap (unnormalised).
pub(crate) fn lagged_products(v: &[f64], segments: &[usize], cap: usize) -> Vec<f64> {
    let mut out = vec![0.0; cap + 1];
    let mut planner = RealFftPlanner::<f64>::new();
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
        let fwd = planner.plan_fft_forward(n);
        let inv = planner.plan_fft_inverse(n);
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

/// `g[t] = sum_{|k| <= L} acov[|k|] h[t+k]` within each segment (terms outside it dropped),
/// `L = acov.len() - 1`, written into `g` (length of `h`).
pub(crate) fn filter_symmetric(h: &[f64], acov: &[f64], segments: &[usize], g: &mut [f64]) {
    let l = acov.len().saturating_sub(1);
    let mut planner = RealFftPlanner::<f64>::new();
    let mut start = 0;
    for &len in segments {
        let hseg = &h[start..start + len];
        let gseg = &mut g[start..start + len];
        start += len;
        let lk = l.min(len.saturating_sub(1));
        if lk < DIRECT_MAX_LAG {
            let r0 = acov[0];
            gseg.iter_mut().zip(hseg).for_each(|(gi, hi)| *gi = r0 * hi);
            for (k, &rk) in acov.iter().enumerate().take(lk + 1).skip(1) {
                gseg[k..]
                    .iter_mut()
                    .zip(&hseg[..len - k])
                    .for_each(|(gi, hi)| *gi += rk * hi);
                gseg[..len - k]
                    .iter_mut()
                    .zip(&hseg[k..])
                    .for_each(|(gi, hi)| *gi += rk * hi);
            }
            continue;
        }
        // Linear convolution of h with the kernel c[j] = acov[|j - lk|], j = 0..2lk.
        let n = fft_len(len + 2 * lk + 1);
        let fwd = planner.plan_fft_forward(n);
        let inv = planner.plan_fft_inverse(n);
        let mut kern = vec![0.0; n];
        for j in 0..=2 * lk {
            kern[j] = acov[j.abs_diff(lk)];
        }
        let mut ks = fwd.make_output_vec();
        let mut buf = vec![0.0; n];
        buf[..len].copy_from_slice(hseg);
        let mut hs = fwd.make_output_vec();
        if fwd.process(&mut kern, &mut ks).is_err() || fwd.process(&mut buf, &mut hs).is_err() {
            continue;
        }
        for (a, b) in hs.iter_mut().zip(&ks) {
            *a *= *b;
        }
        let mut y = inv.make_output_vec();
        if inv.process(&mut hs, &mut y).is_err() {
            continue;
        }
        let scale = 1.0 / n as f64;
        for (t, gi) in gseg.iter_mut().enumerate() {
            *gi = y[t + lk] * scale;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(n: usize, seed: u64) -> Vec<f64> {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..n)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    #[test]
    fn fft_lag_products_equal_the_direct_sums() {
        let v = series(3000, 1);
        let segs = [1200, 1800];
        let cap = 400;
        let fast = lagged_products(&v, &segs, cap);
        for k in [0, 1, 47, 48, 200, 400] {
            let mut direct = 0.0;
            let mut s = 0;
            for &len in &segs {
                for t in 0..len - k {
                    direct += v[s + t] * v[s + t + k];
                }
                s += len;
            }
            assert!(
                (fast[k] - direct).abs() < 1e-9 * (1.0 + direct.abs()),
                "lag {k}: {} vs {direct}",
                fast[k]
            );
        }
    }

    #[test]
    fn fft_filter_equals_the_direct_sum() {
        let h = series(2500, 2);
        let acov: Vec<f64> = (0..300).map(|k| (-(k as f64) / 40.0).exp()).collect();
        let segs = [1000, 1500];
        let mut g = vec![0.0; h.len()];
        filter_symmetric(&h, &acov, &segs, &mut g);
        let mut s = 0;
        for &len in &segs {
            for t in [0, 1, 150, len / 2, len - 1] {
                let mut d = 0.0;
                for (k, &r) in acov.iter().enumerate() {
                    if k == 0 {
                        d += r * h[s + t];
                        continue;
                    }
                    if t >= k {
                        d += r * h[s + t - k];
                    }
                    if t + k < len {
                        d += r * h[s + t + k];
                    }
                }
                assert!(
                    (g[s + t] - d).abs() < 1e-10 * (1.0 + d.abs()),
                    "t {t}: {} vs {d}",
                    g[s + t]
                );
            }
            s += len;
        }
    }
}
