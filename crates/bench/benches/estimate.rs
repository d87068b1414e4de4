//! `estimate` on a 5000-sample record, two equations:
//! Z: az/V0 on alpha, elevator, bias; M: qdot on alpha, q, elevator, bias. And the spike check
//! every method runs on every channel (`quality::outliers`), on three kinds of channel.

use aeroid_bench::{record, spec};
use criterion::{criterion_group, criterion_main, Criterion};
use ident_ls::estimate;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let spec = spec();
    let m = [record(5000, true)];
    c.bench_function("estimate_5000_two_equations", |b| {
        b.iter(|| estimate(black_box(&m), black_box(&spec)).unwrap())
    });
    let md = [record(5000, false)];
    c.bench_function("estimate_5000_two_equations_qdot_differentiated", |b| {
        b.iter(|| estimate(black_box(&md), black_box(&spec)).unwrap())
    });
    // Scale: time must grow linearly with the record length (issue: hardening).
    let mut g = c.benchmark_group("estimate_scale");
    g.sample_size(10);
    for n in [10_000usize, 100_000, 1_000_000, 10_000_000] {
        let m = [record(n, false)];
        g.bench_function(
            format!("estimate_{n}_two_equations_qdot_differentiated"),
            |b| b.iter(|| estimate(black_box(&m), black_box(&spec)).unwrap()),
        );
    }
    g.finish();
    // The spike check on 5000 samples: a noisy sensor channel (settled by the bound of the
    // robust scale), a noise-free sweep (by the bound of the range), and a coarsely quantised
    // one (neither: the selections).
    let n = 5000;
    let sweep: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * 0.01;
            0.02 * (0.1 * t + 0.06 * t * t).sin()
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let noisy: Vec<f64> = sweep
        .iter()
        .map(|v| v + 1e-3 * rng.sample::<f64, _>(StandardNormal))
        .collect();
    let quantised: Vec<f64> = noisy.iter().map(|v| (v * 100.0).round() / 100.0).collect();
    let mut g = c.benchmark_group("spike_check");
    for (name, x) in [
        ("noisy", &noisy),
        ("sweep", &sweep),
        ("quantised", &quantised),
    ] {
        g.bench_function(format!("outliers_5000_{name}"), |b| {
            b.iter(|| ident_ls::quality::outliers(black_box(x)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
