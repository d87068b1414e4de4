//! The real ATTAS elevator 3-2-1-1 records (tests/data/attas, source in its README).

use ident_ls::{estimate, EstimationSpec, OutputKind, Signal};

use crate::support::{attas_manoeuvres as manoeuvres, published_oe};

#[test]
fn attas_least_squares_signs_and_size() {
    let m = manoeuvres();
    assert_eq!(m[0].len(), 626);
    assert_eq!(m[1].len(), 626);
    let est = estimate(&m, &EstimationSpec::short_period(OutputKind::Alphadot)).unwrap();
    for (name, published) in published_oe() {
        let p = est.get(&name).unwrap();
        eprintln!(
            "{name:8} LS {:>10.5} +- {:.5} (coloured {:.5})   OE {published:>9.5}",
            p.estimate, p.std_error, p.std_error_colored
        );
    }
    for w in &est.warnings {
        eprintln!("warning: {w}");
    }
    for e in &est.equations {
        eprintln!("{e:?}");
    }
    for name in ["M_alpha", "M_de"] {
        let ls = est.get(name).unwrap().estimate;
        let oe = published_oe()[name];
        assert!(ls.signum() == oe.signum(), "{name}: {ls} vs {oe}");
        let ratio = ls / oe;
        assert!((0.5..=2.0).contains(&ratio), "{name}: {ls} vs {oe}");
    }
    for p in &est.parameters {
        assert!(p.std_error.is_finite() && p.std_error > 0.0);
        assert!(p.std_error_colored.is_finite() && p.std_error_colored > 0.0);
    }
    let m_fit = est.equation("M").unwrap();
    assert_eq!(m_fit.samples, 1252);
    assert!(m_fit.r_squared > 0.8, "{}", m_fit.r_squared);
}

#[test]
fn attas_az_variant_runs() {
    let m = manoeuvres();
    let est = estimate(&m, &EstimationSpec::short_period(OutputKind::AzOverV0)).unwrap();
    let v0 = est.airspeed_ref_mps;
    assert!((120.0..135.0).contains(&v0), "{v0}");
    // az/V0 on alpha is negative (more alpha, more lift, more negative az).
    assert!(est.get("Z_alpha").unwrap().estimate < 0.0);
    for p in &est.parameters {
        eprintln!(
            "{:8} {:>10.5} +- {:.5} (coloured {:.5})",
            p.name, p.estimate, p.std_error, p.std_error_colored
        );
    }
}

/// The az/V0 form and the alphadot form give different Z derivatives on ATTAS (Z_alpha about
/// -0.98 against -0.50). The difference is the signature of a lever arm between the angle-of-
/// attack and the accelerometer measurements: if alpha is sensed a distance `x` ahead of the
/// point the accelerometers refer to, `alphadot_vane = alphadot - (x / V) qdot`, and with
/// `qdot = M_alpha alpha + M_q q + M_de de + M_0` every Z derivative of the alphadot form is
/// shifted by `-(x / V0)` times its M counterpart. Two independent measurements of `x` agree:
/// the three derivative shifts, and the flight-path kinematics of the record itself
/// (`alphadot - q - f_zw / V - g cos(theta - alpha) / V` regressed on `qdot / V`).
#[test]
fn attas_az_and_alphadot_forms_differ_by_one_lever_arm() {
    let m = manoeuvres();
    let ad = estimate(&m, &EstimationSpec::short_period(OutputKind::Alphadot)).unwrap();
    let az = estimate(&m, &EstimationSpec::short_period(OutputKind::AzOverV0)).unwrap();
    let v0 = az.airspeed_ref_mps;
    let get = |e: &ident_ls::Estimates, n: &str| e.get(n).unwrap().estimate;
    let arms: Vec<f64> = ["alpha", "q", "de"]
        .iter()
        .map(|d| {
            let dz = get(&az, &format!("Z_{d}")) - get(&ad, &format!("Z_{d}"));
            // dz = (x / V0) M (the alphadot form carries -(x / V0) M, the az form none)
            v0 * dz / get(&ad, &format!("M_{d}"))
        })
        .collect();
    eprintln!("lever arm from Z_alpha, Z_q, Z_de shifts: {arms:?} m");
    for a in &arms {
        assert!((10.0..15.0).contains(a), "{arms:?}");
        assert!((a / arms[0] - 1.0).abs() < 0.1, "{arms:?}");
    }

    // The kinematics of the records, central differences of alpha (SI throughout).
    let g = 9.80665;
    let (mut rows, mut rhs) = (Vec::new(), Vec::new());
    for r in &m {
        let s = |sig| r.signal(sig).unwrap();
        let (alpha, q, theta) = (s(Signal::Alpha), s(Signal::Q), s(Signal::Theta));
        let (ax, azs, v, qd) = (
            s(Signal::Ax),
            s(Signal::Az),
            s(Signal::Airspeed),
            s(Signal::Qdot),
        );
        let dt = r.dt_s();
        for k in 2..r.len() - 2 {
            let alphadot = (-alpha[k + 2] + 8.0 * alpha[k + 1] - 8.0 * alpha[k - 1] + alpha[k - 2])
                / (12.0 * dt);
            let f_zw = -ax[k] * alpha[k].sin() + azs[k] * alpha[k].cos();
            let kin = q[k] + f_zw / v[k] + g * (theta[k] - alpha[k]).cos() / v[k];
            rows.push([qd[k] / v[k], 1.0]);
            rhs.push(alphadot - kin);
        }
    }
    let h = faer::Mat::<f64>::from_fn(rows.len(), 2, |i, j| rows[i][j]);
    let y = faer::Mat::<f64>::from_fn(rhs.len(), 1, |i, _| rhs[i]);
    use faer::linalg::solvers::SolveLstsq;
    let theta = h.qr().solve_lstsq(&y);
    let x_kin = -theta[(0, 0)];
    eprintln!("lever arm from the kinematics: {x_kin:.2} m");
    assert!((x_kin / arms[0] - 1.0).abs() < 0.05, "{x_kin} vs {arms:?}");
}
