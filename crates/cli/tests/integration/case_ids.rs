//! Case ids (`row01`, ... or a case's `id = "..."`): `--case`, the directories of
//! `run --out` and the reports; `run --records none|csv --plots none|svg`; records written at
//! the precision of a sensor (6 significant digits) that aeroid reads back.

use crate::support;

use proptest::prelude::*;
use std::path::Path;
use support::{assert_success, doublet, error_line, files, run_in, s3211, sweep, Campaign};

/// A campaign of three short cases (`sweep`, `3211`, `doublet`) of the research airliner with
/// sensor noise on every channel the identification reads, validated against the bundled
/// CCAR-60 tolerances, written in `dir`.
fn campaign_text() -> String {
    Campaign::bundled("ids")
        .seed(3)
        .noise(&[
            ("airspeed_mps", 0.1),
            ("alpha_deg", 0.05),
            ("q_dps", 0.05),
            ("az_mps2", 0.05),
            ("axk_mps2", 0.02),
            ("de_deg", 0.02),
        ])
        .bundled_tolerances()
        .case("sweep", 12.0, sweep(10.0, 2.5, 0.3, 12.0))
        .case("3211", 6.0, s3211(3.0, 0.5))
        .case("doublet", 5.0, doublet(3.0, 1.0))
        .text()
}

/// `text` with `id = "<id>"` given to the case named `name`.
fn with_id(text: &str, name: &str, id: &str) -> String {
    let line = format!("name = \"{name}\"\n");
    assert!(text.contains(&line), "no case {name}");
    text.replace(&line, &format!("id = \"{id}\"\n{line}"))
}

fn json(bytes: &[u8]) -> serde_json::Value {
    serde_json::from_slice(bytes).unwrap()
}

