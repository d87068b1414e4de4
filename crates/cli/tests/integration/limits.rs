//! Sizes that would panic or exhaust memory are input errors before any work: seed counts,
//! records beyond the memory budget, input files beyond their size limit (docs/failure-modes.md,
//! "Limits").

use crate::support;

use std::path::Path;
use std::process::Output;
use support::{run_in, sweep, Campaign, IDENT};

/// Exit 2, nothing on stdout, exactly one line on stderr; returns it.
#[track_caller]
fn one_error_line(o: &Output) -> String {
    support::error_line(o, 2)
}

fn short(dir: &Path) {
    Campaign::bundled("limits")
        .case("short", 5.0, sweep(10.0, 2.0, 0.5, 5.0))
        .write_in(dir);
}

#[test]
fn seed_counts_beyond_the_limit_are_input_errors_naming_seeds_and_the_maximum() {
    let d = tempfile::tempdir().unwrap();
    short(d.path());
    for seeds in ["18446744073709551615", "1000000000", "10001"] {
        let start = std::time::Instant::now();
        let o = run_in(
            d.path(),
            &[
                "run",
                "campaign.toml",
                "--out",
                "out",
                "--quiet",
                "--seeds",
                seeds,
            ],
        );
        let line = one_error_line(&o);
        assert!(line.contains("--seeds") && line.contains("10000"), "{line}");
        assert!(!d.path().join("out").exists(), "--out was created: {line}");
        assert!(
            start.elapsed().as_secs() < 5,
            "work started before the check"
        );
    }
}

#[test]
fn a_record_beyond_the_memory_budget_is_an_input_error_naming_record_s() {
    let d = tempfile::tempdir().unwrap();
    let text = Campaign::bundled("limits")
        .case("long", 3600.0, sweep(10.0, 2.0, 0.5, 20.0))
        .text()
        .replace("sample_rate_hz = 50.0", "sample_rate_hz = 10000.0");
    std::fs::write(d.path().join("campaign.toml"), text).unwrap();
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    );
    let line = one_error_line(&o);
    assert!(
        line.contains("campaign.toml:") && line.contains("record_s") && line.contains("1250000"),
        "{line}"
    );
    assert!(!d.path().join("out").exists());
}

#[test]
fn an_endless_or_oversized_toml_file_is_an_input_error_naming_it() {
    let d = tempfile::tempdir().unwrap();
    let big = d.path().join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len((16 << 20) + 1)
        .unwrap();
    for file in ["/dev/zero", big.to_str().unwrap()] {
        for cmd in ["trim", "run"] {
            let o = run_in(d.path(), &[cmd, file]);
            let line = one_error_line(&o);
            assert!(
                line.contains(file) && line.contains("larger than 16 MiB"),
                "{line}"
            );
        }
    }
    let o = run_in(d.path(), &["identify", "/dev/zero"]);
    assert!(one_error_line(&o).contains("larger than 16 MiB"));
}

#[test]
fn an_oversized_flight_record_is_an_input_error_naming_it() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("ident.toml"), IDENT).unwrap();
    std::fs::File::create(d.path().join("rec.csv"))
        .unwrap()
        .set_len((256 << 20) + 1)
        .unwrap();
    let o = run_in(d.path(), &["identify", "ident.toml"]);
    let line = one_error_line(&o);
    assert!(
        line.contains("rec.csv") && line.contains("larger than 256 MiB"),
        "{line}"
    );
}

#[test]
fn a_short_period_window_below_one_second_is_an_input_error_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    support::copy_aircraft_and_tolerances(d.path());
    let tol = d.path().join("tolerances.toml");
    let text = std::fs::read_to_string(&tol).unwrap();
    assert!(text.contains("window_s = 20.0"));
    std::fs::write(
        &tol,
        text.replacen("window_s = 20.0", "window_s = 0.001", 1),
    )
    .unwrap();
    Campaign::new("limits", "aircraft.toml")
        .tolerances("tolerances.toml")
        .case("short", 5.0, sweep(10.0, 2.0, 0.5, 5.0))
        .write_in(d.path());
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    );
    let line = one_error_line(&o);
    assert!(
        line.contains("tolerances.toml:")
            && line.contains("window_s")
            && line.contains("at least 1 s"),
        "{line}"
    );
    assert!(!d.path().join("out").exists());
}

