//! Closed-loop properties of the research airliner under its laws (issue: virtual flight test).

use aero_model::{linearise, Channel, NoiseModel, Trim};
use fcs_law::{simulate_closed_loop, ClosedLoopLinear, ControlLaw, FbwGains, SimpleGains};

fn trimmed() -> Trim {
    aero_model::research_trim().unwrap()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// A 3211 with 2 s unit steps starting at 1 s (the shape of the paper's Fig. 3), 1 deg.
fn loaded_3211(dt: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 * dt - 1.0;
            let a = 1f64.to_radians();
            match t {
                t if t < 0.0 => 0.0,
                t if t < 6.0 => a,
                t if t < 10.0 => -a,
                t if t < 12.0 => a,
                t if t < 14.0 => -a,
                _ => 0.0,
            }
        })
        .collect()
}

fn deflection_rms_change(t: &Trim, law: &ControlLaw) -> f64 {
    let dt = 0.01;
    let loaded = loaded_3211(dt, 2000);
    let run = simulate_closed_loop(t, law, &loaded, dt, &NoiseModel::none()).unwrap();
    let de: Vec<f64> = run
        .truth
        .de_rad
        .iter()
        .map(|v| v - t.elevator_rad)
        .collect();
    (rms(&de) / rms(&loaded) - 1.0).abs()
}

#[test]
fn fbw_law_reshapes_a_loaded_3211_and_the_simple_law_does_not() {
    let t = trimmed();
    let fbw = deflection_rms_change(&t, &ControlLaw::Fbw(FbwGains::default()));
    let simple = deflection_rms_change(&t, &ControlLaw::Simple(SimpleGains::default()));
    let open = deflection_rms_change(&t, &ControlLaw::OpenLoop);
    assert!(
        fbw >= 0.30,
        "FBW changed the 3211's RMS by only {:.1} %",
        100.0 * fbw
    );
    assert!(
        simple <= 0.10,
        "the simple law changed the 3211's RMS by {:.1} %",
        100.0 * simple
    );
    // open loop: only the actuator lag acts
    assert!(
        open < 0.02,
        "open loop changed the RMS by {:.2} %",
        100.0 * open
    );
}

#[test]
fn fbw_closed_loop_short_period_is_well_damped() {
    let t = trimmed();
    let lin = linearise(&t).unwrap();
    let cl = ClosedLoopLinear::new(
        &lin,
        &ControlLaw::Fbw(FbwGains::default()),
        t.airframe.aircraft.actuator.time_constant_s,
    );
    let sp = cl
        .short_period()
        .expect("an oscillatory closed-loop short period");
    assert!(
        (0.6..=0.9).contains(&sp.damping),
        "closed-loop short-period damping {}",
        sp.damping
    );
    // faster than the open-loop short period: the law stiffens the relaxed airframe
    let open = aero_model::modes(&lin.a).unwrap().short_period;
    assert!(sp.omega_rad_s > open.omega_rad_s);
}

