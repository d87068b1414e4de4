//! Signals during `aeroid run --out DIR`: SIGINT, SIGTERM and SIGHUP give exit status 130,
//! 143 and 129 (or 0 if it finished first) and one line; DIR holds the whole previous run or
//! the whole new one, and no temporary file, staging directory or lock is left.
#![cfg(unix)]

use crate::support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::{doublet, sweep, walk, Campaign, BIN};

/// Two long cases (20 s and 10 s), so that a run of many seeds is still going when interrupted.
fn campaign(dir: &Path) -> PathBuf {
    Campaign::bundled("interrupt")
        .seed(3)
        .case("sweep", 20.0, sweep(10.0, 2.5, 0.3, 20.0))
        .case("doublet", 10.0, doublet(3.0, 1.0))
        .write_in(dir)
}

#[test]
fn interrupted_run_leaves_only_complete_files() {
    let d = tempfile::tempdir().unwrap();
    let c = campaign(d.path());
    let out = d.path().join("out");
    let mut child = Command::new(BIN)
        .args(["run", c.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["--seeds", "50", "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id().to_string();
    let _ = Command::new("kill").args(["-INT", &pid]).status();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no exit after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = std::io::read_to_string(child.stderr.take().unwrap()).unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        matches!(status.code(), Some(130) | Some(0)),
        "status {status:?} (killed by the signal: is interrupt::install() called in main?) {stderr}"
    );
    if status.code() == Some(130) {
        assert!(stderr.contains("interrupted"), "{stderr}");
    }
    let files: Vec<PathBuf> = walk(&out).into_iter().filter(|p| p.is_file()).collect();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy();
        assert!(
            !name.contains(".tmp"),
            "temporary file left: {}",
            f.display()
        );
        let bytes = std::fs::read(f).unwrap();
        assert!(!bytes.is_empty(), "empty file {}", f.display());
        if name == "report.json" {
            serde_json::from_slice::<serde_json::Value>(&bytes)
                .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        }
        if name == "record.csv" {
            let text = String::from_utf8(bytes).unwrap();
            let n = text.lines().next().unwrap().split(',').count();
            assert!(text.ends_with('\n'), "{} is cut", f.display());
            assert!(text.lines().all(|l| l.split(',').count() == n));
        }
    }
    // A run that finished has its report; an interrupted one never has half a report.
    if status.code() == Some(0) {
        assert!(out.join("report.json").is_file());
    }
}

/// Starts `aeroid run --out out --seeds 50` over a previous output in `out`, sends `signal`
/// after 300 ms, and checks status `code` with one line on stderr, `out` exactly as before,
/// and nothing else left beside it (or, if the run finished first, the new output whole).
fn signal_leaves_the_previous_output(signal: &str, code: i32, word: &str) {
    let d = tempfile::tempdir().unwrap();
    campaign(d.path());
    let out = d.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("report.json"), "{\"previous\": true}\n").unwrap();
    std::fs::write(out.join("notes.md"), "previous run\n").unwrap();
    let before = support::files(&out);
    let mut child = Command::new(BIN)
        .args([
            "run",
            "campaign.toml",
            "--out",
            "out",
            "--seeds",
            "50",
            "--quiet",
        ])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id().to_string();
    let _ = Command::new("kill").args([signal, &pid]).status();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no exit after {signal}"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = std::io::read_to_string(child.stderr.take().unwrap()).unwrap();
    let mut left: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["campaign.toml", "out"], "left beside out: {stderr}");
    if status.code() == Some(0) {
        assert!(
            !out.join("notes.md").exists(),
            "the new output is not whole"
        );
        return;
    }
    assert_eq!(status.code(), Some(code), "status {status:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains(word), "{stderr}");
    assert_eq!(support::files(&out), before, "the previous output changed");
}

#[test]
fn sigint_leaves_the_previous_output_whole_and_exits_130() {
    signal_leaves_the_previous_output("-INT", 130, "interrupted");
}

#[test]
fn sigterm_leaves_the_previous_output_whole_and_exits_143() {
    signal_leaves_the_previous_output("-TERM", 143, "SIGTERM");
}

#[test]
fn sighup_leaves_the_previous_output_whole_and_exits_129() {
    signal_leaves_the_previous_output("-HUP", 129, "SIGHUP");
}

