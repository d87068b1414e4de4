//! `estimate` on a 5000-sample record, two equations:
//! Z: az/V0 on alpha, elevator, bias; M: qdot on alpha, q, elevator, bias.

use criterion::{criterion_group, criterion_main, Criterion};
use ident_ls::{estimate, EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;
use std::hint::black_box;

fn record(n: usize, with_qdot: bool) -> Manoeuvre {
    let dt = 0.02;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let (mut a, mut q) = (0.0f64, 0.0f64);
    let mut sig: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    let (mut va, mut vq, mut vde, mut vaz, mut vqd, mut vv) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    for i in 0..n {
        let t = i as f64 * dt;
        let de = 0.02 * ((0.8 * t).sin() + 0.5 * (2.9 * t).sin()) - 0.03;
        let ad = -a + q - 0.1 * de;
        let qd = -4.0 * a - 1.5 * q - 6.0 * de;
        let noise = |r: &mut Xoshiro256PlusPlus, s: f64| s * r.sample::<f64, _>(StandardNormal);
        va.push(0.04 + a + noise(&mut rng, 1e-4));
        vq.push(q + noise(&mut rng, 1e-4));
        vde.push(de);
        vaz.push(-9.81 + 100.0 * (q - ad) + noise(&mut rng, 0.02));
        vqd.push(qd + noise(&mut rng, 1e-3));
        vv.push(100.0 + noise(&mut rng, 0.1));
        a += ad * dt;
        q += qd * dt;
    }
    sig.insert(Signal::Alpha, va);
    sig.insert(Signal::Q, vq);
    sig.insert(Signal::Elevator, vde);
    sig.insert(Signal::Az, vaz);
    sig.insert(Signal::Airspeed, vv);
    if with_qdot {
        sig.insert(Signal::Qdot, vqd);
    }
    Manoeuvre::new("bench", (0..n).map(|i| i as f64 * dt).collect(), sig).unwrap()
}

fn spec() -> EstimationSpec {
    use Regressor::*;
    EstimationSpec {
        equations: vec![
            EquationSpec {
                name: "Z".into(),
                output: OutputKind::AzOverV0,
                regressors: vec![Alpha, Elevator, Bias],
            },
            EquationSpec {
                name: "M".into(),
                output: OutputKind::Qdot,
                regressors: vec![Alpha, Q, Elevator, Bias],
            },
        ],
        airspeed_ref_mps: None,
        aircraft: None,
        differentiation: Default::default(),
        ..Default::default()
    }
}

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
    for n in [100_000usize, 1_000_000] {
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
