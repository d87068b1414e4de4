//! Properties of the research airliner and its linear model.

use aero_model::*;

fn cond() -> TrimCondition {
    aero_model::RESEARCH_CONDITION
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn trim_is_an_equilibrium() {
    let t = trim(&research_airliner(), cond()).unwrap();
    let e = t.airframe.evaluate(&t.state, t.elevator_rad);
    for (i, v) in e.xdot[..3].iter().enumerate() {
        assert!(v.abs() < 1e-9, "state derivative {i} = {v}");
    }
    // level flight: the accelerometer reads about -g
    assert!((t.evaluation.az_mps2 + G0_MPS2).abs() < 0.1);
    // an open-loop run from trim stays at trim
    let rec = simulate_open_loop(
        &t.airframe,
        t.state,
        &vec![t.elevator_rad; 1000],
        0.01,
        None,
    )
    .unwrap();
    assert!((rec.airspeed_mps[999] - 68.0).abs() < 1e-6);
    assert!((rec.alpha_rad[999] - t.state.alpha_rad).abs() < 1e-9);
}

#[test]
fn research_airliner_meets_the_paper_derivatives_and_modes() {
    let t = trim(&research_airliner(), cond()).unwrap();
    let lin = linearise(&t).unwrap();
    let d = lin.derivatives();
    let targets = [
        ("Z_alpha", -0.45),
        ("M_alpha", -0.11),
        ("M_q", -0.37),
        ("Z_de", -0.02),
        ("M_de", -0.27),
    ];
    for (name, target) in targets {
        let v = d.get(name).unwrap();
        assert!(
            ((v - target) / target).abs() < 0.10,
            "{name} = {v}, paper {target}"
        );
    }
    let m = modes(&lin.a).unwrap();
    assert!(
        ((m.short_period.omega_rad_s - 0.54) / 0.54).abs() < 0.15,
        "{:?}",
        m.short_period
    );
    assert!(
        ((m.phugoid.omega_rad_s - 0.15) / 0.15).abs() < 0.15,
        "{:?}",
        m.phugoid
    );
    // relaxed but positive static stability, and speed stability in pitch
    assert!(d.m_alpha < 0.0 && d.m_v > 0.0);
}

#[test]
fn linear_and_nonlinear_doublet_responses_agree() {
    let t = trim(&research_airliner(), cond()).unwrap();
    let lin = linearise(&t).unwrap();
    let dt = 0.01;
    let n = 3000;
    let a = 1f64.to_radians();
    let du: Vec<f64> = (0..n)
        .map(|k| {
            if (100..300).contains(&k) {
                a
            } else if (300..500).contains(&k) {
                -a
            } else {
                0.0
            }
        })
        .collect();
    let de: Vec<f64> = du.iter().map(|u| t.elevator_rad + u).collect();
    let nl = simulate_open_loop(&t.airframe, t.state, &de, dt, None).unwrap();
    let l = lin.simulate(dt, [0.0; 4], &du);
    for (out, nl_col, ref_val) in [
        (Output::Alpha, &nl.alpha_rad, t.state.alpha_rad),
        (Output::Q, &nl.q_rad_s, 0.0),
    ] {
        let lin_col = l.channel(out);
        let nl_dev: Vec<f64> = nl_col.iter().map(|v| v - ref_val).collect();
        let diff: Vec<f64> = nl_dev.iter().zip(&lin_col).map(|(a, b)| a - b).collect();
        let rel = rms(&diff) / rms(&nl_dev);
        assert!(
            rel < 0.02,
            "{out:?}: linear vs nonlinear differ by {:.2} % RMS",
            100.0 * rel
        );
    }
    // and the nonlinear model is not linear: a 5x larger doublet does not scale by 5 exactly
    let de5: Vec<f64> = du.iter().map(|u| t.elevator_rad + 5.0 * u).collect();
    let nl5 = simulate_open_loop(&t.airframe, t.state, &de5, dt, None).unwrap();
    let k = 400;
    let ratio = (nl5.alpha_rad[k] - t.state.alpha_rad) / (nl.alpha_rad[k] - t.state.alpha_rad);
    assert!((ratio - 5.0).abs() > 1e-3, "ratio {ratio}");
}

#[test]
fn discretisation_matches_fine_rk4_of_the_linear_model() {
    let t = trim(&research_airliner(), cond()).unwrap();
    let lin = linearise(&t).unwrap();
    let dt = 0.1;
    let dm = lin.discretise(dt);
    let x0 = [1.0, 0.01, 0.0, 0.0];
    let u = 0.02;
    // reference: RK4 with 1000 sub-steps
    let mut x = x0;
    let h = dt / 1000.0;
    let f = |x: &[f64; 4]| {
        let mut d = [0.0; 4];
        for i in 0..4 {
            d[i] = (0..4).map(|j| lin.a[i][j] * x[j]).sum::<f64>() + lin.b[i] * u;
        }
        d
    };
    for _ in 0..1000 {
        let k1 = f(&x);
        let x2: [f64; 4] = std::array::from_fn(|i| x[i] + h / 2.0 * k1[i]);
        let k2 = f(&x2);
        let x3: [f64; 4] = std::array::from_fn(|i| x[i] + h / 2.0 * k2[i]);
        let k3 = f(&x3);
        let x4: [f64; 4] = std::array::from_fn(|i| x[i] + h * k3[i]);
        let k4 = f(&x4);
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    let y = dm.step(&x0, u);
    for i in 0..4 {
        assert!(
            (y[i] - x[i]).abs() < 1e-10,
            "state {i}: {} vs {}",
            y[i],
            x[i]
        );
    }
}

#[test]
fn untrimmable_conditions_are_clear_errors() {
    let ac = research_airliner();
    let slow = trim(
        &ac,
        TrimCondition {
            airspeed_mps: 35.0,
            ..cond()
        },
    )
    .unwrap_err();
    assert!(
        matches!(slow, AeroError::NoTrim { .. }) && slow.to_string().contains("too slow"),
        "{slow}"
    );
    let mut weak = ac.clone();
    weak.actuator.position_limit_rad = 0.1f64.to_radians();
    let e = trim(&weak, cond()).unwrap_err();
    assert!(e.to_string().contains("position limit"), "{e}");
    let mut neg = ac.clone();
    neg.mass.mass_kg = -1.0;
    let e = trim(&neg, cond()).unwrap_err();
    assert!(e.to_string().contains("mass.mass_kg"), "{e}");
    let e = trim(
        &ac,
        TrimCondition {
            airspeed_mps: f64::NAN,
            ..cond()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("airspeed"), "{e}");
}

#[test]
fn accelerometer_outputs_are_consistent_with_the_state_derivative() {
    // Vdot = axk - g sin(gamma) must hold at any state, by construction of the two.
    let t = trim(&research_airliner(), cond()).unwrap();
    let x = State {
        airspeed_mps: 70.0,
        alpha_rad: 0.1,
        q_rad_s: 0.05,
        theta_rad: 0.12,
        altitude_m: 900.0,
    };
    let e = t.airframe.evaluate(&x, 0.02);
    let gamma = x.theta_rad - x.alpha_rad;
    assert!((e.xdot[0] - (e.axk_mps2 - G0_MPS2 * gamma.sin())).abs() < 1e-12);
    // body accelerations rotate into the wind axes: axk = ax cos(a) + ... (specific force along V)
    let axk_from_body = e.ax_mps2 * x.alpha_rad.cos() + e.az_mps2 * x.alpha_rad.sin();
    assert!((axk_from_body - e.axk_mps2).abs() < 1e-9);
}

/// Samples appended in one block are the record of the same samples pushed one by one.
#[test]
fn a_block_of_samples_appends_the_record_pushes_would() {
    use aero_model::{FlightRecord, Sample, SampleBlock, SAMPLE_BLOCK};
    let samples: Vec<Sample> = (0..150)
        .map(|k| {
            let v = k as f64;
            Sample {
                t_s: v * 0.01,
                airspeed_mps: 68.0 + v,
                alpha_rad: 0.01 * v,
                q_rad_s: -v,
                theta_rad: 2.0 * v,
                altitude_m: 1000.0 - v,
                ax_mps2: v + 0.5,
                az_mps2: -9.8 - v,
                axk_mps2: 3.0 * v,
                nz_g: 1.0 + v,
                de_rad: -0.1 * v,
                de_loaded_rad: 0.2 * v,
                qdot_rad_s2: 4.0 * v,
                alphadot_rad_s: 5.0 * v,
            }
        })
        .collect();
    let mut pushed = FlightRecord::with_capacity(10);
    samples.iter().for_each(|s| pushed.push(s));
    let mut blocks = FlightRecord::default();
    let mut block = SampleBlock::default();
    for chunk in samples.chunks(SAMPLE_BLOCK) {
        for s in chunk {
            block.push(s);
        }
        assert_eq!(block.is_full(), chunk.len() == SAMPLE_BLOCK);
        blocks.append_block(&block);
        block.clear();
    }
    assert!(block.is_empty());
    blocks.append_block(&block);
    assert_eq!(blocks, pushed);
    assert_eq!(blocks.sample(149), samples[149]);
}

/// Each lane of a batched discrete step is bit for bit its model's `DiscreteModel::step`, over
/// many steps (so a lane reading another lane's matrix or state fails), for one to four lanes.
#[test]
fn discrete_lanes_step_each_model_as_alone() {
    use aero_model::{linearise, research_trim, DiscreteLanes, DiscreteModel};
    let l = linearise(&research_trim().unwrap()).unwrap();
    let models: Vec<DiscreteModel> = (0..4)
        .map(|k| {
            let mut m = l.clone();
            m.a[0][0] *= 1.0 + 0.3 * k as f64;
            m.a[2][1] -= 0.1 * k as f64;
            m.b[2] *= 1.0 - 0.2 * k as f64;
            m.discretise(0.02)
        })
        .collect();
    fn run<const L: usize>(models: [&DiscreteModel; L]) {
        let lanes = DiscreteLanes::new(models);
        let mut alone: [[f64; 4]; L] =
            std::array::from_fn(|l| [0.1 * l as f64, -0.01, 0.002 * l as f64, 0.03]);
        let mut x: [[f64; L]; 4] = std::array::from_fn(|i| std::array::from_fn(|l| alone[l][i]));
        for k in 0..3000 {
            let u = 0.02 * ((k as f64) * 0.013).sin();
            x = lanes.step(&x, u);
            for (l, a) in alone.iter_mut().enumerate() {
                *a = models[l].step(a, u);
                assert_eq!(
                    x.map(|v| v[l].to_bits()),
                    a.map(f64::to_bits),
                    "step {k}, lane {l}"
                );
            }
        }
    }
    run([&models[0]]);
    run([&models[1], &models[0]]);
    run([&models[2], &models[0], &models[3]]);
    run([&models[3], &models[2], &models[1], &models[0]]);
}