#[test]
fn the_linear_closed_loop_matches_the_nonlinear_one_for_small_inputs() {
    let t = trimmed();
    let lin = linearise(&t).unwrap();
    let law = ControlLaw::Fbw(FbwGains::default());
    let dt = 0.005;
    let n = 3000;
    let amp = 0.2f64.to_radians();
    let loaded: Vec<f64> = (0..n)
        .map(|k| {
            if (200..600).contains(&k) {
                amp
            } else if (600..1000).contains(&k) {
                -amp
            } else {
                0.0
            }
        })
        .collect();
    let run = simulate_closed_loop(&t, &law, &loaded, dt, &NoiseModel::none()).unwrap();
    let cl = ClosedLoopLinear::new(&lin, &law, t.airframe.aircraft.actuator.time_constant_s);
    // RK4 on the 6-state linear closed loop with the loaded signal held per sample.
    let f = |x: &[f64; 6], u: f64| {
        let mut d = [0.0; 6];
        for i in 0..6 {
            d[i] = (0..6).map(|j| cl.a[i][j] * x[j]).sum::<f64>() + cl.b[i] * u;
        }
        d
    };
    let mut x = [0.0; 6];
    let mut alpha_lin = Vec::with_capacity(n);
    for &u in &loaded {
        alpha_lin.push(x[1]);
        let add = |a: &[f64; 6], h: f64, b: &[f64; 6]| {
            let mut o = [0.0; 6];
            for i in 0..6 {
                o[i] = a[i] + h * b[i];
            }
            o
        };
        let k1 = f(&x, u);
        let k2 = f(&add(&x, dt / 2.0, &k1), u);
        let k3 = f(&add(&x, dt / 2.0, &k2), u);
        let k4 = f(&add(&x, dt, &k3), u);
        for i in 0..6 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let alpha_nl: Vec<f64> = run
        .truth
        .alpha_rad
        .iter()
        .map(|a| a - t.state.alpha_rad)
        .collect();
    let diff: Vec<f64> = alpha_nl
        .iter()
        .zip(&alpha_lin)
        .map(|(a, b)| a - b)
        .collect();
    let rel = rms(&diff) / rms(&alpha_nl);
    // the discrete loop has a one-sample transport delay that the continuous one lacks
    assert!(
        rel < 0.05,
        "nonlinear and linear closed loops differ by {:.2} % RMS",
        100.0 * rel
    );
}

#[test]
fn same_seed_same_record_other_seed_other_noise_zero_noise_is_truth() {
    let t = trimmed();
    let law = ControlLaw::Fbw(FbwGains::default());
    let loaded = loaded_3211(0.01, 800);
    let noise = NoiseModel::none()
        .with(Channel::Alpha, 1e-3)
        .with(Channel::Q, 1e-3)
        .with(Channel::Nz, 0.01);
    let a = simulate_closed_loop(&t, &law, &loaded, 0.01, &noise).unwrap();
    let b = simulate_closed_loop(&t, &law, &loaded, 0.01, &noise).unwrap();
    let c =
        simulate_closed_loop(&t, &law, &loaded, 0.01, &NoiseModel { seed: 7, ..noise }).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.measured.alpha_rad, c.measured.alpha_rad);
    let clean = simulate_closed_loop(&t, &law, &loaded, 0.01, &NoiseModel::none()).unwrap();
    assert_eq!(clean.measured, clean.truth);
    // the feedback uses the noisy sensors, so sensor noise reaches the elevator
    assert_ne!(a.truth.de_rad, clean.truth.de_rad);
}

#[test]
fn a_fast_large_input_hits_the_rate_limit_and_is_reported() {
    let t = trimmed();
    let dt = 0.01;
    // 20 deg square wave at 5 Hz: far beyond 60 deg/s
    let loaded: Vec<f64> = (0..400)
        .map(|k| if (k / 10) % 2 == 0 { 0.35 } else { -0.35 })
        .collect();
    let run =
        simulate_closed_loop(&t, &ControlLaw::OpenLoop, &loaded, dt, &NoiseModel::none()).unwrap();
    assert!(run.rate_limited_steps > 0);
    let rate = t.airframe.aircraft.actuator.rate_limit_rad_s;
    for w in run.truth.de_rad.windows(2) {
        assert!((w[1] - w[0]).abs() <= rate * dt * (1.0 + 1e-12));
    }
}

/// Every value of a record as bits (so that -0 and +0, or two NaNs, are told apart as `cmp`
/// of the written files would).
fn record_bits(r: &aero_model::FlightRecord) -> Vec<u64> {
    [
        &r.t_s,
        &r.airspeed_mps,
        &r.alpha_rad,
        &r.q_rad_s,
        &r.theta_rad,
        &r.altitude_m,
        &r.ax_mps2,
        &r.az_mps2,
        &r.axk_mps2,
        &r.nz_g,
        &r.de_rad,
        &r.de_loaded_rad,
        &r.qdot_rad_s2,
        &r.alphadot_rad_s,
    ]
    .iter()
    .flat_map(|c| c.iter().map(|v| v.to_bits()))
    .collect()
}

/// Both records of two runs are the same bits, and so are the limiters' counts.
fn assert_same_run(a: &fcs_law::ClosedLoopRun, b: &fcs_law::ClosedLoopRun, what: &str) {
    assert_eq!(a.truth.len(), b.truth.len(), "{what}");
    assert!(
        record_bits(&a.truth) == record_bits(&b.truth),
        "{what}: truth"
    );
    assert_same_measured(a, b, what);
}

