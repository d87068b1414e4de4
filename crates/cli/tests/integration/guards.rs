//! The numerical guards of issue 17 (docs/failure-modes.md, "Numerical guards"): data and
//! settings that gave silent garbage are warnings naming the channel and sample, or input
//! errors naming the file, the key or the row and the allowed range; a departure and a
//! failing validation simulation are diagnosed once. Every test also checks that the input
//! files are byte for byte as they were and that no output is left half written.

use crate::support;

use std::path::Path;
use std::process::Output;
use support::{doublet, files, repo_text, run_in, sweep, Campaign, IDENT};

/// Exit `code`, nothing on stdout, exactly one line on stderr, no panic; returns it.
#[track_caller]
fn one_error_line(o: &Output, code: i32) -> String {
    support::error_line(o, code)
}

/// Exit 0, no error; returns stdout.
#[track_caller]
fn success(o: &Output) -> String {
    support::assert_success(o);
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The bundled ATTAS record `attas_elv1.csv` as lines (header first).
fn attas_lines() -> Vec<String> {
    repo_text("tests/data/attas/attas_elv1.csv")
        .lines()
        .map(str::to_string)
        .collect()
}

/// `lines` with `f` applied to every data cell of `column`: `f(data_row, cell)`.
fn map_column(lines: &[String], column: &str, f: impl Fn(usize, &str) -> String) -> String {
    let k = lines[0].split(',').position(|h| h == column).unwrap();
    let mut out = lines[0].clone() + "\n";
    for (i, l) in lines[1..].iter().enumerate() {
        let cells: Vec<String> = l
            .split(',')
            .enumerate()
            .map(|(j, c)| if j == k { f(i + 1, c) } else { c.to_string() })
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// `configs/attas/attas-ls.toml` over `rec.csv` in `dir`, with `extra` appended; writes both.
fn attas_ident(dir: &Path, csv: &str, extra: &str) {
    let text = repo_text("configs/attas/attas-ls.toml");
    let files_line = text.lines().find(|l| l.starts_with("files = ")).unwrap();
    let text = text.replace(files_line, "files = [\"rec.csv\"]") + extra;
    std::fs::write(dir.join("ident.toml"), text).unwrap();
    std::fs::write(dir.join("rec.csv"), csv).unwrap();
}

// ------------------------------------------------------------------ 1. dropouts

#[test]
fn one_dropout_sample_is_warned_of_naming_the_signal_and_sample_in_every_method() {
    let d = tempfile::tempdir().unwrap();
    let csv = map_column(&attas_lines(), "q_dps", |row, c| {
        if row == 301 {
            "-99999".into()
        } else {
            c.into()
        }
    });
    // iv needs an instrument outside a campaign: the measured elevator.
    attas_ident(d.path(), &csv, "\n[iv]\ninstruments = [\"elevator\"]\n");
    let before = files(d.path());
    for method in ["ls", "output-error", "ftr", "iv"] {
        let out = success(&run_in(
            d.path(),
            &["identify", "ident.toml", "--json", "--method", method],
        ));
        let json: serde_json::Value = serde_json::from_str(&out).unwrap();
        let warnings = json["warnings"].as_array().unwrap();
        assert!(
            warnings.iter().any(|w| {
                let w = w.as_str().unwrap();
                w.contains("signal `q`")
                    && w.contains("spikes or dropouts")
                    && w.contains("sample 301, t = 12 s")
            }),
            "{method}: no dropout warning: {warnings:?}"
        );
    }
    assert_eq!(files(d.path()), before, "an input file changed");
}

// ------------------------------------------------------------------ 2. constant elevator

#[test]
fn a_constant_elevator_under_ftr_is_an_input_error_naming_the_regressor() {
    let d = tempfile::tempdir().unwrap();
    let csv = map_column(&attas_lines(), "de_deg", |_, _| "2.0".into());
    attas_ident(d.path(), &csv, "");
    let before = files(d.path());
    let line = one_error_line(
        &run_in(d.path(), &["identify", "ident.toml", "--method", "ftr"]),
        2,
    );
    assert!(
        line.contains("ident.toml")
            && line.contains("Z_de")
            && line.contains("constant over every manoeuvre"),
        "{line}"
    );
    assert_eq!(files(d.path()), before);
}

// ------------------------------------------------------------------ 3. equations named alike

#[test]
fn two_equations_named_alike_are_an_input_error_naming_the_second() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("rec.csv"), support::good_csv(200)).unwrap();
    let second = |name: &str| {
        format!(
            "{IDENT}[[equation]]\nname = \"{name}\"\noutput = \"qdot\"\nregressors = [\"alpha\", \"bias\"]\n"
        )
    };
    for (name, says) in [
        ("M", "equation `M` is given twice"),
        ("m", "equation `m` is named like equation `M`"),
        ("M ", "equation `M ` is named like equation `M`"),
    ] {
        std::fs::write(d.path().join("ident.toml"), second(name)).unwrap();
        let before = files(d.path());
        for method in ["ls", "ftr"] {
            let line = one_error_line(
                &run_in(d.path(), &["identify", "ident.toml", "--method", method]),
                2,
            );
            assert!(
                line.contains("ident.toml:14: `equation.name`") && line.contains(says),
                "{name:?} {method}: {line}"
            );
        }
        assert_eq!(files(d.path()), before);
    }
}

// ------------------------------------------------------------------ 4. aircraft data

#[test]
fn implausible_identification_aircraft_data_are_input_errors_with_the_allowed_range() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("rec.csv"), support::good_csv(200)).unwrap();
    let with = |mass: &str, iyy: &str, area: &str, chord: &str| {
        format!(
            "{IDENT}[aircraft]\nmass_kg = {mass}\niyy_kg_m2 = {iyy}\nwing_area_m2 = {area}\nmean_chord_m = {chord}\n"
        )
    };
    // A model airplane and an A380-sized one are accepted.
    for ok in [
        with("0.5", "0.002", "0.1", "0.1"),
        with("575000.0", "5.0e7", "845.0", "12.0"),
    ] {
        std::fs::write(d.path().join("ident.toml"), ok).unwrap();
        success(&run_in(d.path(), &["identify", "ident.toml"]));
    }
    for (text, key, range) in [
        (
            with("1e308", "4e6", "122.6", "4.19"),
            "aircraft.mass_kg",
            "expected 0.1..1000000",
        ),
        (
            with("0.0", "4e6", "122.6", "4.19"),
            "aircraft.mass_kg",
            "expected 0.1..1000000",
        ),
        (
            with("nan", "4e6", "122.6", "4.19"),
            "aircraft.mass_kg",
            "expected 0.1..1000000",
        ),
        (
            with("6e4", "1e12", "122.6", "4.19"),
            "aircraft.iyy_kg_m2",
            "expected 1e-5..1e9",
        ),
        (
            with("6e4", "4e6", "1e5", "4.19"),
            "aircraft.wing_area_m2",
            "expected 0.01..2000",
        ),
        (
            with("6e4", "4e6", "122.6", "-inf"),
            "aircraft.mean_chord_m",
            "expected 0.01..50",
        ),
        (
            IDENT.replace(
                "time = \"t_s\"",
                "time = \"t_s\"\nairspeed_ref_mps = 5000.0",
            ),
            "data.airspeed_ref_mps",
            "expected 1..1000",
        ),
    ] {
        std::fs::write(d.path().join("ident.toml"), &text).unwrap();
        let before = files(d.path());
        let line = one_error_line(&run_in(d.path(), &["identify", "ident.toml", "--json"]), 2);
        assert!(
            line.contains("ident.toml:")
                && line.contains(&format!("`{key}`"))
                && line.contains(range),
            "{line}"
        );
        assert_eq!(files(d.path()), before);
    }
}

