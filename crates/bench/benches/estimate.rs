//! `estimate` on a 5000-sample record, two equations:
//! Z: az/V0 on alpha, elevator, bias; M: qdot on alpha, q, elevator, bias.

use aeroid_bench::{record, spec};
use criterion::{criterion_group, criterion_main, Criterion};
use ident_ls::estimate;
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