/// The measured records bit for bit and the actuator's counts (what the sensors and the law
/// saw, whatever each run kept of the noise-free flight).
fn assert_same_measured(a: &fcs_law::ClosedLoopRun, b: &fcs_law::ClosedLoopRun, what: &str) {
    assert!(
        record_bits(&a.measured) == record_bits(&b.measured),
        "{what}: measured"
    );
    assert_eq!(
        (a.rate_limited_steps, a.position_limited_steps),
        (b.rate_limited_steps, b.position_limited_steps),
        "{what}"
    );
}

/// The one-flight loop as written before flights were batched (issue 19), from the public
/// pieces: the sample's check, the airframe's evaluation, the sensors' draw, the law on the
/// measured signals, the actuator, then the RK4 step with the deflection held.
fn flight_by_the_book(
    t: &Trim,
    law: &ControlLaw,
    loaded: &[f64],
    dt: f64,
    noise: &NoiseModel,
) -> Result<fcs_law::ClosedLoopRun, String> {
    let af = &t.airframe;
    let mut actuator = fcs_law::Actuator::new(af.aircraft.actuator, t.elevator_rad, dt);
    let mut sensors = aero_model::NoiseSource::new(*noise);
    let mut state = fcs_law::LawState::default();
    let mut measured = aero_model::FlightRecord::with_capacity(loaded.len());
    let mut truth = aero_model::FlightRecord::with_capacity(loaded.len());
    let rate_hz = 1.0 / dt;
    let mut x = t.state;
    for (k, &l) in loaded.iter().enumerate() {
        let time = k as f64 / rate_hz;
        aero_model::check_state(time, &x).map_err(|e| e.to_string())?;
        let de = actuator.position_rad();
        let e = af.evaluate(&x, de);
        let s_true = aero_model::sample_from(time, &x, de, l, &e);
        let s_meas = sensors.measure(&s_true);
        truth.push(&s_true);
        measured.push(&s_meas);
        let fb = fcs_law::Feedback {
            dalpha_rad: s_meas.alpha_rad - t.state.alpha_rad,
            q_rad_s: s_meas.q_rad_s,
            dnz_g: s_meas.nz_g - t.nz_g(),
        };
        let cmd = t.elevator_rad + law.command(&mut state, &fb, 0.0, dt) + l;
        actuator.step(cmd);
        x = af.rk4_step_from(&x, de, dt, &e.xdot);
    }
    Ok(fcs_law::ClosedLoopRun {
        measured,
        truth,
        truth_alpha_rad: Vec::new(),
        rate_limited_steps: actuator.rate_limited_steps,
        position_limited_steps: actuator.position_limited_steps,
    })
}

