//! Sampling cost of the excitation generators (a 50 s record at 100 Hz).

use criterion::{criterion_group, criterion_main, Criterion};
use excitation::{Excitation, Schedule};
use std::hint::black_box;

fn bench_signals(c: &mut Criterion) {
    let a = 20.0_f64.to_radians();
    let cases = [
        (
            "sweep_linear_50s_100hz",
            Excitation::Sweep {
                amplitude: a,
                start_s: 0.0,
                start_rad_s: 1.5,
                end_rad_s: 0.15,
                duration_s: 50.0,
                schedule: Schedule::Linear,
            },
        ),
        (
            "sweep_log_50s_100hz",
            Excitation::Sweep {
                amplitude: a,
                start_s: 0.0,
                start_rad_s: 1.5,
                end_rad_s: 0.15,
                duration_s: 50.0,
                schedule: Schedule::Logarithmic,
            },
        ),
        (
            "3211_50s_100hz",
            Excitation::ThreeTwoOneOne {
                amplitude: a,
                start_s: 1.0,
                step_s: 1.0,
            },
        ),
    ];
    let mut out = vec![0.0; 5000];
    for (name, e) in cases {
        c.bench_function(name, |b| {
            b.iter(|| {
                black_box(&e).sample_into(black_box(100.0), &mut out);
                black_box(&out);
            })
        });
    }
}

criterion_group!(benches, bench_signals);
criterion_main!(benches);
