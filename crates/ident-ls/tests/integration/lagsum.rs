//! The FFT lag sums of the coloured-residual correction against direct and brute-force sums
//! (moved from the library's unit tests).

use ident_ls::lagsum::{lagged_products, quadratic_forms};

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

/// The quadratic forms by brute force: every pair of samples of a segment.
fn brute_forms(cols: &[Vec<f64>], acov: &[f64], segs: &[usize]) -> Vec<f64> {
    let p = cols.len();
    let l = acov.len() - 1;
    let mut m = vec![0.0; p * p];
    let mut s = 0;
    for &len in segs {
        for a in 0..p {
            for c in 0..p {
                let mut acc = 0.0;
                for t in 0..len {
                    for u in t.saturating_sub(l)..(t + l + 1).min(len) {
                        acc += cols[a][s + t] * acov[t.abs_diff(u)] * cols[c][s + u];
                    }
                }
                m[a * p + c] += acc;
            }
        }
        s += len;
    }
    m
}

#[test]
fn quadratic_forms_equal_the_brute_force_sums_long_and_short_kernels() {
    let cols: Vec<Vec<f64>> = (0..3).map(|j| series(900, 10 + j)).collect();
    let segs = [350, 550];
    for lags in [5, 12, 13, 47, 48, 120, 349, 600] {
        let acov: Vec<f64> = (0..lags).map(|k| (-(k as f64) / 40.0).exp()).collect();
        let fast = quadratic_forms(&cols, &acov, &segs);
        let slow = brute_forms(&cols, &acov, &segs);
        for (i, (f, b)) in fast.iter().zip(&slow).enumerate() {
            assert!(
                (f - b).abs() < 1e-9 * (1.0 + b.abs()),
                "{lags} lags, entry {i}: {f} vs {b}"
            );
        }
    }
}
