//! The bundled configuration files: they load, they agree with the library's built-in data,
//! and `aeroid trim` on the Table 1 campaign meets the research airliner's targets.

use crate::support;

use std::process::Command;
use support::{assert_success, repo, AIRCRAFT, BIN};

#[test]
fn the_aircraft_file_is_the_built_in_research_airliner() {
    let ac = campaign::load_aircraft(&repo().join(AIRCRAFT)).unwrap();
    assert_eq!(ac, aero_model::research_airliner());
}

#[test]
fn the_table1_campaign_holds_the_papers_twelve_rows() {
    let plan = campaign::load_campaign(&repo().join("configs/campaigns/table1.toml")).unwrap();
    let paper = campaign::paper::load(&repo().join("configs/paper/tables.toml")).unwrap();
    assert_eq!(plan.cases.len(), paper.table1.row.len());
    assert_eq!(plan.trim, aero_model::RESEARCH_CONDITION);
    for (c, r) in plan.cases.iter().zip(&paper.table1.row) {
        match c.excitation {
            excitation::Excitation::Sweep {
                amplitude,
                start_rad_s,
                end_rad_s,
                duration_s,
                ..
            } => {
                assert!((amplitude.to_degrees() - r.amplitude_deg).abs() < 1e-9);
                assert_eq!(
                    (start_rad_s, end_rad_s, duration_s, c.record_s),
                    (r.start_rad_s, r.end_rad_s, r.sweep_s, r.record_s)
                );
            }
            _ => panic!("case {} is not a sweep", c.name),
        }
    }
}

#[test]
fn trim_json_meets_the_paper_targets() {
    let out = Command::new(BIN)
        .args(["trim", "--json"])
        .arg(repo().join("configs/campaigns/table1.toml"))
        .output()
        .unwrap();
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for (k, target) in [
        ("Z_alpha", -0.45),
        ("M_alpha", -0.11),
        ("M_q", -0.37),
        ("Z_de", -0.02),
        ("M_de", -0.27),
    ] {
        let x = v["derivatives"][k].as_f64().unwrap();
        assert!(((x - target) / target).abs() < 0.10, "{k} = {x}");
    }
    for (k, target) in [("short_period", 0.54), ("phugoid", 0.15)] {
        let x = v["modes"][k]["omega_rad_s"].as_f64().unwrap();
        assert!(((x - target) / target).abs() < 0.15, "{k} = {x}");
    }
    for k in ["alpha_deg", "elevator_deg", "thrust_n", "airspeed_mps"] {
        assert!(v["trim"][k].is_number(), "trim.{k} missing");
    }
}

#[test]
fn the_tolerance_files_load() {
    for f in ["ccar60.toml", "faa-part60.toml"] {
        campaign::load_tolerances(&repo().join("configs/tolerances").join(f)).unwrap();
    }
}

/// The research airliner with its c.g. aft (`configs/aircraft/research-airliner-rss.toml`,
/// cm_alpha = 3): `trim` names the bare airframe's divergence instead of reporting a
/// "short period" of the split real pair, and `run` identifies every case under the FBW law
/// and says, per case, why the open-loop objective tests are not run.
#[test]
fn the_unstable_airframe_campaign_trims_with_its_divergence_named_and_runs() {
    let campaign = repo().join("configs/campaigns/table1-rss.toml");
    let out = Command::new(BIN)
        .arg("trim")
        .arg(&campaign)
        .output()
        .unwrap();
    assert_success(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("real with opposite signs") && text.contains("statically unstable"),
        "{text}"
    );
    let json = Command::new(BIN)
        .args(["trim", "--json"])
        .arg(&campaign)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["modes"]["short_period"]["unstable"], true);
    assert!(v["derivatives"]["M_alpha"].as_f64().unwrap() > 0.0);
    let out = Command::new(BIN)
        .args(["run", "--quiet", "--json"])
        .arg(&campaign)
        .output()
        .unwrap();
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 12);
    for c in cases {
        let w = c["warnings"].to_string();
        assert!(
            w.contains("validation not run") && w.contains("diverges"),
            "{w}"
        );
        assert!(c["error"].is_null(), "{}", c["error"]);
    }
    // The airframe's own message appears once, not twice.
    let w = cases[0]["warnings"].to_string();
    assert_eq!(w.matches("simulation diverged").count(), 1, "{w}");
}
