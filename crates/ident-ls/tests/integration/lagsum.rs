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
    use ident_ls::lagsum::{lagged_cross_products_with, LagSumForm};
    let forms = |cap: usize| {
        [
            None,
            Some(LagSumForm::Blocks((cap + 1).next_power_of_two())),
            Some(LagSumForm::Blocks(4096)),
        ]
    };
    for (cap, form) in [10, 47, 48, 300, 699]
        .into_iter()
        .flat_map(|c| forms(c).map(move |f| (c, f)))
    {
        let fast = match form {
            None => lagged_cross_products(&ch, &segs, cap),
            Some(f) => lagged_cross_products_with(&ch, &segs, cap, f),
        };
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
                        "cap {cap}, {form:?}, lag {k}, [{i}][{j}]: {f} vs {direct}"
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
    use ident_ls::lagsum::{cross_quadratic_forms_with, LagSumForm};
    let forms = |lags: usize| {
        [
            None,
            Some(LagSumForm::Blocks((2 * lags).next_power_of_two())),
            Some(LagSumForm::Blocks(2048)),
        ]
    };
    for (lags, form) in [1, 5, 12, 13, 60, 299, 450]
        .into_iter()
        .flat_map(|l| forms(l).map(move |f| (l, f)))
    {
        // an asymmetric matrix kernel, K(d)[0][1] != K(d)[1][0], with K(0) symmetric (as a
        // cross-covariance at lag 0 is)
        let kernel: Vec<Vec<f64>> = (0..lags)
            .map(|k| {
                let e = (-(k as f64) / 30.0).exp();
                let lower = if k == 0 { 0.7 * e } else { -0.2 * e };
                vec![e, 0.7 * e * (0.1 * k as f64).cos(), lower, 0.5 * e]
            })
            .collect();
        let fast = match form {
            None => cross_quadratic_forms(&cols, nx, np, &kernel, &segs),
            Some(f) => cross_quadratic_forms_with(&cols, nx, np, &kernel, &segs, f),
        };
        let slow = brute_cross_forms(&cols, nx, np, &kernel, &segs);
        for (e, (f, b)) in fast.iter().zip(&slow).enumerate() {
            assert!(
                (f - b).abs() < 1e-9 * (1.0 + b.abs()),
                "{lags} lags, {form:?}, entry {e}: {f} vs {b}"
            );
        }
    }
}