/// The case directories of a run's output (its top-level directories).
fn case_dirs(out: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn cases_get_default_ids_in_campaign_order_that_name_their_directories_and_report_entries() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("campaign.toml"), campaign_text()).unwrap();
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--quiet", "--out", "out"],
    );
    assert_success(&o);
    let out = d.path().join("out");
    assert_eq!(case_dirs(&out), ["row01", "row02", "row03"]);
    let report = json(&std::fs::read(out.join("report.json")).unwrap());
    let ids: Vec<(&str, &str)> = report["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["id"].as_str().unwrap(), c["name"].as_str().unwrap()))
        .collect();
    assert_eq!(
        ids,
        [("row01", "sweep"), ("row02", "3211"), ("row03", "doublet")]
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## row02: 3211 (seed 3)"), "{md}");
    assert!(md.contains("| row03 | doublet |"), "{md}");
    // The text report: each case's line starts with its id, then its name.
    let text = String::from_utf8(o.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("row01 "))
        .unwrap_or_else(|| panic!("no row01 line: {text}"));
    assert!(line.contains("sweep"), "{line}");
    // Seeds: the id and the seed, one directory each.
    let o = run_in(
        d.path(),
        &[
            "run",
            "campaign.toml",
            "--quiet",
            "--seeds",
            "2",
            "--out",
            "out2",
            "--records",
            "none",
            "--plots",
            "none",
        ],
    );
    assert_success(&o);
    assert_eq!(
        case_dirs(&d.path().join("out2")),
        [
            "row01_seed3",
            "row01_seed4",
            "row02_seed3",
            "row02_seed4",
            "row03_seed3",
            "row03_seed4"
        ]
    );
}

#[test]
fn ten_or_more_cases_get_ids_padded_to_the_width_of_the_count() {
    assert_eq!(campaign::default_case_id(0, 3), "row01");
    assert_eq!(campaign::default_case_id(11, 12), "row12");
    assert_eq!(campaign::default_case_id(0, 100), "row001");
    assert_eq!(campaign::default_case_id(99, 100), "row100");
    // The bundled Table 1 campaign: row01 to row12, its rows in order.
    let plan =
        campaign::load_campaign(&support::repo().join("configs/campaigns/table1.toml")).unwrap();
    for (i, c) in plan.cases.iter().enumerate() {
        assert_eq!(c.id, format!("row{:02}", i + 1));
        assert!(c.name.starts_with(&c.id), "{}", c.name);
    }
}

#[test]
fn case_accepts_an_explicit_id_or_the_full_name_and_a_miss_lists_the_ids_with_a_suggestion() {
    let d = tempfile::tempdir().unwrap();
    let text = with_id(&campaign_text(), "3211", "s3211-a");
    std::fs::write(d.path().join("campaign.toml"), &text).unwrap();
    // By id and by name: the same case, its id in the JSON.
    for key in ["s3211-a", "3211"] {
        let o = run_in(
            d.path(),
            &[
                "validate",
                "campaign.toml",
                "--case",
                key,
                "--json",
                "--no-fail",
            ],
        );
        assert_success(&o);
        let v = json(&o.stdout);
        assert_eq!(v["id"], "s3211-a", "{key}");
        assert_eq!(v["case"], "3211", "{key}");
    }
    let o = run_in(
        d.path(),
        &[
            "simulate",
            "campaign.toml",
            "--case",
            "row03",
            "--out",
            "r.csv",
        ],
    );
    assert_success(&o);
    let said = String::from_utf8(o.stdout).unwrap();
    assert!(said.contains("case row03 `doublet`"), "{said}");
    // The explicit id names the directory; the others keep their default ids.
    let o = run_in(
        d.path(),
        &[
            "run",
            "campaign.toml",
            "--quiet",
            "--out",
            "out",
            "--plots",
            "none",
        ],
    );
    assert_success(&o);
    assert_eq!(
        case_dirs(&d.path().join("out")),
        ["row01", "row03", "s3211-a"]
    );
    // A miss: one line, exit 2, the file, the ids, a did-you-mean; nothing written.
    for (args, want) in [
        (
            vec![
                "simulate",
                "campaign.toml",
                "--case",
                "row3",
                "--out",
                "x.csv",
            ],
            "did you mean `row03`?",
        ),
        (
            vec!["validate", "campaign.toml", "--case", "s3211a"],
            "did you mean `s3211-a`?",
        ),
    ] {
        let line = error_line(&run_in(d.path(), &args), 2);
        assert!(line.contains("campaign.toml"), "{line}");
        assert!(line.contains("case ids: row01, s3211-a, row03"), "{line}");
        assert!(line.contains(want), "{line}");
    }
    assert!(!d.path().join("x.csv").exists());
}

#[test]
fn bad_case_ids_are_one_line_input_errors_naming_the_file_line_and_key_and_nothing_is_written() {
    let base = campaign_text();
    // The line of `id = ...` given to the case `doublet` (the third).
    let doublet_line = |text: &str| {
        1 + text
            .lines()
            .position(|l| l.starts_with("id = "))
            .expect("an id line")
    };
    for (id, want) in [
        ("", "the id is empty"),
        ("a b", "only ASCII letters, digits"),
        ("../etc", "only ASCII letters, digits"),
        ("row.1", "only ASCII letters, digits"),
        ("käse", "only ASCII letters, digits"),
        (&"x".repeat(33), "at most 32"),
        // Another case's default id.
        ("row01", "is already the id of case 1 (`sweep`)"),
    ] {
        let d = tempfile::tempdir().unwrap();
        let text = with_id(&base, "doublet", id);
        std::fs::write(d.path().join("campaign.toml"), &text).unwrap();
        let line = error_line(
            &run_in(d.path(), &["run", "campaign.toml", "--out", "out"]),
            2,
        );
        let at = format!("campaign.toml:{}: `case.id`", doublet_line(&text));
        assert!(line.contains(&at), "{id:?}: want {at}: {line}");
        assert!(line.contains(want), "{id:?}: {line}");
        assert!(!d.path().join("out").exists(), "{id:?}: out written");
    }
    // A case without an id whose default id another case took: the error names it and says
    // to give it an id.
    let d = tempfile::tempdir().unwrap();
    let text = with_id(&base, "sweep", "row02");
    std::fs::write(d.path().join("campaign.toml"), &text).unwrap();
    let line = error_line(&run_in(d.path(), &["trim", "campaign.toml"]), 2);
    assert!(line.contains("`case.name`"), "{line}");
    assert!(
        line.contains("case `3211`: id `row02` is already the id of case 1 (`sweep`); it is this case's default id: give the case an `id`"),
        "{line}"
    );
}

#[test]
fn records_none_and_plots_none_leave_out_the_records_and_the_figures_and_nothing_else() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("campaign.toml"), campaign_text()).unwrap();
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec!["run", "campaign.toml", "--quiet", "--out", out];
        args.extend_from_slice(extra);
        assert_success(&run_in(d.path(), &args));
        files(&d.path().join(out))
    };
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    let all = run("all", &[]);
    let explicit = run("explicit", &["--records", "csv", "--plots", "svg"]);
    let tables = run("tables", &["--records", "none", "--plots", "none"]);
    let records = run("records", &["--plots", "none"]);
    let plots = run("plots", &["--records", "none"]);
    assert_eq!(all, explicit, "the defaults are csv and svg");
    let count =
        |f: &[(String, Vec<u8>)], ext: &str| names(f).iter().filter(|n| n.ends_with(ext)).count();
    assert_eq!(count(&all, "record.csv"), 3);
    assert!(count(&all, ".svg") >= 6, "{:?}", names(&all));
    // Each option removes exactly its files; the rest is byte-identical, but for
    // report.html, which inlines the figures the run wrote (and so holds them or not).
    for f in [&all, &tables, &records, &plots] {
        assert_eq!(names(f).iter().filter(|n| *n == "report.html").count(), 1);
    }
    let without =
        |f: &[(String, Vec<u8>)], drop: &dyn Fn(&str) -> bool| -> Vec<(String, Vec<u8>)> {
            f.iter()
                .filter(|(n, _)| !drop(n) && n != "report.html")
                .cloned()
                .collect()
        };
    // the records are record.csv; a figure is its SVG and the CSV of the data behind it
    let is_csv = |n: &str| n.ends_with("record.csv");
    let is_svg = |n: &str| n.ends_with(".svg") || (n.ends_with(".csv") && !is_csv(n));
    let kept = |f: &[(String, Vec<u8>)]| without(f, &|_| false);
    assert_eq!(kept(&tables), without(&all, &|n| is_csv(n) || is_svg(n)));
    assert_eq!(kept(&records), without(&all, &is_svg));
    assert_eq!(kept(&plots), without(&all, &is_csv));
    assert!(count(&all, "fit-M.csv") == 3 && count(&records, "fit-M.csv") == 0);
    assert_eq!(count(&tables, "identification.md"), 3);
    assert!(tables.iter().any(|(n, _)| n == "report.json"));
    // Without --out they have nothing to choose: one line, exit 2.
    for flag in ["--records", "--plots"] {
        let line = error_line(
            &run_in(d.path(), &["run", "campaign.toml", flag, "none"]),
            2,
        );
        assert!(line.contains("--out"), "{line}");
    }
}

