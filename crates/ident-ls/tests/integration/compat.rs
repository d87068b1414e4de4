//! The kinematic consistency check: silent on a consistent record of the nonlinear airframe,
//! and finding a vane lever arm, a pitch-rate bias and an along-track bias put into it; on the
//! real ATTAS records it finds the 12.8 m lever arm the two Z-equation forms disagree by.

use aero_model::{research_trim, simulate_open_loop};
use ident_ls::{check_kinematics, Differentiation, IdentError, Manoeuvre, Signal};
use std::collections::BTreeMap;

/// 60 s of the open-loop research airliner at 50 Hz: a 2 deg elevator doublet and a pulse,
/// everything at the c.g. (no sensor noise).
fn consistent() -> (aero_model::FlightRecord, f64) {
    let t = research_trim().unwrap();
    let dt = 0.02;
    let de: Vec<f64> = (0..3000)
        .map(|k| {
            let s = k as f64 * dt;
            let d: f64 = if (1.0..3.0).contains(&s) {
                2.0
            } else if (3.0..5.0).contains(&s) {
                -2.0
            } else if (20.0..24.0).contains(&s) {
                1.0
            } else {
                0.0
            };
            t.elevator_rad + d.to_radians()
        })
        .collect();
    let rec = simulate_open_loop(&t.airframe, t.state, &de, dt, None).unwrap();
    (rec, dt)
}

fn manoeuvre(
    rec: &aero_model::FlightRecord,
    alpha: Vec<f64>,
    q: Vec<f64>,
    ax: Vec<f64>,
) -> Manoeuvre {
    let signals = BTreeMap::from([
        (Signal::Alpha, alpha),
        (Signal::Q, q),
        (Signal::Theta, rec.theta_rad.clone()),
        (Signal::Airspeed, rec.airspeed_mps.clone()),
        (Signal::Ax, ax),
        (Signal::Az, rec.az_mps2.clone()),
        (Signal::Qdot, rec.qdot_rad_s2.clone()),
    ]);
    Manoeuvre::new("sim", rec.t_s.clone(), signals).unwrap()
}

#[test]
fn a_consistent_record_passes_the_check() {
    let (rec, _) = consistent();
    let m = manoeuvre(
        &rec,
        rec.alpha_rad.clone(),
        rec.q_rad_s.clone(),
        rec.ax_mps2.clone(),
    );
    let c = check_kinematics(&[m], &Differentiation::default()).unwrap();
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    // the differentiator leaves about 0.1 m at the input steps (below the reporting floor)
    let x = c.get("x_alpha_m").unwrap().estimate;
    assert!(x.abs() < 0.2, "{x}");
    assert!(c.get("b_q_rad_s").unwrap().estimate.abs() < 1e-6);
    assert!(c.get("b_v_mps2").unwrap().estimate.abs() < 1e-4);
    for e in &c.equations {
        // only the differentiator's error is left (rad/s, m/s^2)
        assert!(e.rms_before < 5e-4, "{e:?}");
    }
}

#[test]
fn a_vane_ahead_of_the_cg_is_found() {
    let (rec, _) = consistent();
    let x_vane = 8.0;
    let alpha: Vec<f64> = (0..rec.t_s.len())
        .map(|k| rec.alpha_rad[k] - x_vane * rec.q_rad_s[k] / rec.airspeed_mps[k])
        .collect();
    let m = manoeuvre(&rec, alpha, rec.q_rad_s.clone(), rec.ax_mps2.clone());
    let c = check_kinematics(&[m], &Differentiation::default()).unwrap();
    let x = c.get("x_alpha_m").unwrap();
    assert!((x.estimate - x_vane).abs() < 0.02 * x_vane, "{x:?}");
    assert!(
        x.std_error_colored > 0.0 && x.std_error_colored < 0.1,
        "{x:?}"
    );
    let e = &c.equations[0];
    assert!(e.rms_after < 0.1 * e.rms_before, "{e:?}");
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(c.warnings[0].contains(" m ahead"), "{}", c.warnings[0]);
}

#[test]
fn rate_and_specific_force_biases_are_found() {
    let (rec, _) = consistent();
    let b_q = 0.2f64.to_radians();
    let b_ax = 0.05;
    let q: Vec<f64> = rec.q_rad_s.iter().map(|q| q + b_q).collect();
    let ax: Vec<f64> = rec.ax_mps2.iter().map(|a| a + b_ax).collect();
    let m = manoeuvre(&rec, rec.alpha_rad.clone(), q, ax);
    let c = check_kinematics(&[m], &Differentiation::default()).unwrap();
    // thetadot - (q + b) = -b; the alpha equation sees -b too (and ax's share of f_zw)
    assert!((c.get("b_q_rad_s").unwrap().estimate + b_q).abs() < 1e-3 * b_q);
    assert!((c.get("b_alpha_rad_s").unwrap().estimate + b_q).abs() < 0.05 * b_q);
    // Vdot - (f_xw + b cos alpha) = -b cos alpha
    let bv = c.get("b_v_mps2").unwrap().estimate;
    assert!((bv + b_ax).abs() < 0.01 * b_ax, "{bv}");
    assert!(c.get("x_alpha_m").unwrap().estimate.abs() < 0.2);
    let w = c.warnings.join("\n");
    eprintln!("{w}");
    // the warnings name the sensor's bias with its sign (q reads 0.2 deg/s high, f_xw
    // 0.05 cos(alpha) m/s^2 high)
    assert!(w.contains("q reads +0.2000 deg/s"), "{w}");
    assert!(w.contains("f_xw reads +0.04"), "{w}");
    assert!(
        w.contains("pitch-rate bias") && w.contains("along-track"),
        "{w}"
    );
    assert!(!w.contains("lever") && !w.contains("same point"), "{w}");
}

