//! `--out` is whole or absent, written through symbolic links, never an input file, and
//! locked against a second run (docs/failure-modes.md, "Outputs").
#![cfg(unix)]

use crate::support;

use std::path::Path;
use std::process::Output;
use support::{files, run_in, sweep, Campaign};

/// Exit 2, one line on stderr; returns it.
#[track_caller]
fn refused(o: &Output) -> String {
    support::error_line(o, 2)
}

fn short() -> Campaign {
    Campaign::bundled("outputs").case("short", 5.0, sweep(10.0, 2.0, 0.5, 5.0))
}

/// The names in `dir` (not recursive), sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A previous run's output: `report.json` and one more file.
fn previous_output(out: &Path) {
    std::fs::create_dir_all(out).unwrap();
    std::fs::write(out.join("report.json"), "{\"previous\": true}\n").unwrap();
    std::fs::write(out.join("stale.txt"), "from the previous run\n").unwrap();
}

#[test]
fn simulate_writes_through_a_symlinked_out_and_keeps_the_link() {
    let d = tempfile::tempdir().unwrap();
    short().write_in(d.path());
    std::fs::write(d.path().join("real.csv"), "old\n").unwrap();
    std::os::unix::fs::symlink("real.csv", d.path().join("link.csv")).unwrap();
    let o = run_in(
        d.path(),
        &[
            "simulate",
            "campaign.toml",
            "--case",
            "short",
            "--out",
            "link.csv",
        ],
    );
    support::assert_success(&o);
    let link = d.path().join("link.csv");
    assert!(link.symlink_metadata().unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_link(&link).unwrap(), Path::new("real.csv"));
    let text = std::fs::read_to_string(d.path().join("real.csv")).unwrap();
    assert!(
        text.starts_with("t_s,") && text.lines().count() > 200,
        "{text:.80}"
    );
    assert_eq!(names(d.path()), ["campaign.toml", "link.csv", "real.csv"]);
}

#[test]
fn run_writes_through_a_symlinked_out_directory_and_keeps_the_link() {
    let d = tempfile::tempdir().unwrap();
    short().write_in(d.path());
    previous_output(&d.path().join("real"));
    std::os::unix::fs::symlink("real", d.path().join("link")).unwrap();
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "link", "--quiet"],
    );
    support::assert_success(&o);
    let link = d.path().join("link");
    assert!(link.symlink_metadata().unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_link(&link).unwrap(), Path::new("real"));
    let real = d.path().join("real");
    let report = std::fs::read_to_string(real.join("report.json")).unwrap();
    assert!(report.contains("\"cases\""), "{report:.200}");
    assert!(
        !real.join("stale.txt").exists(),
        "the previous run was not replaced whole"
    );
    assert_eq!(names(d.path()), ["campaign.toml", "link", "real"]);
}

