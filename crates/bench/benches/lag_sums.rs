//! The coloured-residual lag sums at the cap of 1000 lags, one transform per segment against
//! overlap-save blocks, by record length: where [`ident_ls::lagsum::WHOLE_MAX_TRANSFORM`]
//! should sit (docs/PERFORMANCE.md, issue 19).
//!
//! ```text
//! cargo bench -p aeroid-bench --features bench --bench lag_sums
//! ```

use criterion::{criterion_group, criterion_main, Criterion};
use ident_ls::lagsum::{lagged_products_with, quadratic_forms_with, LagSumForm};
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