#[test]
fn a_write_past_the_file_size_limit_fails_with_exit_1_and_leaves_the_previous_output() {
    let d = tempfile::tempdir().unwrap();
    Campaign::bundled("xfsz")
        .case("doublet", 10.0, doublet(3.0, 1.0))
        .write_in(d.path());
    let out = d.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("report.json"), "{\"previous\": true}\n").unwrap();
    let before = support::files(&out);
    // `ulimit -f 8`: at most a few kB per file; record.csv is far larger (SIGXFSZ killed
    // aeroid and left the temporary behind).
    let o = Command::new("sh")
        .args(["-c", "ulimit -f 8 && exec \"$0\" \"$@\"", BIN])
        .args(["run", "campaign.toml", "--out", "out", "--quiet"])
        .current_dir(d.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "status {:?}: {stderr}", o.status);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("record.csv"), "{stderr}");
    assert_eq!(support::files(&out), before, "the previous output changed");
    let mut left: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["campaign.toml", "out"]);
}

#[test]
fn a_second_run_into_the_same_out_while_one_is_running_is_refused() {
    let d = tempfile::tempdir().unwrap();
    campaign(d.path());
    let mut first = Command::new(BIN)
        .args([
            "run",
            "campaign.toml",
            "--out",
            "out",
            "--seeds",
            "50",
            "--quiet",
        ])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !d.path().join("out.lock").exists() {
        assert!(start.elapsed() < Duration::from_secs(20), "no lock taken");
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = Command::new(BIN)
        .args(["run", "campaign.toml", "--out", "out", "--quiet"])
        .current_dir(d.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("another aeroid run"), "{stderr}");
    let _ = Command::new("kill")
        .args(["-TERM", &first.id().to_string()])
        .status();
    let status = first.wait().unwrap();
    assert!(matches!(status.code(), Some(143) | Some(0)), "{status:?}");
    if status.code() == Some(143) {
        assert!(!d.path().join("out").exists());
    }
    assert!(!d.path().join("out.lock").exists(), "the lock was left");
}

/// Fault injection: 50 runs (SIGINT and SIGTERM alternately) of a short campaign over a
/// previous output, each signalled after a different delay from 0 to about 0.25 s (before,
/// during and after the commit of the staging directory). Every time `out` is either the
/// previous output byte for byte or the new one whole, and nothing else is left.
#[test]
fn signals_at_any_point_leave_the_previous_output_or_the_new_one_whole() {
    let d = tempfile::tempdir().unwrap();
    Campaign::bundled("faults")
        .case("doublet", 5.0, doublet(3.0, 1.0))
        .write_in(d.path());
    let out = d.path().join("out");
    let (mut old, mut new) = (0, 0);
    for trial in 0..50u64 {
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("report.json"), "{\"previous\": true}\n").unwrap();
        std::fs::write(out.join("notes.md"), "previous run\n").unwrap();
        let before = support::files(&out);
        let mut child = Command::new(BIN)
            .args(["run", "campaign.toml", "--out", "out", "--quiet"])
            .current_dir(d.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // A spread of delays (a fixed permutation of 0..50 steps of 5 ms).
        let delay = (trial * 37 % 50) * 5;
        std::thread::sleep(Duration::from_millis(delay));
        let sig = if trial % 2 == 0 { "-INT" } else { "-TERM" };
        let _ = Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        let mut left: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            ["campaign.toml", "out"],
            "trial {trial} ({sig} after {delay} ms)"
        );
        if support::files(&out) == before {
            old += 1;
            continue;
        }
        new += 1;
        assert!(
            !out.join("notes.md").exists(),
            "trial {trial}: a mixed output"
        );
        let report = std::fs::read(out.join("report.json")).unwrap();
        serde_json::from_slice::<serde_json::Value>(&report).unwrap();
        assert!(out.join("report.md").is_file() && out.join("row01").is_dir());
        assert!(
            matches!(status.code(), Some(0) | Some(130) | Some(143)),
            "trial {trial}: {status:?}"
        );
    }
    eprintln!("fault injection: {old} trials kept the previous output, {new} the new one");
    assert!(old > 0, "no trial was interrupted in time ({new} finished)");
}