#[test]
fn a_device_as_simulate_out_is_refused_and_left_alone() {
    let d = tempfile::tempdir().unwrap();
    short().write_in(d.path());
    std::os::unix::fs::symlink("/dev/null", d.path().join("null.csv")).unwrap();
    for out in ["/dev/null", "null.csv"] {
        let o = run_in(
            d.path(),
            &["simulate", "campaign.toml", "--case", "short", "--out", out],
        );
        let line = refused(&o);
        assert!(
            line.contains(out) && line.contains("not a regular file"),
            "{line}"
        );
    }
    use std::os::unix::fs::FileTypeExt;
    let meta = Path::new("/dev/null").metadata().unwrap();
    assert!(meta.file_type().is_char_device(), "/dev/null was replaced");
    assert!(d
        .path()
        .join("null.csv")
        .symlink_metadata()
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn simulate_refuses_to_overwrite_its_own_input_files() {
    let d = tempfile::tempdir().unwrap();
    support::copy_aircraft_and_tolerances(d.path());
    Campaign::new("outputs", "aircraft.toml")
        .tolerances("tolerances.toml")
        .case("short", 5.0, sweep(10.0, 2.0, 0.5, 5.0))
        .write_in(d.path());
    std::os::unix::fs::symlink("campaign.toml", d.path().join("link.csv")).unwrap();
    let before = files(d.path());
    for out in [
        "campaign.toml",
        "./aircraft.toml",
        "tolerances.toml",
        "link.csv",
    ] {
        let o = run_in(
            d.path(),
            &["simulate", "campaign.toml", "--case", "short", "--out", out],
        );
        let line = refused(&o);
        assert!(
            line.contains(out) && line.contains("is the input file"),
            "{line}"
        );
    }
    assert_eq!(files(d.path()), before, "an input file changed");
}

#[test]
fn run_refuses_an_out_that_holds_the_current_directory_or_an_input_file() {
    let d = tempfile::tempdir().unwrap();
    let sub = d.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    short().write_in(&sub);
    let before = files(d.path());
    for (cwd, out, why) in [
        (&sub, ".", "current directory"),
        (&sub, "..", "current directory"),
        (&d.path().to_path_buf(), "sub", "input file"),
    ] {
        let c = sub.join("campaign.toml");
        let o = run_in(cwd, &["run", c.to_str().unwrap(), "--out", out, "--quiet"]);
        let line = refused(&o);
        assert!(line.contains(why), "{line}");
    }
    assert_eq!(files(d.path()), before, "a file changed");
    assert_eq!(names(d.path()), ["sub"]);
}

#[test]
fn run_refuses_to_replace_a_directory_that_is_not_a_run_output() {
    let d = tempfile::tempdir().unwrap();
    short().write_in(d.path());
    std::fs::create_dir(d.path().join("out")).unwrap();
    std::fs::write(d.path().join("out/notes.txt"), "mine\n").unwrap();
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    );
    let line = refused(&o);
    assert!(
        line.contains("out") && line.contains("report.json"),
        "{line}"
    );
    assert_eq!(names(&d.path().join("out")), ["notes.txt"]);
    assert_eq!(names(d.path()), ["campaign.toml", "out"]);
}

#[test]
fn a_second_run_into_a_locked_out_is_refused_and_the_lock_kept() {
    let d = tempfile::tempdir().unwrap();
    short().write_in(d.path());
    std::fs::write(d.path().join("out.lock"), "12345\n").unwrap();
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    );
    let line = refused(&o);
    assert!(
        line.contains("another aeroid run") && line.contains("out.lock"),
        "{line}"
    );
    assert_eq!(names(d.path()), ["campaign.toml", "out.lock"]);
}

#[test]
fn a_completed_run_replaces_the_previous_output_whole_and_leaves_no_lock() {
    let d = tempfile::tempdir().unwrap();
    short().write_in(d.path());
    previous_output(&d.path().join("out"));
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    );
    support::assert_success(&o);
    let out = d.path().join("out");
    assert!(!out.join("stale.txt").exists());
    let report = std::fs::read_to_string(out.join("report.json")).unwrap();
    assert!(!report.contains("previous"), "{report:.200}");
    assert!(out.join("report.md").is_file() && out.join("row01").is_dir());
    assert_eq!(names(d.path()), ["campaign.toml", "out"]);
}

#[test]
fn a_failing_run_leaves_the_previous_output_exactly_as_it_was() {
    let d = tempfile::tempdir().unwrap();
    let text = short()
        .text()
        .replace("airspeed_mps = 68.0", "airspeed_mps = 30.0");
    std::fs::write(d.path().join("campaign.toml"), text).unwrap();
    let out = d.path().join("out");
    previous_output(&out);
    let before = files(&out);
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    );
    let line = refused(&o);
    assert!(line.contains("trim"), "{line}");
    assert_eq!(files(&out), before);
    assert_eq!(names(d.path()), ["campaign.toml", "out"]);
}