#[test]
fn bad_multisine_excitations_are_input_errors_naming_file_and_key() {
    let d = tempfile::tempdir().unwrap();
    for (excitation, key, says) in [
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [2.0, 0.2], duration_s = 5.0 }",
            "band_rad_s",
            "positive and increasing",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [-0.2, 2.0], duration_s = 5.0 }",
            "band_rad_s",
            "positive and increasing",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [0.2, 0.3], duration_s = 5.0 }",
            "band_rad_s",
            "no harmonic",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [0.2, 20.0], duration_s = 500.0 }",
            "band_rad_s",
            "at most 200",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 95.0, band_rad_s = [0.2, 2.0], duration_s = 5.0 }",
            "amplitude_deg",
            "not a physical",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [0.2, 2.0], duration_s = -5.0 }",
            "duration_s",
            "duration_s",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [0.2, 2.0] }",
            "duration_s",
            "needs `duration_s`",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, duration_s = 5.0 }",
            "band_rad_s",
            "needs `band_rad_s",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [0.2, 2.0], duration_s = 5.0, spectrum = \"flta\" }",
            "spectrum",
            "did you mean `flat`",
        ),
        (
            "{ kind = \"multisin\", amplitude_deg = 3.0, band_rad_s = [0.2, 2.0], duration_s = 5.0 }",
            "kind",
            "did you mean `multisine`",
        ),
    ] {
        Campaign::bundled("limits")
            .case("c", 5.0, excitation.into())
            .write_in(d.path());
        let o = run_in(d.path(), &["trim", "campaign.toml"]);
        let line = one_error_line(&o);
        assert!(
            line.contains("campaign.toml") && line.contains(key) && line.contains(says),
            "{excitation}: {line}"
        );
    }
}

#[test]
fn excitation_keys_that_do_not_apply_to_the_kind_are_input_errors_naming_them() {
    let d = tempfile::tempdir().unwrap();
    for (excitation, key) in [
        ("{ kind = \"doublet\", amplitude_deg = 3.0, step_s = 1.0, width_s = 2.0 }", "width_s"),
        ("{ kind = \"3211\", amplitude_deg = 3.0, step_s = 1.0, duration_s = 9.0 }", "duration_s"),
        ("{ kind = \"pulse\", amplitude_deg = 3.0, width_s = 1.0, step_s = 1.0 }", "step_s"),
        (
            "{ kind = \"sine\", amplitude_deg = 3.0, omega_rad_s = 2.0, duration_s = 4.0, schedule = \"log\" }",
            "schedule",
        ),
        (
            "{ kind = \"sweep\", amplitude_deg = 3.0, start_rad_s = 2.0, end_rad_s = 0.5, duration_s = 4.0, step_s = 1.0 }",
            "step_s",
        ),
        (
            "{ kind = \"sweep\", amplitude_deg = 3.0, start_rad_s = 2.0, end_rad_s = 0.5, duration_s = 4.0, band_rad_s = [0.1, 1.0] }",
            "band_rad_s",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [0.2, 2.0], duration_s = 5.0, start_rad_s = 2.0 }",
            "start_rad_s",
        ),
        (
            "{ kind = \"multisine\", amplitude_deg = 3.0, band_rad_s = [0.2, 2.0], duration_s = 5.0, schedule = \"log\" }",
            "schedule",
        ),
    ] {
        Campaign::bundled("limits")
            .case("c", 5.0, excitation.into())
            .write_in(d.path());
        let o = run_in(d.path(), &["trim", "campaign.toml"]);
        let line = one_error_line(&o);
        assert!(
            line.contains("campaign.toml") && line.contains(&format!("`{key}` does not apply")),
            "{excitation}: {line}"
        );
    }
}