/// Flights flown as a batch are bit for bit the flights flown one by one, and those the
/// one-flight loop written out step by step, whatever the batch's size (1 to 6: a four-lane
/// pass, a remainder of one or two, a three-flight pass with an empty lane), the records'
/// lengths (including an empty one) and each flight's noise seed; a flight that diverges in
/// the middle of a batch is its own error and leaves the flights still flying unchanged. A
/// batch that keeps only the noise-free angle of attack (`Truth::AlphaOnly`) keeps its bits
/// and changes nothing else.
#[test]
fn a_batch_of_flights_is_bit_for_bit_the_flights_flown_alone() {
    let t = trimmed();
    let dt = 0.01;
    let fbw = ControlLaw::Fbw(FbwGains::default());
    let noise = |seed| NoiseModel {
        seed,
        std: [
            0.1, 1e-3, 1e-3, 1e-3, 1.0, 0.05, 0.05, 0.05, 0.005, 1e-3, 0.0,
        ],
    };
    let sweep = |n: usize, a_deg: f64| -> Vec<f64> {
        (0..n)
            .map(|k| {
                let tau = k as f64 * dt;
                a_deg.to_radians() * (1.5 * tau - 0.01 * tau * tau).sin()
            })
            .collect()
    };
    let loads: Vec<Vec<f64>> = vec![
        sweep(900, 5.0),
        sweep(700, 2.0),
        Vec::new(),
        // a 10 deg square wave of 0.2 s half-period: faster than the actuator's rate limit
        (0..901)
            .map(|k| if (k / 20) % 2 == 0 { 0.17 } else { -0.17 })
            .collect(),
        loaded_3211(dt, 1500),
        sweep(30, 1.0),
    ];
    // the square wave drives the actuator into its rate limit, so the counters compared are
    // not all zero
    let limited = flight_by_the_book(&t, &fbw, &loads[3], dt, &noise(1)).unwrap();
    assert!(limited.rate_limited_steps > 0);
    for law in [&fbw, &ControlLaw::OpenLoop] {
        for size in 1..=loads.len() {
            let batch: Vec<&[f64]> = loads[..size].iter().map(Vec::as_slice).collect();
            let models: Vec<NoiseModel> = (0..size as u64).map(|i| noise(10 + i)).collect();
            let runs = fcs_law::simulate_closed_loop_batch(&t, law, &batch, dt, &models).unwrap();
            assert_eq!(runs.len(), size);
            let lean = fcs_law::simulate_closed_loop_batch_keeping(
                &t,
                law,
                &batch,
                dt,
                &models,
                fcs_law::Truth::AlphaOnly,
            )
            .unwrap();
            for (i, run) in runs.iter().enumerate() {
                let what = format!("flight {i} of {size}");
                let alone = simulate_closed_loop(&t, law, batch[i], dt, &models[i]).unwrap();
                assert_same_run(run.as_ref().unwrap(), &alone, &what);
                // keeping only the noise-free alpha changes nothing else, and keeps its bits
                let lean = lean[i].as_ref().unwrap();
                assert!(
                    lean.truth.is_empty() && alone.truth_alpha_rad.is_empty(),
                    "{what}"
                );
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(lean.truth_alpha()),
                    bits(&alone.truth.alpha_rad),
                    "{what}"
                );
                assert_eq!(
                    bits(alone.truth_alpha()),
                    bits(&alone.truth.alpha_rad),
                    "{what}"
                );
                assert_same_measured(lean, &alone, &what);
                let book = flight_by_the_book(&t, law, batch[i], dt, &models[i]).unwrap();
                assert_same_run(&alone, &book, &what);
                assert_eq!(alone.truth.len(), batch[i].len());
            }
        }
    }
    // a flight that diverges while two others fly on: a statically unstable airframe flown
    // open loop, one flight pulled hard, one held at trim, one nudged gently
    let mut ac = aero_model::research_airliner();
    ac.aero.cm_alpha = 0.5;
    let t = aero_model::trim(&ac, aero_model::RESEARCH_CONDITION).unwrap();
    let wild = vec![-5f64.to_radians(); 3000];
    let calm = vec![0.0; 3000];
    let gentle = vec![1e-6; 2500];
    let batch: Vec<&[f64]> = vec![&calm, &wild, &gentle];
    let models = [noise(1), noise(2), noise(3)];
    let law = ControlLaw::OpenLoop;
    let runs = fcs_law::simulate_closed_loop_batch(&t, &law, &batch, dt, &models).unwrap();
    let alone = simulate_closed_loop(&t, &law, &wild, dt, &models[1]).unwrap_err();
    assert_eq!(runs[1].as_ref().unwrap_err().to_string(), alone.to_string());
    let book = flight_by_the_book(&t, &law, &wild, dt, &models[1]).unwrap_err();
    assert_eq!(alone.to_string(), book);
    let diverged_at_s = match alone {
        fcs_law::FcsError::Model(aero_model::AeroError::Diverged { t_s, .. }) => t_s,
        e => panic!("not a divergence: {e}"),
    };
    for i in [0, 2] {
        let alone = simulate_closed_loop(&t, &law, batch[i], dt, &models[i]).unwrap();
        // the others fly on well past the divergence
        assert!(
            alone.truth.len() as f64 * dt > diverged_at_s + 5.0,
            "{diverged_at_s} s"
        );
        assert_same_run(runs[i].as_ref().unwrap(), &alone, &format!("flight {i}"));
        let book = flight_by_the_book(&t, &law, batch[i], dt, &models[i]).unwrap();
        assert_same_run(&alone, &book, &format!("flight {i}"));
    }
    // a batch whose noise models do not match its flights is refused
    let e = fcs_law::simulate_closed_loop_batch(&t, &law, &batch, dt, &models[..2]).unwrap_err();
    assert!(
        matches!(
            e,
            fcs_law::FcsError::BatchShape {
                flights: 3,
                noise_models: 2
            }
        ),
        "{e}"
    );
}
