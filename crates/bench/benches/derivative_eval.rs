//! One derivative evaluation of the nonlinear airframe (`Airframe::evaluate`, the inner loop
//! of every simulation: four per RK4 step), and the same through libm's `sin_cos` and `pow`
//! (`Airframe::evaluate_libm`, the evaluation before issue 19's fast functions).
//!
//! Each iteration evaluates 1000 states around the research trim (alpha, gamma, altitude and
//! airspeed varied as in a flight test), so the figure per evaluation is the time / 1000.
//!
//! Group `rk4_chain`: 5000 dependent RK4 steps (one `evaluate` and three `derivative`s each,
//! the elevator moving) of one state, and of 4 and 8 states side by side in the lanes of
//! `rk4_step_from_lanes` (issue 19: the chain's latency, not its arithmetic, sets the time
//! of one state). The figure per state-step is the time / (5000 x lanes).

use aero_model::{research_trim, State, StateLanes, Trim};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let t = research_trim().unwrap();
    let x0 = t.state;
    let states: Vec<(State, f64)> = (0..1000)
        .map(|k| {
            let s = (k as f64 * 0.37).sin();
            let c = (k as f64 * 0.23).cos();
            (
                State {
                    airspeed_mps: x0.airspeed_mps + 3.0 * s,
                    alpha_rad: x0.alpha_rad + 0.05 * c,
                    q_rad_s: 0.1 * s * c,
                    theta_rad: x0.theta_rad + 0.08 * s,
                    altitude_m: x0.altitude_m + 40.0 * c,
                },
                t.elevator_rad + 0.02 * s,
            )
        })
        .collect();
    let af = &t.airframe;
    let mut g = c.benchmark_group("derivative_eval");
    g.throughput(Throughput::Elements(states.len() as u64));
    g.bench_function("evaluate_1000_states", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (x, de) in black_box(&states) {
                let e = af.evaluate(x, *de);
                acc += e.xdot[0] + e.xdot[1] + e.xdot[2] + e.az_mps2;
            }
            acc
        })
    });
    g.bench_function("evaluate_libm_1000_states", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (x, de) in black_box(&states) {
                let e = af.evaluate_libm(x, *de);
                acc += e.xdot[0] + e.xdot[1] + e.xdot[2] + e.az_mps2;
            }
            acc
        })
    });
    g.finish();

    let mut g = c.benchmark_group("rk4_chain");
    g.bench_function("one_state_5000_steps", |b| {
        b.iter(|| rk4_chain::<1>(black_box(&t)))
    });
    g.bench_function("four_lanes_5000_steps", |b| {
        b.iter(|| rk4_chain::<4>(black_box(&t)))
    });
    g.bench_function("eight_lanes_5000_steps", |b| {
        b.iter(|| rk4_chain::<8>(black_box(&t)))
    });
    g.finish();
}

/// 5000 RK4 steps at 100 Hz of `L` states from trim, each lane's elevator a sine of its own
/// amplitude.
fn rk4_chain<const L: usize>(t: &Trim) -> StateLanes<L> {
    let af = &t.airframe;
    let dt = 0.01;
    let mut x: StateLanes<L> = t.state.to_array().map(|v| [v; L]);
    for k in 0..5000 {
        let s = (k as f64 * dt * 1.5).sin();
        let de: [f64; L] =
            std::array::from_fn(|l| t.elevator_rad + 0.02 * (1.0 + 0.1 * l as f64) * s);
        let e = af.evaluate_lanes(&x, &de);
        x = af.rk4_step_from_lanes(&x, &de, dt, &e.xdot);
    }
    x
}

criterion_group!(benches, bench);
criterion_main!(benches);
