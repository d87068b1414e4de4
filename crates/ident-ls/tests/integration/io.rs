//! Units, CSV reading and its errors, manoeuvre checks, the differentiator.

use ident_ls::{
    read_csv, read_csv_bytes, ColumnSpec, Differentiation, IdentError, Manoeuvre, Signal, Unit,
};
use std::collections::BTreeMap;

#[test]
fn unit_conversions_match_their_definitions() {
    let pi = std::f64::consts::PI;
    let cases = [
        ("deg", 180.0, pi),
        ("rad", 1.5, 1.5),
        ("deg/s", 90.0, pi / 2.0),
        ("rad/s", 0.3, 0.3),
        ("deg/s^2", 360.0, 2.0 * pi),
        ("rad/s^2", 2.0, 2.0),
        ("m/s", 3.0, 3.0),
        ("ft/s", 1.0 / 0.3048, 1.0),
        ("kt", 3600.0, 1852.0),
        ("g", 2.0, 2.0 * aero_model::G0_MPS2),
        ("m/s^2", 1.0, 1.0),
        ("ft/s^2", 10.0, 3.048),
        ("Pa", 5.0, 5.0),
        // 1 lbf/ft^2 = 4.4482216152605 N / 0.09290304 m^2
        ("lbf/ft^2", 1.0, 4.448_221_615_260_5 / 0.092_903_04),
        ("kg/m^3", 1.2, 1.2),
        // 1 slug = 1 lbf s^2/ft = 4.4482216152605 / 0.3048 kg
        (
            "slug/ft^3",
            1.0,
            4.448_221_615_260_5 / 0.3048 / 0.3048f64.powi(3),
        ),
        ("N", 7.0, 7.0),
        ("lbf", 1.0, 4.448_221_615_260_5),
        ("m", 2.0, 2.0),
        ("ft", 1.0, 0.3048),
        ("deg/s2", 180.0, pi),
        ("kts", 1.0, 1852.0 / 3600.0),
    ];
    for (u, v, si) in cases {
        let unit = Unit::parse(u).unwrap();
        let got = unit.to_si(v);
        assert!((got - si).abs() <= 1e-9 * si.abs(), "{u}: {got} vs {si}");
    }
    assert!(matches!(
        Unit::parse("furlong"),
        Err(IdentError::UnknownUnit { .. })
    ));
    let e = Unit::parse("deg")
        .unwrap()
        .check_for(Signal::Airspeed)
        .unwrap_err();
    assert!(e.to_string().contains("airspeed"), "{e}");
    assert!(Unit::parse("kt")
        .unwrap()
        .check_for(Signal::Airspeed)
        .is_ok());
    assert!(Unit::parse("deg/s")
        .unwrap()
        .check_for(Signal::Alpha)
        .is_err());
}

fn cols(spec: &[(Signal, &str, &str)]) -> Vec<ColumnSpec> {
    spec.iter()
        .map(|(s, c, u)| ColumnSpec {
            name: s.name().to_string(),
            column: c.to_string(),
            unit: Unit::parse(u).unwrap(),
            index: None,
        })
        .collect()
}

fn csv_text(n: usize, dt: f64) -> String {
    let mut s = String::from("t_s,alpha_deg,q_dps\n");
    for i in 0..n {
        s.push_str(&format!(
            "{},{},{}\n",
            i as f64 * dt,
            2.0 + 0.1 * i as f64,
            0.5
        ));
    }
    s
}

fn err_of(text: &str) -> String {
    let c = cols(&[
        (Signal::Alpha, "alpha_deg", "deg"),
        (Signal::Q, "q_dps", "deg/s"),
    ]);
    read_csv_bytes("rec.csv", text.as_bytes(), "t_s", &c)
        .unwrap_err()
        .to_string()
}

#[test]
fn csv_reads_and_converts() {
    let c = cols(&[
        (Signal::Alpha, "alpha_deg", "deg"),
        (Signal::Q, "q_dps", "deg/s"),
    ]);
    let m = read_csv_bytes("rec.csv", csv_text(20, 0.04).as_bytes(), "t_s", &c).unwrap();
    assert_eq!(m.len(), 20);
    assert!((m.signal(Signal::Alpha).unwrap()[0] - 2f64.to_radians()).abs() < 1e-15);
    assert!((m.dt_s() - 0.04).abs() < 1e-12);
    // From a file too.
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("ident_ls_io_test.csv");
    std::fs::write(&path, csv_text(15, 0.1)).unwrap();
    let m = read_csv(&path, "t_s", &c).unwrap();
    assert_eq!(m.len(), 15);
    assert!(m.name.contains("ident_ls_io_test.csv"));
    let e = read_csv(&dir.join("no_such_file.csv"), "t_s", &c).unwrap_err();
    assert!(e.to_string().contains("no_such_file.csv"));
}

