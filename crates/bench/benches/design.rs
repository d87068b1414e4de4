//! Criterion benches: the whole design procedure and its spectral building blocks.

use aero_model::linearise;
use criterion::{criterion_group, criterion_main, Criterion};
use fcs_law::{ControlLaw, FbwGains};
use spectral::{
    amplitude_at, amplitude_spectrum_padded, design, log_grid, term_responses, DesignOptions,
    Window,
};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let t = aero_model::research_trim().expect("trim");
    let law = ControlLaw::Fbw(FbwGains::default());
    let opts = DesignOptions::default();
    let mut g = c.benchmark_group("design");
    g.sample_size(10);
    g.bench_function("design_research_airliner_fbw", |b| {
        b.iter(|| design(black_box(&t), &law, &opts).expect("design"))
    });
    g.finish();
    let lin = linearise(&t).expect("linearise");
    let grid = log_grid(0.1, 10.0, 601).expect("grid");
    c.bench_function("term_responses_601", |b| {
        b.iter(|| term_responses(black_box(&lin), &grid).expect("responses"))
    });
    let x: Vec<f64> = (0..6000)
        .map(|k| (0.01 * k as f64 * (1.0 + 0.0002 * k as f64)).sin())
        .collect();
    c.bench_function("fft_6000_pad4", |b| {
        b.iter(|| {
            amplitude_spectrum_padded(black_box(&x), 0.01, Window::Rectangular, 24_000)
                .expect("fft")
        })
    });
    let g200 = log_grid(0.1, 10.0, 200).expect("grid");
    c.bench_function("fourier_at_6000x200", |b| {
        b.iter(|| amplitude_at(black_box(&x), 0.01, &g200).expect("ft"))
    });
}

criterion_group!(group, benches);
criterion_main!(group);
