//! Seeded sensor noise (moved from the unit tests).

use aero_model::{Channel, NoiseModel, NoiseSource};

#[test]
fn same_seed_same_noise_other_seed_other_noise() {
    let m = NoiseModel::none()
        .with(Channel::Alpha, 0.01)
        .with(Channel::Q, 0.02);
    let mut a = NoiseSource::new(m);
    let mut b = NoiseSource::new(m);
    let mut c = NoiseSource::new(NoiseModel { seed: 1, ..m });
    let da: Vec<_> = (0..100).map(|_| a.next_draw()).collect();
    let db: Vec<_> = (0..100).map(|_| b.next_draw()).collect();
    let dc: Vec<_> = (0..100).map(|_| c.next_draw()).collect();
    assert_eq!(da, db);
    assert_ne!(da, dc);
    assert!(da.iter().all(|d| d[Channel::Airspeed as usize] == 0.0));
}

#[test]
fn standard_deviation_is_as_asked() {
    let m = NoiseModel::none().with(Channel::Az, 0.5);
    let mut s = NoiseSource::new(m);
    let n = 20_000;
    let v: Vec<f64> = (0..n)
        .map(|_| s.next_draw()[Channel::Az as usize])
        .collect();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    assert!(mean.abs() < 0.02, "mean {mean}");
    assert!((sd - 0.5).abs() < 0.01, "sd {sd}");
}

#[test]
fn channels_are_independent_streams() {
    // Adding noise on Q must not change the Alpha draws.
    let m1 = NoiseModel::none().with(Channel::Alpha, 1.0);
    let m2 = m1.with(Channel::Q, 1.0);
    let mut a = NoiseSource::new(m1);
    let mut b = NoiseSource::new(m2);
    for _ in 0..50 {
        assert_eq!(
            a.next_draw()[Channel::Alpha as usize],
            b.next_draw()[Channel::Alpha as usize]
        );
    }
}

/// Blocks of draws (`fill`, of any sizes, one after another) are the draws one per sample
/// (`next_draw`) bit for bit, and a sample measured with a block's draw (`add_draw`) is the
/// sample `measure` gives.
#[test]
fn blocks_of_draws_are_the_draws_one_sample_at_a_time() {
    use aero_model::sensors::N_CHANNELS;
    use aero_model::Sample;
    let mut m = NoiseModel::none();
    for (i, ch) in Channel::ALL.iter().enumerate() {
        // every other channel noisy, with its own size; the rest silent
        if i % 2 == 0 {
            m = m.with(*ch, 0.01 * (i + 1) as f64);
        }
    }
    m.seed = 42;
    let mut one = NoiseSource::new(m);
    let mut blocks = NoiseSource::new(m);
    let mut by_sample = NoiseSource::new(m);
    let truth = Sample {
        airspeed_mps: 68.0,
        alpha_rad: -0.0,
        nz_g: 1.0,
        ..Sample::default()
    };
    for size in [1, 64, 7, 0, 130, 64, 3] {
        let mut d = vec![[f64::NAN; N_CHANNELS]; size];
        blocks.fill(&mut d);
        for row in &d {
            let expected = one.next_draw();
            assert_eq!(row.map(f64::to_bits), expected.map(f64::to_bits));
            let a = NoiseSource::add_draw(&truth, row);
            let b = by_sample.measure(&truth);
            assert_eq!(
                [
                    a.airspeed_mps,
                    a.alpha_rad,
                    a.nz_g,
                    a.q_rad_s,
                    a.de_loaded_rad
                ]
                .map(f64::to_bits),
                [
                    b.airspeed_mps,
                    b.alpha_rad,
                    b.nz_g,
                    b.q_rad_s,
                    b.de_loaded_rad
                ]
                .map(f64::to_bits)
            );
            assert_eq!(a, b);
        }
    }
}

/// The noise of every channel is `rand_distr`'s standard normal on `rand`'s Xoshiro256++,
/// seeded from the campaign seed and the channel's index as the module documents, times the
/// channel's standard deviation (zero where it is zero), whichever way it is drawn: blocks and
/// single draws interleaved, zero and non-zero deviations in one group of four channels.
#[test]
fn the_noise_is_rand_distr_s_standard_normal_on_rand_s_generator_per_channel() {
    use aero_model::sensors::N_CHANNELS;
    use rand::rngs::Xoshiro256PlusPlus;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;
    fn splitmix64(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    for seed in [0u64, 7, 1 << 33, u64::MAX] {
        let mut model = NoiseModel {
            seed,
            std: [0.0; N_CHANNELS],
        };
        // channel 2 and 9 without noise, one inside the first group of four, one in the last
        for (c, s) in model.std.iter_mut().enumerate() {
            *s = if c == 2 || c == 9 {
                0.0
            } else {
                0.01 * (c + 1) as f64
            };
        }
        let mut reference: Vec<Xoshiro256PlusPlus> = (0..N_CHANNELS as u64)
            .map(|i| Xoshiro256PlusPlus::seed_from_u64(splitmix64(seed ^ splitmix64(i + 1))))
            .collect();
        let expected = |c: usize, rng: &mut Vec<Xoshiro256PlusPlus>| -> f64 {
            if model.std[c] == 0.0 {
                0.0
            } else {
                let z: f64 = rng[c].sample(StandardNormal);
                model.std[c] * z
            }
        };
        let mut source = NoiseSource::new(model);
        for block in [1usize, 64, 3, 0, 200, 64] {
            let mut draws = vec![[f64::NAN; N_CHANNELS]; block];
            source.fill(&mut draws);
            for row in &draws {
                for (c, v) in row.iter().enumerate() {
                    assert_eq!(
                        v.to_bits(),
                        expected(c, &mut reference).to_bits(),
                        "channel {c}"
                    );
                }
            }
            let single = source.next_draw();
            for (c, v) in single.iter().enumerate() {
                assert_eq!(
                    v.to_bits(),
                    expected(c, &mut reference).to_bits(),
                    "channel {c}"
                );
            }
        }
    }
}