#[test]
fn csv_errors_name_file_column_and_row() {
    // Missing column.
    let e = err_of(&csv_text(20, 0.04).replace("q_dps", "qq"));
    assert!(
        e.contains("rec.csv") && e.contains("`q_dps`") && e.contains("no such column"),
        "{e}"
    );
    // Not a number at data row 5 (line 6).
    let mut lines: Vec<String> = csv_text(20, 0.04).lines().map(String::from).collect();
    lines[5] = "0.16,abc,0.5".into();
    let e = err_of(&(lines.join("\n") + "\n"));
    assert!(
        e.contains("rec.csv: column `alpha_deg`, data row 5 (line 6)") && e.contains("abc"),
        "{e}"
    );
    // NaN and infinity.
    lines[5] = "0.16,2.0,NaN".into();
    let e = err_of(&(lines.join("\n") + "\n"));
    assert!(
        e.contains("column `q_dps`, data row 5 (line 6)") && e.contains("not finite"),
        "{e}"
    );
    lines[5] = "0.16,inf,0.5".into();
    let e = err_of(&(lines.join("\n") + "\n"));
    assert!(e.contains("column `alpha_deg`, data row 5"), "{e}");
    // Non-increasing time at data row 8.
    let mut lines: Vec<String> = csv_text(20, 0.04).lines().map(String::from).collect();
    lines[8] = "0.24,2.0,0.5".into(); // row 7 has t = 0.24
    let e = err_of(&(lines.join("\n") + "\n"));
    assert!(
        e.contains("column `t_s`, data row 8 (line 9)") && e.contains("increase"),
        "{e}"
    );
    // Irregular time (a dropped sample) at data row 11.
    let text: String = csv_text(21, 0.04)
        .lines()
        .enumerate()
        .filter(|(i, _)| *i != 11)
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    let e = err_of(&text);
    assert!(
        e.contains("column `t_s`, data row 11") && e.contains("irregular"),
        "{e}"
    );
    // Empty file, header only, too few rows, ragged row.
    let e = err_of("");
    assert!(e.contains("rec.csv") && e.contains("empty"), "{e}");
    let e = err_of("t_s,alpha_deg,q_dps\n");
    assert!(e.contains("rec.csv") && e.contains("no data rows"), "{e}");
    let e = err_of(&csv_text(4, 0.04));
    assert!(e.contains("4 data rows"), "{e}");
    let e = err_of("t_s,alpha_deg,q_dps\n0,1,2\n0.1,1\n");
    assert!(e.contains("rec.csv") && e.contains("line 3"), "{e}");
    // A unit that does not fit its signal.
    let c = cols(&[(Signal::Airspeed, "alpha_deg", "deg")]);
    let e = read_csv_bytes("rec.csv", csv_text(20, 0.04).as_bytes(), "t_s", &c).unwrap_err();
    assert!(
        e.to_string().contains("airspeed") && e.to_string().contains("alpha_deg"),
        "{e}"
    );
}

#[test]
fn manoeuvre_checks_and_windows() {
    let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let a = vec![0.0; 50];
    let m = Manoeuvre::new(
        "m1",
        t.clone(),
        BTreeMap::from([(Signal::Alpha, a.clone())]),
    )
    .unwrap();
    let w = m.window(1.0, 2.0).unwrap();
    assert_eq!(w.len(), 11);
    assert!((w.t_s[0] - 1.0).abs() < 1e-12);
    let e = m.window(1.0, 1.5).unwrap_err().to_string();
    assert!(e.contains("m1") && e.contains("6 samples"), "{e}");
    let e = m.window(10.0, 20.0).unwrap_err().to_string();
    assert!(e.contains("0 samples"), "{e}");
    let mut bad = a.clone();
    bad[7] = f64::NAN;
    let e = Manoeuvre::new("m2", t.clone(), BTreeMap::from([(Signal::Q, bad)])).unwrap_err();
    assert!(e.to_string().contains("m2: column `q`, sample 8"), "{e}");
    let e = Manoeuvre::new(
        "m3",
        t.clone(),
        BTreeMap::from([(Signal::Q, vec![0.0; 49])]),
    )
    .unwrap_err();
    assert!(e.to_string().contains("49 values"), "{e}");
    let e = Manoeuvre::new("m4", t[..5].to_vec(), BTreeMap::new()).unwrap_err();
    assert!(e.to_string().contains("5 samples"), "{e}");
}

