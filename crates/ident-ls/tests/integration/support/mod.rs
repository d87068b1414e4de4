//! Shared by the ATTAS tests: the real records (tests/data/attas, source in its README) and
//! the published output-error estimates (tests/data/attas/published-oe.toml).

pub mod matwriter;

use ident_ls::{read_csv, ColumnSpec, Manoeuvre, Signal, Unit};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The folder of the ATTAS records.
pub fn attas_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/attas")
}

/// The columns of the ATTAS records as canonical signals.
pub fn attas_columns() -> Vec<ColumnSpec> {
    let c = |signal: Signal, column: &str, unit: &str| ColumnSpec {
        name: signal.name().to_string(),
        column: column.to_string(),
        unit: Unit::parse(unit).unwrap(),
        index: None,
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

/// Both manoeuvres.
pub fn attas_manoeuvres() -> Vec<Manoeuvre> {
    ["attas_elv1.csv", "attas_elv2.csv"]
        .iter()
        .map(|f| read_csv(&attas_dir().join(f), "t_s", &attas_columns()).unwrap())
        .collect()
}

/// The published output-error estimates, by parameter name.
pub fn published_oe() -> BTreeMap<String, f64> {
    let text = std::fs::read_to_string(attas_dir().join("published-oe.toml")).unwrap();
    toml::from_str(&text).unwrap()
}