// ------------------------------------------------------------------ 5. time units

#[test]
fn a_time_column_in_milliseconds_or_nanoseconds_is_warned_of_or_an_input_error() {
    let d = tempfile::tempdir().unwrap();
    let good = support::good_csv(200);
    let scaled = |k: f64| {
        let mut lines = good.lines();
        let mut s = lines.next().unwrap().to_string() + "\n";
        for l in lines {
            let (t, rest) = l.split_once(',').unwrap();
            s.push_str(&format!("{},{rest}\n", t.parse::<f64>().unwrap() * k));
        }
        s
    };
    // Milliseconds, qdot measured: the estimates come with the warning.
    std::fs::write(d.path().join("rec.csv"), scaled(1000.0)).unwrap();
    std::fs::write(d.path().join("ident.toml"), IDENT).unwrap();
    let before = files(d.path());
    let out = success(&run_in(d.path(), &["identify", "ident.toml"]));
    assert!(out.contains("is the time column in milliseconds"), "{out}");
    // Nanoseconds: warned of when nothing is differentiated...
    std::fs::write(d.path().join("rec.csv"), scaled(1e-9)).unwrap();
    let out = success(&run_in(d.path(), &["identify", "ident.toml"]));
    assert!(out.contains("is the time column in seconds?"), "{out}");
    // ... and an input error naming the cause when qdot is differentiated from q.
    std::fs::write(d.path().join("ident.toml"), support::ident_differentiated()).unwrap();
    let line = one_error_line(&run_in(d.path(), &["identify", "ident.toml"]), 2);
    assert!(
        line.contains("rec.csv") && line.contains("is the time column in seconds?"),
        "{line}"
    );
    std::fs::write(d.path().join("ident.toml"), IDENT).unwrap();
    std::fs::write(d.path().join("rec.csv"), scaled(1000.0)).unwrap();
    assert_eq!(files(d.path()), before);
}