/// The number of significant digits of a decimal number as written (`0.00120` has 3).
fn significant_digits(s: &str) -> usize {
    let mantissa = s.split(['e', 'E']).next().unwrap();
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let digits = digits.trim_start_matches('0');
    digits.len()
}

#[test]
fn run_records_hold_six_significant_digits_and_identify_reads_them_to_the_same_estimates() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("campaign.toml"), campaign_text()).unwrap();
    let o = run_in(
        d.path(),
        &[
            "run",
            "campaign.toml",
            "--quiet",
            "--out",
            "out",
            "--plots",
            "none",
        ],
    );
    assert_success(&o);
    let csv = std::fs::read_to_string(d.path().join("out/row01/record.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), report::csv::COLUMNS.join(","));
    let mut rows = 0;
    for line in lines {
        rows += 1;
        for (i, cell) in line.split(',').enumerate().skip(1) {
            let n = significant_digits(cell);
            assert!(n <= 6, "column {i}: {cell} has {n} digits");
            assert!(
                !cell.contains('.') || !cell.split('e').next().unwrap().ends_with('0'),
                "{cell}: not the shortest form"
            );
        }
    }
    assert_eq!(rows, 600, "12 s at 50 Hz");
    // The campaign's M equation identified from the written record with `aeroid identify`.
    std::fs::write(
        d.path().join("ident.toml"),
        r#"method = "ls"
[data]
files = ["out/row01/record.csv"]
time = "t_s"
[data.signals]
airspeed = { column = "airspeed_mps", unit = "m/s" }
alpha = { column = "alpha_deg", unit = "deg" }
q = { column = "q_dps", unit = "deg/s" }
theta = { column = "theta_deg", unit = "deg" }
elevator = { column = "de_deg", unit = "deg" }
[[equation]]
name = "M"
output = "qdot"
regressors = ["airspeed", "alpha", "q", "elevator", "bias"]
"#,
    )
    .unwrap();
    let o = run_in(d.path(), &["identify", "ident.toml", "--json"]);
    assert_success(&o);
    let ident = json(&o.stdout);
    let report = json(&std::fs::read(d.path().join("out/report.json")).unwrap());
    let ran = &report["cases"][0]["parameters"];
    let mut compared = 0;
    for p in ["M_V", "M_alpha", "M_q", "M_de"] {
        let a = ran[p]["estimate"]
            .as_f64()
            .unwrap_or_else(|| panic!("{p}: {ran}"));
        let b = ident["parameters"][p]["estimate"]
            .as_f64()
            .unwrap_or_else(|| panic!("{p}: {ident}"));
        let se = ran[p]["std_error"].as_f64().unwrap();
        // The rounding to 6 digits moves the estimate by far less than its uncertainty.
        assert!(
            (a - b).abs() <= 0.01 * se,
            "{p}: run {a}, identify from record.csv {b}, std error {se}"
        );
        compared += 1;
    }
    assert_eq!(compared, 4);
}

#[test]
fn the_time_column_resolves_the_sample_interval_of_long_fast_records() {
    // 3600 s at 1 kHz (the longest record a campaign takes, at a fast rate): every step as
    // read back lies within 0.1 % of the interval (the readers accept 2 %).
    let dt = 1e-3;
    let t: Vec<f64> = (0..=3_600_000).map(|k| k as f64 * dt).collect();
    let digits = report::csv::time_digits(&t);
    assert!(digits > report::csv::SENSOR_DIGITS, "{digits}");
    let read: Vec<f64> = t[t.len() - 2000..]
        .iter()
        .map(|v| {
            let mut s = String::new();
            report::csv::write_g(&mut s, *v, digits);
            s.parse().unwrap()
        })
        .collect();
    for w in read.windows(2) {
        assert!(((w[1] - w[0]) / dt - 1.0).abs() < 1e-3, "{w:?}");
    }
    // A record at 100 Hz keeps the short decimal form of its times.
    let t: Vec<f64> = (0..5000).map(|k| k as f64 * 0.01).collect();
    let mut s = String::new();
    report::csv::write_g(&mut s, t[4321], report::csv::time_digits(&t));
    assert_eq!(s, "43.21");
}

/// Writes `v` at sensor precision.
fn g6(v: f64) -> String {
    let mut s = String::new();
    report::csv::write_g(&mut s, v, report::csv::SENSOR_DIGITS);
    s
}

#[test]
fn sensor_precision_writes_the_shortest_six_digit_form() {
    for (v, want) in [
        (0.0, "0"),
        (0.5, "0.5"),
        (100.0, "100"),
        (68.123456789, "68.1235"),
        (-0.0123456789, "-0.0123457"),
        (1e-7, "1e-7"),
        (0.0001, "0.0001"),
        (1234567.0, "1.23457e6"),
        (999999.5, "1e6"),
        (123456.0, "123456"),
        (0.30000000000000004, "0.3"),
    ] {
        assert_eq!(g6(v), want, "{v:?}");
    }
}

proptest! {
    /// A reading of a sensor (at most 6 significant digits, any decade) is written back
    /// exactly as the number it was.
    #[test]
    fn a_six_digit_sensor_reading_round_trips_exactly(m in -999_999i64..=999_999, e in -12i32..=8) {
        let v: f64 = format!("{m}e{e}").parse().unwrap();
        let back: f64 = g6(v).parse().unwrap();
        prop_assert_eq!(back, v, "{} -> {}", v, g6(v));
    }

    /// Any value is written within half a unit of its sixth significant digit.
    #[test]
    fn any_value_is_written_within_half_a_unit_of_the_sixth_digit(v in -1e9f64..1e9) {
        let s = g6(v);
        let back: f64 = s.parse().unwrap();
        prop_assert!((back - v).abs() <= 5e-6 * v.abs() * (1.0 + 1e-12), "{} -> {}", v, s);
        prop_assert!(significant_digits(&s) <= 6, "{}", s);
    }
}

#[test]
fn table1_records_at_sensor_precision_are_under_half_the_bytes_of_every_digit() {
    // `run --out` on the bundled Table 1 campaign; each record.csv is the record that
    // `simulate` flies for the case (the same bytes), and every digit of it would take
    // more than twice the room.
    let d = tempfile::tempdir().unwrap();
    let path = support::repo().join("configs/campaigns/table1.toml");
    let o = run_in(
        d.path(),
        &[
            "run",
            path.to_str().unwrap(),
            "--quiet",
            "--out",
            "out",
            "--plots",
            "none",
        ],
    );
    assert_success(&o);
    let plan = campaign::load_campaign(&path).unwrap();
    let (mut sensor, mut full) = (0, 0);
    for c in &plan.cases {
        let written = std::fs::read(d.path().join("out").join(&c.id).join("record.csv")).unwrap();
        let rec = campaign::pipeline::simulate_case(&plan, &c.id, None, false).unwrap();
        let six = report::csv::to_csv(&rec, false, report::csv::Precision::Sensor);
        assert!(
            written == six.as_bytes(),
            "{}: run and simulate differ",
            c.id
        );
        sensor += written.len();
        full += report::csv::to_csv(&rec, false, report::csv::Precision::Full).len();
    }
    eprintln!(
        "table1 record.csv: {sensor} bytes at 6 significant digits, {full} bytes with every digit ({:.1} %)",
        100.0 * sensor as f64 / full as f64
    );
    assert!(2 * sensor < full, "{sensor} vs {full}");
}
