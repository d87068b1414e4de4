//! The FFT lag sums of the coloured-residual correction against direct and brute-force sums
//! (moved from the library's unit tests).

use ident_ls::lagsum::{
    cross_quadratic_forms, lagged_cross_products, lagged_products, quadratic_forms,
};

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

#[test]
fn fft_cross_products_equal_the_direct_sums() {
    let ch: Vec<Vec<f64>> = (0..3).map(|j| series(2000, 30 + j)).collect();
    let segs = [700, 1300];
    for cap in [10, 47, 48, 300, 699] {
        let fast = lagged_cross_products(&ch, &segs, cap);
        assert_eq!(fast.len(), cap + 1);
        for k in [0, 1, cap / 2, cap] {
            for i in 0..3 {
                for j in 0..3 {
                    let mut direct = 0.0;
                    let mut s = 0;
                    for &len in &segs {
                        for t in 0..len.saturating_sub(k) {
                            direct += ch[i][s + t] * ch[j][s + t + k];
                        }
                        s += len;
                    }
                    let f = fast[k][i * 3 + j];
                    assert!(
                        (f - direct).abs() < 1e-9 * (1.0 + direct.abs()),
                        "cap {cap}, lag {k}, [{i}][{j}]: {f} vs {direct}"
                    );
                }
            }
        }
    }
}

#[test]
fn cross_quadratic_forms_equal_the_brute_force_sums() {
    let (nx, np) = (2, 3);
    let cols: Vec<Vec<f64>> = (0..nx * np).map(|j| series(800, 50 + j as u64)).collect();
    let segs = [300, 500];
    for lags in [1, 5, 12, 13, 60, 299, 450] {
        // an asymmetric matrix kernel, K(d)[0][1] != K(d)[1][0], with K(0) symmetric (as a
        // cross-covariance at lag 0 is)
        let kernel: Vec<Vec<f64>> = (0..lags)
            .map(|k| {
                let e = (-(k as f64) / 30.0).exp();
                let lower = if k == 0 { 0.7 * e } else { -0.2 * e };
                vec![e, 0.7 * e * (0.1 * k as f64).cos(), lower, 0.5 * e]
            })
            .collect();
        let fast = cross_quadratic_forms(&cols, nx, np, &kernel, &segs);
        let l = lags - 1;
        let mut slow = vec![0.0; np * np];
        let mut s0 = 0;
        for &len in &segs {
            for t in 0..len {
                for u in t.saturating_sub(l)..(t + l + 1).min(len) {
                    for i in 0..nx {
                        for j in 0..nx {
                            let kij = if u >= t {
                                kernel[u - t][i * nx + j]
                            } else {
                                kernel[t - u][j * nx + i]
                            };
                            for a in 0..np {
                                for b in 0..np {
                                    slow[a * np + b] +=
                                        cols[i * np + a][s0 + t] * kij * cols[j * np + b][s0 + u];
                                }
                            }
                        }
                    }
                }
            }
            s0 += len;
        }
        for (e, (f, b)) in fast.iter().zip(&slow).enumerate() {
            assert!(
                (f - b).abs() < 1e-9 * (1.0 + b.abs()),
                "{lags} lags, entry {e}: {f} vs {b}"
            );
        }
    }
}

#[test]
fn the_column_spectra_cache_changes_no_quadratic_form_bit() {
    use ident_ls::lagsum::with_column_spectra_cache;
    // Three "equations" sharing columns in different orders and subsets, two segments, a
    // kernel long enough for the FFT path, and one equation whose column equals a shared one
    // in all but one sample (must not be taken from the cache).
    let a = series(2500, 3);
    let b = series(2500, 4);
    let c = series(2500, 5);
    let mut c_changed = c.clone();
    c_changed[1700] += 1e-12;
    let ones = vec![1.0; 2500];
    let segs = [900, 1600];
    let acov: Vec<f64> = (0..300).map(|k| (-(k as f64) / 40.0).exp()).collect();
    let sets: Vec<Vec<Vec<f64>>> = vec![
        vec![a.clone(), b.clone(), ones.clone()],
        vec![b.clone(), a.clone(), c.clone(), ones.clone()],
        vec![c_changed.clone(), a.clone()],
        vec![a.clone(), b.clone(), ones.clone()],
    ];
    let alone: Vec<Vec<f64>> = sets
        .iter()
        .map(|cols| quadratic_forms(cols, &acov, &segs))
        .collect();
    let cached: Vec<Vec<f64>> = with_column_spectra_cache(|| {
        sets.iter()
            .map(|cols| quadratic_forms(cols, &acov, &segs))
            .collect()
    });
    for (x, y) in alone.iter().zip(&cached) {
        let xb: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        let yb: Vec<u64> = y.iter().map(|v| v.to_bits()).collect();
        assert_eq!(xb, yb);
    }
    // and the changed column really gives a different form (the cache did not alias it)
    let with_c = quadratic_forms(&[c.clone(), a.clone()], &acov, &segs);
    assert_ne!(with_c[0], cached[2][0]);
    // a different kernel length (another transform size) in the same scope is still right
    let short: Vec<f64> = acov[..20].to_vec();
    let inside = with_column_spectra_cache(|| {
        let _ = quadratic_forms(&sets[0], &acov, &segs);
        quadratic_forms(&sets[0], &short, &segs)
    });
    assert_eq!(inside, quadratic_forms(&sets[0], &short, &segs));
}
