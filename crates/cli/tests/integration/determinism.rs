//! Determinism: the same inputs give byte-identical JSON and CSV, on repeated runs and for
//! any thread count; another seed gives another record.

use crate::support;

use std::process::{Command, Output};
use support::{assert_success, doublet, files, s3211, sweep, Campaign, BIN};

/// A temporary directory holding a campaign of three short cases (sweep, 3211, doublet) of
/// the research airliner, with sensor noise, and the campaign file's path.
fn campaign() -> (tempfile::TempDir, String) {
    let d = tempfile::tempdir().unwrap();
    let c = Campaign::bundled("determinism")
        .seed(7)
        .noise(&[
            ("airspeed_mps", 0.1),
            ("alpha_deg", 0.05),
            ("q_dps", 0.05),
            ("az_mps2", 0.05),
            ("axk_mps2", 0.02),
            ("de_deg", 0.02),
        ])
        .bundled_tolerances()
        .case("sweep", 8.0, sweep(10.0, 2.5, 0.3, 8.0))
        .case("3211", 6.0, s3211(3.0, 0.5))
        .case("doublet", 5.0, doublet(3.0, 1.0))
        .write_in(d.path());
    let c = c.to_str().unwrap().to_string();
    (d, c)
}

#[track_caller]
fn aeroid(args: &[&str], threads: Option<&str>) -> Output {
    let mut c = Command::new(BIN);
    c.args(args);
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t);
    }
    let o = c.output().unwrap();
    assert_success(&o);
    o
}

#[test]
fn run_json_is_byte_identical_across_runs_and_thread_counts() {
    let (_dir, c) = campaign();
    let c = c.as_str();
    let args = ["run", c, "--json", "--quiet", "--seeds", "2"];
    let a = aeroid(&args, None).stdout;
    let b = aeroid(&args, None).stdout;
    let one = aeroid(&args, Some("1")).stdout;
    let two = aeroid(&args, Some("2")).stdout;
    let v: serde_json::Value = serde_json::from_slice(&a).unwrap();
    assert_eq!(v["cases"].as_array().unwrap().len(), 6);
    assert!(a == b, "two runs differ");
    assert!(one == two, "1 vs 2 threads differ");
    assert!(a == one, "default vs 1 thread differ");
}

#[test]
fn run_out_dir_is_byte_identical() {
    let (d, c) = campaign();
    let c = c.as_str();
    let (o1, o2) = (d.path().join("o1"), d.path().join("o2"));
    aeroid(
        &["run", c, "--quiet", "--out", o1.to_str().unwrap()],
        Some("2"),
    );
    aeroid(
        &["run", c, "--quiet", "--out", o2.to_str().unwrap()],
        Some("1"),
    );
    let (f1, f2) = (files(&o1), files(&o2));
    let names: Vec<&str> = f1.iter().map(|f| f.0.as_str()).collect();
    assert!(names.contains(&"report.json"), "{names:?}");
    assert!(
        names.iter().filter(|n| n.ends_with("record.csv")).count() == 3,
        "{names:?}"
    );
    assert_eq!(
        names,
        f2.iter().map(|f| f.0.as_str()).collect::<Vec<_>>(),
        "different file sets"
    );
    for ((n, a), (_, b)) in f1.iter().zip(&f2) {
        if n.ends_with(".json") || n.ends_with(".csv") || n.ends_with(".md") {
            assert!(a == b, "{n} differs between runs");
        }
    }
}

#[test]
fn simulate_is_byte_identical_for_a_seed_and_differs_for_another() {
    let (d, c) = campaign();
    let c = c.as_str();
    let sim = |seed: &str, name: &str| -> Vec<u8> {
        let out = d.path().join(name);
        aeroid(
            &[
                "simulate",
                c,
                "--case",
                "3211",
                "--seed",
                seed,
                "--out",
                out.to_str().unwrap(),
            ],
            None,
        );
        std::fs::read(out).unwrap()
    };
    let a = sim("11", "a.csv");
    let b = sim("11", "b.csv");
    let other = sim("12", "c.csv");
    assert!(a == b, "same seed, different bytes");
    assert!(a != other, "another seed, same bytes");
    // Same length and time column: only the noise differs.
    let (la, lo) = (
        String::from_utf8(a).unwrap(),
        String::from_utf8(other).unwrap(),
    );
    assert_eq!(la.lines().count(), lo.lines().count());
    assert_eq!(la.lines().count(), 1 + 300);
    for (x, y) in la.lines().zip(lo.lines()).skip(1) {
        assert_eq!(x.split(',').next(), y.split(',').next());
    }
}