/// Interior error of the quadratic Savitzky-Golay slope on a sine, against the documented
/// leading-order gain error `(w dt)^2 (3m^2 + 3m - 1) / 30`.
#[test]
fn differentiator_on_a_sine() {
    let d = Differentiation::default();
    for (dt, omega) in [
        (0.05, 2.0),
        (0.05, 5.0),
        (0.04, 2.0),
        (0.04, 5.0),
        (0.01, 2.0),
        (0.01, 5.0),
        (0.02, 8.0),
    ] {
        let m = d.half_width(dt);
        let n = 1000;
        let y: Vec<f64> = (0..n).map(|i| (omega * i as f64 * dt).sin()).collect();
        let dy = d.differentiate(&y, dt).unwrap();
        let bound = omega * (omega * dt).powi(2) * (3 * m * m + 3 * m - 1) as f64 / 30.0;
        let mut max_err: f64 = 0.0;
        for i in m..n - m {
            let truth = omega * (omega * i as f64 * dt).cos();
            max_err = max_err.max((dy[i] - truth).abs());
        }
        // The error is the gain deficit: within 10 % of the leading-order term.
        assert!(
            max_err <= 1.1 * bound && max_err >= 0.8 * bound,
            "dt {dt} w {omega}: {max_err} vs {bound}"
        );
        assert!(
            bound / omega < 0.05,
            "documented: below 5 % in the rigid-body band"
        );
        // Edges: one-sided fits, still close for a slow sine.
        for i in (0..m).chain(n - m..n) {
            let truth = omega * (omega * i as f64 * dt).cos();
            assert!((dy[i] - truth).abs() < 0.1 * omega, "edge {i}");
        }
    }
    // The cut-off: a sine at the cut-off comes out at 1/sqrt(2) of the true derivative.
    let dt = 0.04;
    let wc = d.cutoff_rad_s(dt);
    let y: Vec<f64> = (0..2000).map(|i| (wc * i as f64 * dt).sin()).collect();
    let dy = d.differentiate(&y, dt).unwrap();
    let amp = dy[100..1900].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(
        (amp / wc - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01,
        "{}",
        amp / wc
    );
    // A linear ramp is differentiated exactly everywhere (edges included).
    let y: Vec<f64> = (0..30).map(|i| 3.0 * i as f64 * dt - 1.0).collect();
    for v in d.differentiate(&y, dt).unwrap() {
        assert!((v - 3.0).abs() < 1e-9);
    }
    // Too short a record is an error, not a panic.
    assert!(d.differentiate(&[1.0, 2.0], dt).is_err());
}

/// Long windows (a half window of seconds at a high rate: hundreds to thousands of points)
/// still fit the local polynomial: a polynomial of the fit's degree is differentiated exactly
/// at every sample, the one-sided edges included, and the same window gives the same
/// interior response as its continuous limit `|H|/w = 3 (sin x - x cos x) / x^3` predicts
/// for a slow sine.
#[test]
fn long_windows_differentiate_polynomials_exactly_at_every_sample() {
    for (half_window_s, dt, poly_order) in [(0.7, 0.01, 2), (2.0, 0.01, 2), (1.5, 0.002, 4)] {
        let d = Differentiation {
            half_window_s,
            poly_order,
        };
        let m = d.half_width(dt);
        assert!(
            2 * m + 1 > 129,
            "the window must be long: {} points",
            2 * m + 1
        );
        let n = 2 * (2 * m + 1);
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let span = t[n - 1];
        // a polynomial of the fit's degree in t / span (kept of order one)
        let coeffs = [0.3, -1.2, 0.8, 0.5, -0.4];
        let y: Vec<f64> = t
            .iter()
            .map(|ti| {
                let x = ti / span;
                (0..=poly_order).map(|j| coeffs[j] * x.powi(j as i32)).sum()
            })
            .collect();
        let dy = d.differentiate(&y, dt).unwrap();
        let mut worst: f64 = 0.0;
        for (i, ti) in t.iter().enumerate() {
            let x = ti / span;
            let truth: f64 = (1..=poly_order)
                .map(|j| j as f64 * coeffs[j] * x.powi(j as i32 - 1) / span)
                .sum();
            worst = worst.max((dy[i] - truth).abs());
        }
        assert!(worst < 1e-8, "{half_window_s} s at dt {dt}: error {worst}");
        // a slow sine: the interior gain is the continuous limit's at x = w m dt
        let omega = 0.5;
        let ys: Vec<f64> = t.iter().map(|ti| (omega * ti).sin()).collect();
        let dys = d.differentiate(&ys, dt).unwrap();
        let x = omega * m as f64 * dt;
        let gain = if poly_order <= 2 {
            3.0 * (x.sin() - x * x.cos()) / x.powi(3)
        } else {
            1.0
        };
        for i in m..n - m {
            let truth = omega * gain * (omega * t[i]).cos();
            assert!(
                (dys[i] - truth).abs() < 0.02 * omega,
                "{half_window_s} s: sample {i}: {} vs {truth}",
                dys[i]
            );
        }
    }
}

#[test]
#[ignore]
fn print_cutoffs() {
    let d = Differentiation::default();
    for hz in [25.0, 50.0, 100.0] {
        let dt = 1.0 / hz;
        let m = d.half_width(dt);
        let wc = d.cutoff_rad_s(dt);
        let e2 = (2.0 * dt).powi(2) * (3 * m * m + 3 * m - 1) as f64 / 30.0;
        let e5 = (5.0 * dt).powi(2) * (3 * m * m + 3 * m - 1) as f64 / 30.0;
        let e10 = (10.0 * dt).powi(2) * (3 * m * m + 3 * m - 1) as f64 / 30.0;
        eprintln!(
            "{hz} Hz m={m} wc={wc:.2} rad/s = {:.2} Hz; err 2: {:.3}% 5: {:.3}% 10: {:.3}%",
            wc / (2.0 * std::f64::consts::PI),
            100.0 * e2,
            100.0 * e5,
            100.0 * e10
        );
    }
}
