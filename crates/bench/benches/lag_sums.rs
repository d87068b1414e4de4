//! The coloured-residual lag sums at the cap of 1000 lags, one transform per segment against
//! overlap-save blocks, by record length: where [`ident_ls::lagsum::WHOLE_MAX_TRANSFORM`]
//! should sit (docs/PERFORMANCE.md, issue 19).
//!
//! ```text
//! cargo bench -p aeroid-bench --features bench --bench lag_sums
//! ```

use criterion::{criterion_group, criterion_main, Criterion};
use ident_ls::lagsum::{
    cross_quadratic_forms_with, lagged_cross_products_with, lagged_products_with,
    quadratic_forms_with, LagSumForm,
};
use std::hint::black_box;

fn series(n: usize, seed: u64) -> Vec<f64> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let lags = 1000;
    let acov: Vec<f64> = (0..=lags).map(|k| (-(k as f64) / 300.0).exp()).collect();
    let mut g = c.benchmark_group("lag_sums");
    g.sample_size(10);
    for n in [
        5_000usize, 10_000, 15_000, 30_000, 60_000, 120_000, 1_000_000,
    ] {
        let v = series(n, 1);
        let cols: Vec<Vec<f64>> = (0..5).map(|j| series(n, 2 + j)).collect();
        for (name, form) in [
            ("whole", LagSumForm::Whole),
            ("blocks", LagSumForm::Blocks(8192)),
        ] {
            g.bench_function(format!("products_{n}_{name}"), |b| {
                b.iter(|| lagged_products_with(black_box(&v), &[n], lags, form))
            });
            g.bench_function(format!("forms_5_columns_{n}_{name}"), |b| {
                b.iter(|| quadratic_forms_with(black_box(&cols), &acov, &[n], form))
            });
        }
    }
    // output error's multi-output sums: three channels; two channels' sensitivities to three
    // parameters with a 2 x 2 matrix kernel
    let kernel: Vec<Vec<f64>> = (0..=lags)
        .map(|k| {
            let e = (-(k as f64) / 300.0).exp();
            let lower = if k == 0 { 0.3 * e } else { -0.2 * e };
            vec![e, 0.3 * e, lower, 0.5 * e]
        })
        .collect();
    for n in [15_000usize, 30_000, 120_000, 1_000_000] {
        let ch: Vec<Vec<f64>> = (0..3).map(|j| series(n, 10 + j)).collect();
        let g6: Vec<Vec<f64>> = (0..6).map(|j| series(n, 20 + j)).collect();
        for (name, form) in [
            ("whole", LagSumForm::Whole),
            ("blocks", LagSumForm::Blocks(8192)),
        ] {
            g.bench_function(format!("cross_products_3_channels_{n}_{name}"), |b| {
                b.iter(|| lagged_cross_products_with(black_box(&ch), &[n], lags, form))
            });
            g.bench_function(format!("cross_forms_2x3_{n}_{name}"), |b| {
                b.iter(|| cross_quadratic_forms_with(black_box(&g6), 2, 3, &kernel, &[n], form))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