#[test]
fn attas_alpha_is_sensed_about_13_m_ahead_of_the_accelerometers() {
    let m = crate::support::attas_manoeuvres();
    let c = check_kinematics(&m, &Differentiation::default()).unwrap();
    let x = c.get("x_alpha_m").unwrap();
    eprintln!("{c:#?}");
    assert!((12.0..13.6).contains(&x.estimate), "{x:?}");
    assert!(x.estimate > 10.0 * x.std_error_colored, "{x:?}");
    assert!(
        c.warnings.iter().any(|w| w.contains("ahead")),
        "{:?}",
        c.warnings
    );
    let e = &c.equations[0];
    assert!(e.rms_after < 0.8 * e.rms_before, "{e:?}");
}

#[test]
fn a_missing_signal_is_named() {
    let (rec, _) = consistent();
    let signals = BTreeMap::from([
        (Signal::Alpha, rec.alpha_rad.clone()),
        (Signal::Q, rec.q_rad_s.clone()),
        (Signal::Theta, rec.theta_rad.clone()),
        (Signal::Airspeed, rec.airspeed_mps.clone()),
        (Signal::Az, rec.az_mps2.clone()),
    ]);
    let m = Manoeuvre::new("no-ax", rec.t_s.clone(), signals).unwrap();
    match check_kinematics(&[m], &Differentiation::default()) {
        Err(IdentError::Spec(s)) => assert!(s.contains("ax") && s.contains("no-ax"), "{s}"),
        other => panic!("{other:?}"),
    }
    assert!(check_kinematics(&[], &Differentiation::default()).is_err());
}

#[test]
fn referring_attas_alpha_to_the_accelerometers_reconciles_the_two_z_forms() {
    use ident_ls::{estimate, refer_alpha, EstimationSpec, OutputKind};
    let raw = crate::support::attas_manoeuvres();
    let x = check_kinematics(&raw, &Differentiation::default())
        .unwrap()
        .get("x_alpha_m")
        .unwrap()
        .estimate;
    let moved: Vec<Manoeuvre> = raw.iter().map(|m| refer_alpha(m, x).unwrap()).collect();
    // the check now finds no lever arm
    let again = check_kinematics(&moved, &Differentiation::default()).unwrap();
    let x2 = again.get("x_alpha_m").unwrap();
    assert!(x2.estimate.abs() < 3.0 * x2.std_error_colored, "{x2:?}");
    assert!(!again.warnings.iter().any(|w| w.contains("same point")));
    // and the alphadot and az/V0 forms give the same Z derivatives
    let z = |ms: &[Manoeuvre], kind| {
        let e = estimate(ms, &EstimationSpec::short_period(kind)).unwrap();
        ["Z_alpha", "Z_q", "Z_de"].map(|n| e.get(n).unwrap().estimate)
    };
    let (ad0, az0) = (z(&raw, OutputKind::Alphadot), z(&raw, OutputKind::AzOverV0));
    let (ad1, az1) = (
        z(&moved, OutputKind::Alphadot),
        z(&moved, OutputKind::AzOverV0),
    );
    eprintln!("raw: alphadot {ad0:?} az {az0:?}\nmoved: alphadot {ad1:?} az {az1:?}");
    for k in 0..3 {
        let (before, after) = ((ad0[k] - az0[k]).abs(), (ad1[k] - az1[k]).abs());
        assert!(after < 0.15 * before, "{k}: {before} -> {after}");
    }
}

/// A 0.2 s recording lag on alpha (10 samples at 50 Hz), no lever arm: the check finds the
/// lag, prefers it over a lever arm, and does not tell the user to refer alpha by a vane.
#[test]
fn an_alpha_time_lag_is_found_and_preferred_over_a_lever_arm() {
    let (rec, dt) = consistent();
    let lag = 10usize;
    let alpha: Vec<f64> = (0..rec.alpha_rad.len())
        .map(|i| rec.alpha_rad[i.saturating_sub(lag)])
        .collect();
    let m = manoeuvre(&rec, alpha, rec.q_rad_s.clone(), rec.ax_mps2.clone());
    let c = check_kinematics(&[m], &Differentiation::default()).unwrap();
    let t = c.time_shift.as_ref().unwrap();
    assert!((t.alpha_lag_s - lag as f64 * dt).abs() < 1e-9, "{t:?}");
    assert!(
        t.preferred && t.rms_shifted < 0.5 * t.rms_lever_arm,
        "{t:?}"
    );
    let w = c.warnings.join("\n");
    assert!(w.contains("0.200 s later"), "{w}");
    assert!(!w.contains("alpha_vane_ahead_m"), "{w}");
}

/// On a record without a lag the best shift is none (the vane test above shows a planted
/// lever arm still reported as one).
#[test]
fn a_record_without_lag_has_no_time_shift_to_prefer() {
    let (rec, _) = consistent();
    let m = manoeuvre(
        &rec,
        rec.alpha_rad.clone(),
        rec.q_rad_s.clone(),
        rec.ax_mps2.clone(),
    );
    let c = check_kinematics(&[m], &Differentiation::default()).unwrap();
    let t = c.time_shift.as_ref().unwrap();
    assert_eq!(t.alpha_lag_s, 0.0, "{t:?}");
    assert!(!t.preferred);
}