// ------------------------------------------------------------------ 6. negated airspeed

#[test]
fn a_negated_airspeed_column_is_an_input_error_naming_the_column_and_row() {
    let d = tempfile::tempdir().unwrap();
    let csv = map_column(&attas_lines(), "vtas_mps", |_, c| format!("-{c}"));
    attas_ident(d.path(), &csv, "");
    let before = files(d.path());
    for method in ["ls", "output-error"] {
        let line = one_error_line(
            &run_in(d.path(), &["identify", "ident.toml", "--method", method]),
            2,
        );
        assert!(
            line.contains("rec.csv: column `vtas_mps`, data row 1 (line 2): airspeed -129.4868 m/s is negative"),
            "{line}"
        );
    }
    // The line is right for a file with CRLF line ends too.
    std::fs::write(d.path().join("rec.csv"), csv.replace('\n', "\r\n")).unwrap();
    let line = one_error_line(&run_in(d.path(), &["identify", "ident.toml"]), 2);
    assert!(line.contains("data row 1 (line 2)"), "{line}");
    std::fs::write(d.path().join("rec.csv"), &csv).unwrap();
    assert_eq!(files(d.path()), before);
}

// ------------------------------------------------------------------ 7. gains and noise

#[test]
fn huge_gains_noise_and_reference_airspeed_in_a_campaign_are_input_errors_with_the_allowed_range() {
    let d = tempfile::tempdir().unwrap();
    let base = Campaign::bundled("guards").case("short", 5.0, sweep(10.0, 2.0, 0.5, 5.0));
    for (text, key, range) in [
        (
            base.text()
                .replace("law = \"fbw\"", "law = \"fbw\"\nk_q = 1e308"),
            "campaign.toml:11: `fcs.k_q`",
            "1e308 (must lie in 0..100)",
        ),
        (
            base.text()
                .replace("law = \"fbw\"", "law = \"simple\"\nk_alpha = 101.0"),
            "campaign.toml:11: `fcs.k_alpha`",
            "101 (must lie in 0..100)",
        ),
        (
            base.clone().noise(&[("alpha_deg", 1e10)]).text(),
            "campaign.toml:15: `sensors.noise.alpha_deg`",
            "standard deviation 1e10 must lie in 0..10",
        ),
        (
            base.text().replace(
                "\n[sensors]",
                "\n[identification]\nairspeed_ref_mps = 5000.0\n\n[sensors]",
            ),
            "`identification.airspeed_ref_mps`",
            "5000 m/s is not a plausible airspeed (expected 1..1000)",
        ),
        (
            base.clone().noise(&[("nz_g", 6.0)]).text(),
            "`sensors.noise.nz_g`",
            "standard deviation 6 must lie in 0..5",
        ),
    ] {
        std::fs::write(d.path().join("campaign.toml"), &text).unwrap();
        let before = files(d.path());
        for cmd in [
            &["run", "campaign.toml", "--out", "out"][..],
            &["trim", "campaign.toml"],
        ] {
            let line = one_error_line(&run_in(d.path(), cmd), 2);
            assert!(line.contains(key) && line.contains(range), "{line}");
        }
        assert!(!d.path().join("out").exists());
        assert_eq!(files(d.path()), before);
    }
}

