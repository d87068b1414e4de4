//! Output error on a 50 s record (2500 samples at 50 Hz): two states (alpha, q), eight
//! parameters, from the equation-error start to convergence, analytic sensitivities.
//! Also FTR and IV on the same record for comparison.

use criterion::{criterion_group, criterion_main, Criterion};
use ident_ls::{
    output_error, EstimationSpec, Manoeuvre, OutputErrorOptions, OutputKind, Sensitivities, Signal,
};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;
use std::hint::black_box;

fn record() -> (Manoeuvre, Vec<f64>) {
    let dt = 0.02;
    let n = 2501;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let f = |x: [f64; 2], de: f64| {
        [
            x[1] - 0.8 * x[0] + 0.05 * x[1] - 0.1 * de - 0.002,
            -4.0 * x[0] - 1.5 * x[1] - 6.0 * de + 0.05,
        ]
    };
    let de_of = |t: f64| 0.01 + 0.02 * ((0.9 * t).sin() * (0.13 * t).cos() + 0.4 * (2.7 * t).sin());
    let mut x = [0.01, 0.0];
    let mut s: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    let mut loaded = Vec::new();
    for i in 0..n {
        let t = i as f64 * dt;
        let de = de_of(t);
        loaded.push(de);
        s.entry(Signal::Alpha)
            .or_default()
            .push(x[0] + 0.002 * rng.sample::<f64, _>(StandardNormal));
        s.entry(Signal::Q)
            .or_default()
            .push(x[1] + 0.004 * rng.sample::<f64, _>(StandardNormal));
        s.entry(Signal::Elevator).or_default().push(de);
        let (u0, u1) = (de, de_of(t + dt));
        let um = 0.5 * (u0 + u1);
        let k1 = f(x, u0);
        let k2 = f([x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]], um);
        let k3 = f([x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]], um);
        let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1]], u1);
        for r in 0..2 {
            x[r] += dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
        }
    }
    let m = Manoeuvre::new("bench", (0..n).map(|i| i as f64 * dt).collect(), s).unwrap();
    (m, loaded)
}

fn spec() -> EstimationSpec {
    EstimationSpec::short_period(OutputKind::Alphadot)
}

fn bench(c: &mut Criterion) {
    let (mut m, loaded) = record();
    m.signals.insert(Signal::Loaded, loaded);
    let spec = spec();
    let ms = std::slice::from_ref(&m);
    let fit = output_error(ms, &spec, &OutputErrorOptions::default()).unwrap();
    assert!(fit.converged);
    eprintln!("output error: {} iterations", fit.iterations);
    c.bench_function("output_error_50s_analytic", |b| {
        b.iter(|| output_error(black_box(ms), &spec, &OutputErrorOptions::default()).unwrap())
    });
    let fd = OutputErrorOptions {
        sensitivities: Sensitivities::CentralDifference,
        ..Default::default()
    };
    c.bench_function("output_error_50s_central_difference", |b| {
        b.iter(|| output_error(black_box(ms), &spec, &fd).unwrap())
    });
    c.bench_function("ftr_50s", |b| {
        b.iter(|| ident_ls::ftr::estimate_ftr(black_box(ms), &spec, &Default::default()).unwrap())
    });
    c.bench_function("iv_50s", |b| {
        b.iter(|| ident_ls::iv::estimate_iv(black_box(ms), &spec, &Default::default()).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
