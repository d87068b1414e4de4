use aero_model::sensors::N_CHANNELS;
use aero_model::{NoiseModel, NoiseSource};
use criterion::{criterion_group, criterion_main, Criterion};
use fcs_law::{simulate_closed_loop, simulate_closed_loop_batch, ControlLaw, FbwGains};

fn bench(c: &mut Criterion) {
    let t = aero_model::research_trim().unwrap();
    let dt = 0.01;
    let n = 5000;
    let loaded: Vec<f64> = (0..n)
        .map(|k| {
            let tau = k as f64 * dt;
            20f64.to_radians() * (1.5 * tau + (0.15 - 1.5) * tau * tau / 100.0).sin()
        })
        .collect();
    let law = ControlLaw::Fbw(FbwGains::default());
    let noise = NoiseModel {
        seed: 1,
        std: [
            0.1, 1e-3, 1e-3, 1e-3, 1.0, 0.05, 0.05, 0.05, 0.005, 1e-3, 0.0,
        ],
    };
    // the sensor draws of one block of 64 samples (the ten noisy channels above)
    let mut source = NoiseSource::new(noise);
    let mut draws = vec![[0.0; N_CHANNELS]; 64];
    c.bench_function("sensor_noise_block_of_64_samples", |b| {
        b.iter(|| source.fill(std::hint::black_box(&mut draws)))
    });
    c.bench_function("closed_loop_50s_100hz_fbw", |b| {
        b.iter(|| {
            simulate_closed_loop(&t, &law, std::hint::black_box(&loaded), dt, &noise).unwrap()
        })
    });
    // four flights of the same length flown side by side (one batched integration; compare
    // with four times the one-flight figure)
    let flights: Vec<&[f64]> = vec![&loaded; 4];
    let models: Vec<NoiseModel> = (1..=4)
        .map(|seed| {
            let mut m = noise;
            m.seed = seed;
            m
        })
        .collect();
    c.bench_function("closed_loop_batch_of_4_50s_100hz_fbw", |b| {
        b.iter(|| {
            simulate_closed_loop_batch(&t, &law, std::hint::black_box(&flights), dt, &models)
                .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
