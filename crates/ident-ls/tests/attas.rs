//! The real ATTAS elevator 3-2-1-1 records (tests/data/attas, source in its README).

use ident_ls::{
    estimate, read_csv, ColumnSpec, EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor,
    Signal, Unit,
};
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/attas")
}

fn columns() -> Vec<ColumnSpec> {
    let c = |signal, column: &str, unit: &str| ColumnSpec {
        signal,
        column: column.to_string(),
        unit: Unit::parse(unit).unwrap(),
    };
    vec![
        c(Signal::Airspeed, "vtas_mps", "m/s"),
        c(Signal::Alpha, "alpha_deg", "deg"),
        c(Signal::Q, "q_dps", "deg/s"),
        c(Signal::Theta, "theta_deg", "deg"),
        c(Signal::Elevator, "de_deg", "deg"),
        c(Signal::Az, "az_mps2", "m/s^2"),
        c(Signal::Ax, "ax_mps2", "m/s^2"),
        c(Signal::Qdot, "qdot_dps2", "deg/s^2"),
        c(Signal::Density, "rho_kgpm3", "kg/m^3"),
    ]
}

fn manoeuvres() -> Vec<Manoeuvre> {
    ["attas_elv1.csv", "attas_elv2.csv"]
        .iter()
        .map(|f| read_csv(&data_dir().join(f), "t_s", &columns()).unwrap())
        .collect()
}

fn short_period(z_output: OutputKind) -> EstimationSpec {
    let regs = vec![
        Regressor::Alpha,
        Regressor::Q,
        Regressor::Elevator,
        Regressor::Bias,
    ];
    EstimationSpec {
        equations: vec![
            EquationSpec {
                name: "Z".into(),
                output: z_output,
                regressors: regs.clone(),
            },
            EquationSpec {
                name: "M".into(),
                output: OutputKind::Qdot,
                regressors: regs,
            },
        ],
        airspeed_ref_mps: None,
        aircraft: None,
        differentiation: Default::default(),
    }
}

/// Published output-error values (source README, Jategaonkar 2015 test case 11).
const PUBLISHED: [(&str, f64); 8] = [
    ("Z_0", -0.00899),
    ("Z_alpha", -0.48336),
    ("Z_q", 0.10420),
    ("Z_de", 0.67632),
    ("M_0", 0.47523),
    ("M_alpha", -4.92651),
    ("M_q", -2.00573),
    ("M_de", -7.20806),
];

#[test]
fn attas_least_squares_signs_and_size() {
    let m = manoeuvres();
    assert_eq!(m[0].len(), 626);
    assert_eq!(m[1].len(), 626);
    let est = estimate(&m, &short_period(OutputKind::Alphadot)).unwrap();
    for (name, published) in PUBLISHED {
        let p = est.get(name).unwrap();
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
        let oe = PUBLISHED.iter().find(|(n, _)| *n == name).unwrap().1;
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
    let est = estimate(&m, &short_period(OutputKind::AzOverV0)).unwrap();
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
