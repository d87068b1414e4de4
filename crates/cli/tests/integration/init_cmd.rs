//! `aeroid init identify|campaign`: the templates parse and run on the bundled data, and an
//! existing file is never overwritten.

use crate::support::{self, repo};
use std::path::Path;
use std::process::Output;

fn aeroid(dir: &Path, args: &[&str]) -> Output {
    std::process::Command::new(support::BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn the_identify_template_identifies_the_bundled_attas_record() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let said = ok(&aeroid(d, &["init", "identify", "--out", "ident.toml"]));
    assert!(said.contains("wrote ident.toml"), "{said}");
    std::fs::copy(
        repo().join("tests/data/attas/attas_elv1.csv"),
        d.join("attas_elv1.csv"),
    )
    .unwrap();
    let json = ok(&aeroid(d, &["identify", "ident.toml", "--json"]));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["parameters"]["M_alpha"]["estimate"].as_f64().unwrap() < 0.0);
    for m in ["output-error", "ftr"] {
        ok(&aeroid(d, &["identify", "ident.toml", "--method", m]));
    }
}

#[test]
fn the_campaign_template_runs_with_the_bundled_aircraft() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The default name.
    ok(&aeroid(d, &["init", "campaign"]));
    assert!(d.join("campaign.toml").is_file());
    std::fs::write(
        d.join("research-airliner.toml"),
        support::repo_text(support::AIRCRAFT),
    )
    .unwrap();
    let text = ok(&aeroid(d, &["run", "campaign.toml", "--quiet"]));
    assert!(text.contains("M_alpha"), "{text}");
    ok(&aeroid(d, &["trim", "campaign.toml"]));
}

#[test]
fn init_never_overwrites_an_existing_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("identify.toml"), "mine").unwrap();
    for args in [
        &["init", "identify"][..],
        &["init", "campaign", "--out", "identify.toml"][..],
    ] {
        let o = aeroid(d, args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("identify.toml: the file exists"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    assert_eq!(
        std::fs::read_to_string(d.join("identify.toml")).unwrap(),
        "mine"
    );
    // A folder that does not exist: exit 2, nothing written.
    let o = aeroid(d, &["init", "identify", "--out", "no/such/dir/x.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.join("no").exists());
}