/// `M[a][b] = sum_i sum_j sum_t sum_u g_(i,a)[t] K_ij(u - t) g_(j,b)[u]` within segments, term
/// by term and not symmetrised (`K(-d) = K(d)'`).
fn brute_cross_forms(
    cols: &[Vec<f64>],
    nx: usize,
    np: usize,
    kernel: &[Vec<f64>],
    segs: &[usize],
) -> Vec<f64> {
    let l = kernel.len() - 1;
    let mut slow = vec![0.0; np * np];
    let mut s0 = 0;
    for &len in segs {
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
    slow
}

#[test]
fn an_asymmetric_lag_zero_kernel_gives_every_form_the_symmetrised_forms() {
    use ident_ls::lagsum::{cross_quadratic_forms_with, LagSumForm};
    let (nx, np) = (2, 3);
    let cols: Vec<Vec<f64>> = (0..nx * np).map(|j| series(800, 80 + j as u64)).collect();
    let segs = [300, 500];
    for lags in [1usize, 5, 13, 60, 299, 450] {
        // K(0)[0][1] = 0.9 e, K(0)[1][0] = -0.5 e: not the lag-0 block of a covariance
        let kernel: Vec<Vec<f64>> = (0..lags)
            .map(|k| {
                let e = (-(k as f64) / 30.0).exp();
                let lower = if k == 0 { -0.5 * e } else { -0.2 * e };
                vec![e, 0.9 * e, lower, 0.5 * e]
            })
            .collect();
        let full = brute_cross_forms(&cols, nx, np, &kernel, &segs);
        let want: Vec<f64> = (0..np * np)
            .map(|e| 0.5 * (full[e] + full[(e % np) * np + e / np]))
            .collect();
        // the forms one gets from K(0) replaced by its symmetric part, term by term
        let mut sym = kernel.clone();
        sym[0][1] = 0.5 * (kernel[0][1] + kernel[0][2]);
        sym[0][2] = sym[0][1];
        let of_symmetric = brute_cross_forms(&cols, nx, np, &sym, &segs);
        for form in [
            LagSumForm::Auto,
            LagSumForm::Whole,
            LagSumForm::Blocks((2 * lags).next_power_of_two().max(64)),
            LagSumForm::Blocks(2048),
        ] {
            let got = cross_quadratic_forms_with(&cols, nx, np, &kernel, &segs, form);
            for e in 0..np * np {
                for (what, w) in [
                    ("symmetrised", want[e]),
                    ("of K(0)'s symmetric part", of_symmetric[e]),
                ] {
                    assert!(
                        (got[e] - w).abs() < 1e-9 * (1.0 + w.abs()),
                        "{lags} lags, {form:?}, entry {e}: {} vs {what} {w}",
                        got[e]
                    );
                }
            }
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

/// The lag products by brute force, within segments.
fn brute_products(v: &[f64], segs: &[usize], cap: usize) -> Vec<f64> {
    let mut out = vec![0.0; cap + 1];
    let mut s = 0;
    for &len in segs {
        for (k, o) in out.iter_mut().enumerate() {
            for t in 0..len.saturating_sub(k) {
                *o += v[s + t] * v[s + t + k];
            }
        }
        s += len;
    }
    out
}

#[test]
fn blocked_lag_products_equal_the_brute_force_sums_at_every_block_and_segment_edge() {
    use ident_ls::lagsum::{lagged_products_with, LagSumForm};
    let v = series(2000, 3);
    // a segment shorter than one block, one of many blocks with a ragged end, one shorter
    // than the lags, one of a single sample
    let segs = [100, 1750, 30, 1, 119];
    for (cap, n) in [
        (48, 64),
        (63, 64),
        (60, 128),
        (200, 256),
        (200, 1024),
        (1999, 4096),
    ] {
        let blocked = lagged_products_with(&v, &segs, cap, LagSumForm::Blocks(n));
        let brute = brute_products(&v, &segs, cap);
        let scale = brute[0];
        for (k, (b, r)) in blocked.iter().zip(&brute).enumerate() {
            assert!(
                (b - r).abs() <= 1e-12 * scale,
                "cap {cap}, transform {n}, lag {k}: {b} vs {r}"
            );
        }
    }
}

#[test]
fn blocked_quadratic_forms_equal_the_brute_force_sums_and_are_symmetric() {
    use ident_ls::lagsum::{quadratic_forms_with, LagSumForm};
    let cols: Vec<Vec<f64>> = (0..3).map(|j| series(1300, 20 + j)).collect();
    let segs = [350, 40, 1, 909];
    for (lags, n) in [
        (13, 32),
        (15, 32),
        (48, 128),
        (120, 256),
        (120, 2048),
        (600, 2048),
    ] {
        let acov: Vec<f64> = (0..lags).map(|k| (-(k as f64) / 30.0).exp()).collect();
        let blocked = quadratic_forms_with(&cols, &acov, &segs, LagSumForm::Blocks(n));
        let brute = brute_forms(&cols, &acov, &segs);
        let scale = brute.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, (b, r)) in blocked.iter().zip(&brute).enumerate() {
            assert!(
                (b - r).abs() <= 1e-12 * scale,
                "{lags} lags, transform {n}, entry {i}: {b} vs {r}"
            );
        }
        for a in 0..3 {
            for c in 0..3 {
                assert_eq!(blocked[a * 3 + c].to_bits(), blocked[c * 3 + a].to_bits());
            }
        }
    }
}

#[test]
fn records_within_one_transform_keep_the_one_transform_sums_bit_for_bit() {
    use ident_ls::lagsum::{
        lagged_products_with, quadratic_forms_with, LagSumForm, WHOLE_MAX_TRANSFORM,
    };
    // the longest segment whose transform is still whole at the cap of 1000 lags, and a
    // Table-1-sized one
    let longest = WHOLE_MAX_TRANSFORM - 1001;
    for len in [5000, longest] {
        let v = series(len, 5);
        let bits = |x: Vec<f64>| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(lagged_products(&v, &[len], 1000)),
            bits(lagged_products_with(&v, &[len], 1000, LagSumForm::Whole))
        );
        let cols = vec![v.clone(), series(len, 6)];
        let acov: Vec<f64> = (0..1001).map(|k| (-(k as f64) / 300.0).exp()).collect();
        assert_eq!(
            bits(quadratic_forms(&cols, &acov, &[len])),
            bits(quadratic_forms_with(
                &cols,
                &acov,
                &[len],
                LagSumForm::Whole
            ))
        );
    }
}

#[test]
fn long_records_summed_in_blocks_agree_with_one_transform() {
    use ident_ls::lagsum::{lagged_products_with, quadratic_forms_with, LagSumForm};
    // past the one-transform limit: the automatic form sums in blocks
    let len = 70_000;
    let v = series(len, 8);
    let auto = lagged_products(&v, &[len], 1000);
    let whole = lagged_products_with(&v, &[len], 1000, LagSumForm::Whole);
    for (k, (a, w)) in auto.iter().zip(&whole).enumerate() {
        assert!((a - w).abs() <= 1e-12 * whole[0], "lag {k}: {a} vs {w}");
    }
    let cols = vec![v.clone(), series(len, 9), series(len, 10)];
    let acov: Vec<f64> = (0..1001).map(|k| (-(k as f64) / 300.0).exp()).collect();
    let auto = quadratic_forms(&cols, &acov, &[len]);
    let whole = quadratic_forms_with(&cols, &acov, &[len], LagSumForm::Whole);
    let scale = whole.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (a, w)) in auto.iter().zip(&whole).enumerate() {
        assert!((a - w).abs() <= 1e-12 * scale, "entry {i}: {a} vs {w}");
    }
}

/// The crate's dot product as documented: four accumulators over chunks of four, the lanes
/// added pairwise, then the remainder in order.
fn dot4(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let mut acc = [0.0f64; 4];
    for i in 0..n / 4 {
        for j in 0..4 {
            acc[j] += a[4 * i + j] * b[4 * i + j];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for t in 4 * (n / 4)..n {
        s += a[t] * b[t];
    }
    s
}

#[test]
fn direct_lag_products_in_groups_have_the_bits_of_one_dot_per_lag() {
    use ident_ls::lagsum::direct_lag_products;
    let v = series(400, 11);
    // segments of every length near a group of eight lags, ragged chunk remainders
    let segs = [1, 3, 8, 9, 13, 47, 48, 55, 56, 57, 103];
    for lags in [0..48, 0..8, 5..48, 40..48, 3..4, 10..30] {
        let got = direct_lag_products(&v[..segs.iter().sum()], &segs, lags.clone());
        for (k, g) in lags.clone().zip(&got) {
            let mut want = 0.0;
            let mut s = 0;
            for &len in &segs {
                if len > k {
                    want += dot4(&v[s..s + len - k], &v[s + k..s + len]);
                }
                s += len;
            }
            assert_eq!(
                g.to_bits(),
                want.to_bits(),
                "lags {lags:?}, lag {k}: {g} vs {want}"
            );
        }
    }
}

#[test]
fn long_records_past_the_cross_limit_sum_output_errors_lags_in_blocks_as_one_transform_does() {
    use ident_ls::lagsum::{
        cross_quadratic_forms_with, lagged_cross_products_with, LagSumForm,
        CROSS_WHOLE_MAX_TRANSFORM,
    };
    // a segment just past the multi-output sums' one-transform limit, and a short one
    let len = CROSS_WHOLE_MAX_TRANSFORM;
    let segs = [len, 3000];
    let n = len + 3000;
    let ch: Vec<Vec<f64>> = (0..2).map(|j| series(n, 60 + j)).collect();
    let auto = lagged_cross_products(&ch, &segs, 1000);
    let whole = lagged_cross_products_with(&ch, &segs, 1000, LagSumForm::Whole);
    let scale = whole[0].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (l, (a, w)) in auto.iter().zip(&whole).enumerate() {
        for (x, y) in a.iter().zip(w) {
            assert!((x - y).abs() <= 1e-12 * scale, "lag {l}: {x} vs {y}");
        }
    }
    let cols: Vec<Vec<f64>> = (0..4).map(|j| series(n, 70 + j)).collect();
    // asymmetric at every lag but 0 (K(0) = K(0)', as a cross-covariance at lag 0 is)
    let kernel: Vec<Vec<f64>> = (0..=1000)
        .map(|k| {
            let e = (-(k as f64) / 200.0).exp();
            let lower = if k == 0 { 0.4 * e } else { -0.3 * e };
            vec![e, 0.4 * e, lower, 0.6 * e]
        })
        .collect();
    let auto = cross_quadratic_forms(&cols, 2, 2, &kernel, &segs);
    let whole = cross_quadratic_forms_with(&cols, 2, 2, &kernel, &segs, LagSumForm::Whole);
    let scale = whole.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (e, (a, w)) in auto.iter().zip(&whole).enumerate() {
        assert!((a - w).abs() <= 1e-12 * scale, "entry {e}: {a} vs {w}");
    }
}