// ------------------------------------------------------------------ 8. departure

#[test]
fn a_departure_past_the_stall_is_the_case_diagnosis_not_a_result() {
    let d = tempfile::tempdir().unwrap();
    // Open loop, 30 deg of nose-up elevator for 5 s: alpha goes far past the 14 deg stall.
    let text = Campaign::bundled("guards")
        .case(
            "pullup",
            10.0,
            "{ kind = \"pulse\", amplitude_deg = -30.0, width_s = 5.0 }".into(),
        )
        .case("gentle", 10.0, doublet(1.0, 1.0))
        .text()
        .replace("law = \"fbw\"", "law = \"open-loop\"");
    std::fs::write(d.path().join("campaign.toml"), &text).unwrap();
    let before = files(d.path());
    success(&run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    ));
    let report = std::fs::read_to_string(d.path().join("out/report.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&report).unwrap();
    let cases = json["cases"].as_array().unwrap();
    let error = |name: &str| {
        cases
            .iter()
            .find(|c| c["name"] == name)
            .unwrap_or_else(|| panic!("no case {name}: {report}"))["error"]
            .clone()
    };
    let e = error("pullup");
    let e = e
        .as_str()
        .unwrap_or_else(|| panic!("no diagnosis: {report}"));
    assert!(
        e.starts_with("virtual flight test: departure at t = ")
            && e.contains("past the stall limit 14.0 deg")
            && e.contains("limits.alpha_max_deg"),
        "{e}"
    );
    assert!(error("gentle").is_null(), "{report}");
    // Without `--out` the run keeps only the noise-free angle of attack: the same diagnosis,
    // at the same time.
    let lean: serde_json::Value = serde_json::from_str(&success(&run_in(
        d.path(),
        &["run", "campaign.toml", "--json", "--quiet"],
    )))
    .unwrap();
    let lean_error = lean["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "pullup")
        .map(|c| c["error"].clone());
    assert_eq!(
        lean_error.as_ref().and_then(|v| v.as_str()),
        Some(e),
        "{lean}"
    );
    // The run's output is whole: both cases' records are there (in their ids' directories).
    for f in [
        "out/report.md",
        "out/row01/record.csv",
        "out/row02/record.csv",
    ] {
        assert!(d.path().join(f).is_file(), "{f} missing");
    }
    // `validate` of the departed case: a run-time failure, said once.
    let line = one_error_line(
        &run_in(d.path(), &["validate", "campaign.toml", "--case", "pullup"]),
        1,
    );
    assert!(
        line.contains("case `row01` (pullup): virtual flight test: departure"),
        "{line}"
    );
    let after: Vec<_> = files(d.path())
        .into_iter()
        .filter(|(p, _)| !p.starts_with("out"))
        .collect();
    assert_eq!(after, before);
}

// ------------------------------------------------------------------ 9. validation simulation

#[test]
fn a_failing_validation_simulation_names_the_file_and_cause_once() {
    let d = tempfile::tempdir().unwrap();
    support::copy_aircraft_and_tolerances(d.path());
    let aircraft = d.path().join("aircraft.toml");
    let text = std::fs::read_to_string(&aircraft).unwrap();
    assert!(text.contains("cm_alpha = -0.437"));
    std::fs::write(
        &aircraft,
        text.replace("cm_alpha = -0.437", "cm_alpha = 3.0"),
    )
    .unwrap();
    let unstable = Campaign::new("guards", "aircraft.toml")
        .tolerances("tolerances.toml")
        .case("short", 5.0, doublet(1.0, 1.0))
        .text();
    let fast = Campaign::new(
        "guards",
        &support::repo()
            .join(support::AIRCRAFT)
            .display()
            .to_string(),
    )
    .bundled_tolerances()
    .case("short", 5.0, doublet(1.0, 1.0))
    .text()
    .replace("airspeed_mps = 68.0", "airspeed_mps = 380.0");
    for (campaign, says) in [
        (&unstable, "diverges in the objective tests"),
        (
            &fast,
            "cannot be evaluated at this trim (no oscillation to fit",
        ),
    ] {
        std::fs::write(d.path().join("campaign.toml"), campaign).unwrap();
        let before = files(d.path());
        // `run` carries on: every case reports why it was not validated.
        let out = success(&run_in(
            d.path(),
            &["run", "campaign.toml", "--json", "--quiet"],
        ));
        let json: serde_json::Value = serde_json::from_str(&out).unwrap();
        let w = json["cases"][0]["warnings"].as_array().unwrap();
        assert!(
            w.iter().any(|w| {
                let w = w.as_str().unwrap();
                w.starts_with("validation not run: ")
                    && w.contains("campaign.toml")
                    && w.contains(says)
            }),
            "{w:?}"
        );
        // `validate` cannot: exit 1, the file and the cause, once.
        let line = one_error_line(
            &run_in(d.path(), &["validate", "campaign.toml", "--case", "short"]),
            1,
        );
        assert!(
            line.contains("campaign.toml") && line.contains(says),
            "{line}"
        );
        assert_eq!(files(d.path()), before);
    }
    // A sample rate the tests cannot use is the campaign file's error, before any work.
    let slow = Campaign::bundled("guards")
        .bundled_tolerances()
        .case("slow", 20.0, doublet(1.0, 4.0))
        .text()
        .replace("sample_rate_hz = 50.0", "sample_rate_hz = 1.5");
    std::fs::write(d.path().join("campaign.toml"), slow).unwrap();
    let before = files(d.path());
    for cmd in [
        &["run", "campaign.toml", "--out", "out"][..],
        &["validate", "campaign.toml", "--case", "slow"],
    ] {
        let line = one_error_line(&run_in(d.path(), cmd), 2);
        assert!(
            line.contains(
                "campaign.toml:3: `sample_rate_hz`: 1.5 Hz is too low for the validation tests"
            ),
            "{line}"
        );
    }
    assert!(!d.path().join("out").exists());
    assert_eq!(files(d.path()), before);
}

// ------------------------------------------------------------------ 10. long CSV content

#[test]
fn an_unterminated_quote_in_a_csv_gives_one_short_line() {
    let d = tempfile::tempdir().unwrap();
    // The quote swallows the rest of the file (multi-byte characters and newlines) into one
    // cell of a column the model reads.
    let csv = support::good_csv(60) + "2.4,1,1,1,\"" + &"\u{e9}\u{1F600}\n".repeat(3000);
    std::fs::write(d.path().join("rec.csv"), &csv).unwrap();
    std::fs::write(d.path().join("ident.toml"), IDENT).unwrap();
    let before = files(d.path());
    let line = one_error_line(&run_in(d.path(), &["identify", "ident.toml"]), 2);
    assert!(line.len() < 400, "{} bytes: {line}", line.len());
    assert!(
        line.contains("rec.csv: column `qdot_dps2`, data row 61 (line 62)")
            && line.contains("...(8999 characters)` is not a number"),
        "{line}"
    );
    // The library's message is as short (the property tests' limit is 4000 bytes).
    let e = campaign::ident::load(&d.path().join("ident.toml")).unwrap_err();
    assert!(e.one_line().len() < 400, "{}", e.one_line());
    // A header of a thousand long column names is listed short.
    let header: Vec<String> = (0..1000)
        .map(|i| format!("{}{i}", "x".repeat(300)))
        .collect();
    std::fs::write(d.path().join("rec.csv"), header.join(",") + "\n").unwrap();
    let line = one_error_line(&run_in(d.path(), &["identify", "ident.toml"]), 2);
    assert!(
        line.len() < 4000 && line.contains(" more)"),
        "{} bytes: {line}",
        line.len()
    );
    std::fs::write(d.path().join("rec.csv"), &csv).unwrap();
    assert_eq!(files(d.path()), before);
}
