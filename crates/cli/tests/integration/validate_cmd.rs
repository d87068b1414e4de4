//! `aeroid validate`: a campaign case (JSON keys of Table 2) and a measured record with a
//! chosen tolerance set.

use crate::support;

use std::process::Command;
use support::{assert_success, BIN};

/// Runs `aeroid` with `args` in the repository root.
fn aeroid(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .current_dir(support::repo())
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn campaign_case_validation_json_has_the_table2_keys() {
    let out = aeroid(&[
        "validate",
        "configs/campaigns/table1.toml",
        "--case",
        "row02 1.50-0.15 rad/s, 20 deg, T=50/50 s",
        "--json",
    ]);
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let val = &v["validation"];
    assert_eq!(val["passed"], true);
    let checks = val["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 6);
    for c in checks {
        for k in [
            "subject",
            "quantity",
            "reference",
            "model",
            "error",
            "unit",
            "tolerance",
            "passed",
        ] {
            assert!(!c[k].is_null(), "check without `{k}`: {c}");
        }
    }
}

#[test]
fn measured_record_validation_takes_a_tolerance_file() {
    let args = [
        "validate",
        "configs/attas/attas-ls.toml",
        "--against",
        "tests/data/attas/attas_elv2.csv",
    ];
    // The LS model of ATTAS fails CCAR-60 on the second record: the report is printed in
    // full, one line on stderr says so, and the exit status is 1.
    let default = aeroid(&args);
    assert_eq!(default.status.code(), Some(1));
    let text = String::from_utf8_lossy(&default.stdout);
    assert!(text.contains("CCAR-60") && text.contains("FAIL"), "{text}");
    let err = String::from_utf8_lossy(&default.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("validation FAILED") && err.contains("--no-fail"),
        "{err}"
    );
    // --no-fail: the same report, exit 0.
    let mut no_fail = args.to_vec();
    no_fail.push("--no-fail");
    let out = aeroid(&no_fail);
    assert_success(&out);
    assert_eq!(out.stdout, default.stdout);
    let mut with = args.to_vec();
    with.extend([
        "--no-fail",
        "--tolerances",
        "configs/tolerances/faa-part60.toml",
        "--json",
    ]);
    let out = aeroid(&with);
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["validation"]["tolerances"]
        .as_str()
        .unwrap()
        .contains("Part 60"));
    // per-channel statistics of a measured-data validation
    let ch = v["validation"]["channels"].as_array().unwrap();
    assert!(ch
        .iter()
        .any(|c| c["channel"] == "pitch rate" && c["theil_u"].as_f64().unwrap() > 0.0));
    // The short-period model has no airspeed dynamics: no flat-zero airspeed "model" scored,
    // a note instead.
    assert!(!ch.iter().any(|c| c["channel"] == "airspeed"), "{ch:?}");
    assert!(v["validation"]["notes"]
        .to_string()
        .contains("airspeed not compared"));
    // a missing tolerance file is bad input: status 2, one line
    let mut bad = args.to_vec();
    bad.extend(["--tolerances", "nonexistent.toml"]);
    let out = aeroid(&bad);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}
