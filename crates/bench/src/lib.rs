//! aeroid's criterion benchmarks, in `benches/` (one per stage: signals, closed loop,
//! estimation, output error, design, validation, the whole campaign). The library is empty;
//! run `cargo bench -p aeroid-bench --features bench [--bench NAME]`. Figures and their
//! commands are in docs/PERFORMANCE.md.

use ident_ls::{EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;

/// The estimation benches' record: `n` samples at 50 Hz of a short-period model driven by two
/// sines, with sensor noise (seeded); `qdot` recorded when `with_qdot`, else differentiated.
pub fn record(n: usize, with_qdot: bool) -> Manoeuvre {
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

/// The estimation benches' model: Z (az/V0 on alpha, elevator, bias) and M (qdot on alpha,
/// q, elevator, bias).
pub fn spec() -> EstimationSpec {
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
