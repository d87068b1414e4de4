//! `aeroid compat`: the kinematic consistency of an identification file's records.

use std::process::Command;

use crate::support;
use support::{assert_success, good_csv, repo, BIN, IDENT};

#[test]
fn attas_records_show_the_vane_lever_arm_in_text_and_json() {
    let ident = repo().join("configs/attas/attas-ls.toml");
    let o = Command::new(BIN)
        .arg("compat")
        .arg(&ident)
        .output()
        .unwrap();
    assert_success(&o);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("x_alpha_m"), "{text}");
    assert!(text.contains("m ahead of it"), "{text}");

    let o = Command::new(BIN)
        .args(["compat", "--json"])
        .arg(&ident)
        .output()
        .unwrap();
    assert_success(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["samples"], 1252);
    let alpha = &v["equations"][0];
    assert_eq!(alpha["name"], "alpha");
    assert_eq!(alpha["parameters"][0]["name"], "x_alpha_m");
    let x = alpha["parameters"][0]["estimate"].as_f64().unwrap();
    assert!((12.0..13.6).contains(&x), "{x}");
    assert!(!v["warnings"].as_array().unwrap().is_empty());
}

/// Runs `aeroid COMMAND FILE`, which must fail as bad input: exit status 2, nothing on stdout,
/// one line on stderr (returned).
fn bad_input_line(command: &str, file: &std::path::Path) -> String {
    let o = Command::new(BIN).arg(command).arg(file).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

#[test]
fn a_record_without_the_kinematic_signals_is_one_line_naming_file_and_signal() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rec.csv"), good_csv(200)).unwrap();
    let ident = dir.path().join("ident.toml");
    std::fs::write(&ident, IDENT).unwrap();
    let err = bad_input_line("compat", &ident);
    assert!(err.contains("ident.toml") && err.contains("theta"), "{err}");
}

fn identify_json(path: &std::path::Path) -> serde_json::Value {
    let o = Command::new(BIN)
        .args(["identify", "--json"])
        .arg(path)
        .output()
        .unwrap();
    assert_success(&o);
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn alpha_referred_from_the_vane_gives_the_z_derivatives_of_the_az_form() {
    let vane = identify_json(&repo().join("configs/attas/attas-ls-vane.toml"));
    let az = identify_json(&repo().join("configs/attas/attas-ls-az.toml"));
    let raw = identify_json(&repo().join("configs/attas/attas-ls.toml"));
    let z = |v: &serde_json::Value| v["parameters"]["Z_alpha"]["estimate"].as_f64().unwrap();
    assert!(
        (z(&vane) / z(&az) - 1.0).abs() < 0.02,
        "{} vs {}",
        z(&vane),
        z(&az)
    );
    assert!(
        (z(&raw) / z(&az) - 1.0).abs() > 0.4,
        "{} vs {}",
        z(&raw),
        z(&az)
    );
}

#[test]
fn a_vane_position_out_of_range_names_the_key() {
    let src = std::fs::read_to_string(repo().join("configs/attas/attas-ls-vane.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let data = repo().join("tests/data/attas").display().to_string();
    let text = src
        .replace("alpha_vane_ahead_m = 12.75", "alpha_vane_ahead_m = 1e6")
        .replace("../../tests/data/attas", &data);
    let ident = dir.path().join("vane.toml");
    std::fs::write(&ident, text).unwrap();
    let err = bad_input_line("identify", &ident);
    assert!(
        err.contains("vane.toml") && err.contains("data.alpha_vane_ahead_m"),
        "{err}"
    );
}
