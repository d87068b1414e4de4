//! Bad-input matrix and numerical edge cases, run through the built `aeroid` binary.
//!
//! Every bad file must give exit status 2, exactly one non-empty line on stderr naming the
//! file and the key (or row and column), no panic, nothing on stdout, and no output file
//! (nor temporary file) when `--out` was given. docs/failure-modes.md lists these cases.

use crate::support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use support::{assert_success, doublet, good_csv, sweep, walk, Campaign, BIN, IDENT};

/// A short, valid campaign (one 5 s case at 50 Hz) beside its aircraft and tolerance files.
fn short_campaign() -> Campaign {
    Campaign::new("bad-input", "aircraft.toml")
        .tolerances("tolerances.toml")
        .case("short", 5.0, sweep(10.0, 2.0, 0.5, 5.0))
}

/// The text of [`short_campaign`].
fn campaign() -> String {
    short_campaign().text()
}

struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Fixture {
        let f = Fixture {
            dir: tempfile::tempdir().unwrap(),
        };
        f.write("campaign.toml", &campaign());
        support::copy_aircraft_and_tolerances(f.dir.path());
        f.write("ident.toml", IDENT);
        f.write("rec.csv", &good_csv(200));
        f
    }
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
    fn write(&self, name: &str, text: &str) {
        std::fs::write(self.path(name), text).unwrap();
    }
    fn read(&self, name: &str) -> String {
        std::fs::read_to_string(self.path(name)).unwrap()
    }
    /// Replaces `from` (which must occur) by `to` in file `name`.
    fn edit(&self, name: &str, from: &str, to: &str) {
        let t = self.read(name);
        assert!(t.contains(from), "{name} has no `{from}`");
        self.write(name, &t.replacen(from, to, 1));
    }
    fn run(&self, args: &[&str]) -> Output {
        Command::new(BIN)
            .args(args)
            .current_dir(self.dir.path())
            .env("RUST_BACKTRACE", "0")
            .output()
            .unwrap()
    }
    /// `aeroid run campaign.toml --out out --quiet`; asserts the bad-input contract and
    /// returns the error line.
    fn bad_run(&self) -> String {
        let o = self.run(&["run", "campaign.toml", "--out", "out", "--quiet", "--json"]);
        let line = assert_bad(&o);
        assert!(
            !self.path("out").exists(),
            "an output directory was created: {line}"
        );
        assert_no_temporaries(self.dir.path());
        line
    }
    fn bad_identify(&self) -> String {
        let o = self.run(&["identify", "ident.toml", "--json"]);
        let line = assert_bad(&o);
        assert_no_temporaries(self.dir.path());
        line
    }
}

/// Exit 2, nothing on stdout, one non-empty line on stderr without a panic.
fn assert_bad(o: &Output) -> String {
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    assert_eq!(o.status.code(), Some(2), "status {:?}: {stderr}", o.status);
    assert!(stdout.is_empty(), "stdout: {stdout}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "not one line: {stderr:?}");
    let line = lines[0].to_string();
    assert!(line.starts_with("aeroid: error: "), "{line}");
    assert!(line.len() < 2000, "an error line of {} bytes", line.len());
    line
}

fn assert_no_temporaries(dir: &Path) {
    for e in walk(dir) {
        let name = e.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.contains(".tmp"),
            "temporary file left: {}",
            e.display()
        );
    }
}

/// Asserts that `line` names every one of `parts`.
#[track_caller]
fn names(line: &str, parts: &[&str]) {
    for p in parts {
        assert!(line.contains(p), "`{p}` missing from: {line}");
    }
}

// ------------------------------------------------------------------ campaign file

#[test]
fn campaign_file_errors() {
    let f = Fixture::new();
    // The fixture itself is good (and fast).
    let o = f.run(&["run", "campaign.toml", "--quiet", "--json"]);
    assert_success(&o);

    let cases: &[(&str, &str, &[&str])] = &[
        // unknown key
        (
            "law = \"fbw\"",
            "law = \"fbw\"\nk_qq = 1.0",
            &["campaign.toml:11", "k_qq"],
        ),
        // missing key
        ("altitude_m = 1000.0", "", &["campaign.toml", "altitude_m"]),
        // wrong type
        (
            "record_s = 5.0",
            "record_s = \"five\"",
            &["campaign.toml:24", "string", "record_s"],
        ),
        (
            "[trim]",
            "trim = 3\n[trimx]",
            &["campaign.toml:5", "trim = 3"],
        ),
        // non-physical values
        (
            "record_s = 5.0",
            "record_s = 0.0",
            &["campaign.toml:24", "case.record_s"],
        ),
        (
            "record_s = 5.0",
            "record_s = -5.0",
            &["campaign.toml:24", "case.record_s"],
        ),
        (
            "sample_rate_hz = 50.0",
            "sample_rate_hz = 0.0",
            &["campaign.toml:3", "sample_rate_hz"],
        ),
        (
            "airspeed_mps = 68.0",
            "airspeed_mps = -68.0",
            &["campaign.toml:6", "trim.airspeed_mps"],
        ),
        (
            "alpha_deg = 0.05",
            "alpha_deg = -0.05",
            &["campaign.toml:15", "sensors.noise.alpha_deg"],
        ),
        (
            "duration_s = 5.0",
            "duration_s = 0.0",
            &["campaign.toml:25", "duration_s"],
        ),
        (
            "amplitude_deg = 10.0",
            "amplitude_deg = 500.0",
            &["campaign.toml:25", "amplitude_deg"],
        ),
        // NaN / inf
        (
            "sample_rate_hz = 50.0",
            "sample_rate_hz = nan",
            &["campaign.toml:3", "sample_rate_hz", "NaN"],
        ),
        (
            "record_s = 5.0",
            "record_s = inf",
            &["campaign.toml:24", "record_s", "inf"],
        ),
        (
            "altitude_m = 1000.0",
            "altitude_m = -inf",
            &["campaign.toml:7", "altitude_m"],
        ),
        (
            "amplitude_deg = 10.0",
            "amplitude_deg = nan",
            &["campaign.toml:25", "amplitude_deg"],
        ),
        // absurdly large
        (
            "record_s = 5.0",
            "record_s = 1e308",
            &["campaign.toml:24", "record_s", "1e308"],
        ),
        ("seed = 1", "seed = 1e308", &["campaign.toml:13", "seed"]),
        // unknown names: units, kinds, laws, columns, method
        (
            "alpha_deg = 0.05",
            "alpha_furlong = 0.05",
            &["campaign.toml:15", "alpha_furlong"],
        ),
        (
            "kind = \"sweep\"",
            "kind = \"sweeep\"",
            &["campaign.toml:25", "sweeep"],
        ),
        (
            "law = \"fbw\"",
            "law = \"magic\"",
            &["campaign.toml:10", "magic"],
        ),
        (
            "[validation]",
            "[identification]\nmethod = \"guess\"\n[validation]",
            &["campaign.toml", "method", "guess"],
        ),
        // a record shorter than the model needs
        (
            "record_s = 5.0",
            "record_s = 0.1",
            &["campaign.toml:24", "record_s", "too few"],
        ),
        // frequency above Nyquist: the case's excitation line
        (
            "start_rad_s = 2.0",
            "start_rad_s = 400.0",
            &["campaign.toml:25", "Nyquist"],
        ),
        // files that do not exist
        (
            "aircraft = \"aircraft.toml\"",
            "aircraft = \"nope.toml\"",
            &["campaign.toml:2", "nope.toml"],
        ),
        (
            "tolerances = \"tolerances.toml\"",
            "tolerances = \"nope.toml\"",
            &["campaign.toml:20", "nope.toml"],
        ),
    ];
    for (from, to, want) in cases {
        f.write("campaign.toml", &campaign());
        f.edit("campaign.toml", from, to);
        eprintln!("campaign: `{from}` -> `{to}`");
        let line = f.bad_run();
        names(&line, want);
    }
    // Two cases with the same name, and two whose directories would clash (second case: its line).
    let with_second = |name: &str, record_s: f64| {
        short_campaign()
            .case(name, record_s, doublet(1.0, 1.0))
            .text()
    };
    f.write("campaign.toml", &with_second("short", 5.0));
    names(
        &f.bad_run(),
        &["campaign.toml:28", "`short` is given twice"],
    );
    // Names are titles: `short?`, `???` and `..` are names like any other (they named the
    // case directories once, and were refused); the directories are the ids.
    for (text, dirs) in [
        (with_second("short?", 5.0), &["row01", "row02"][..]),
        (
            campaign().replace("name = \"short\"", "name = \"???\""),
            &["row01"][..],
        ),
        (
            campaign().replace("name = \"short\"", "name = \"..\""),
            &["row01"][..],
        ),
    ] {
        let _ = std::fs::remove_dir_all(f.path("out"));
        f.write("campaign.toml", &text);
        assert_success(&f.run(&["run", "campaign.toml", "--out", "out", "--quiet"]));
        let mut got: Vec<String> = std::fs::read_dir(f.path("out"))
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.path().is_dir())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        got.sort();
        assert_eq!(got, dirs);
    }
    let _ = std::fs::remove_dir_all(f.path("out"));
    // Errors in the second case point at the second case's line.
    f.write("campaign.toml", &with_second("second", 0.0));
    names(&f.bad_run(), &["campaign.toml:29", "second"]);
    // Empty file, whitespace only, binary garbage, a TOML syntax error, no cases.
    for (text, want) in [
        ("", "empty"),
        ("  \n\t\n", "empty"),
        ("name = \"x\"\n[trim\n", "campaign.toml:2"),
        ("name = \"bad-input\"\n", "missing field"),
    ] {
        f.write("campaign.toml", text);
        names(&f.bad_run(), &["campaign.toml", want]);
    }
    std::fs::write(f.path("campaign.toml"), [0xff, 0xfe, 0, 1, 2]).unwrap();
    names(&f.bad_run(), &["campaign.toml", "UTF-8"]);
    f.write(
        "campaign.toml",
        &campaign()
            .replace("[[case]]\nname = \"short\"", "[[nocase]]\nname = \"short\"")
            .replace("record_s = 5.0\nexcitation", "record_s = 5.0\nexcitationx"),
    );
    names(&f.bad_run(), &["campaign.toml", "nocase"]);
    let no_cases = campaign().split("[[case]]").next().unwrap().to_string();
    f.write("campaign.toml", &no_cases);
    names(&f.bad_run(), &["campaign.toml", "no [[case]]"]);
    // A file that does not exist.
    let o = f.run(&["run", "missing.toml", "--out", "out", "--quiet"]);
    names(&assert_bad(&o), &["missing.toml", "cannot read"]);
}

#[test]
fn absurdly_long_values_give_a_short_line() {
    let f = Fixture::new();
    let long = "k".repeat(1 << 20);
    // A 1 MB key.
    f.write("campaign.toml", &format!("{long} = 1\n{}", campaign()));
    let line = f.bad_run();
    names(&line, &["campaign.toml:1", "unknown key", "characters)"]);
    assert!(line.len() < 600, "{}", line.len());
    // A 1 MB campaign name and case name.
    f.write(
        "campaign.toml",
        &campaign().replace("name = \"bad-input\"", &format!("name = \"{long}\"")),
    );
    names(
        &f.bad_run(),
        &["campaign.toml:1", "`name`", "characters long"],
    );
    f.write(
        "campaign.toml",
        &campaign().replace("name = \"short\"", &format!("name = \"{long}\"")),
    );
    names(
        &f.bad_run(),
        &["campaign.toml:23", "case.name", "characters long"],
    );
    // A newline in a name would break every one-line message and table.
    f.write(
        "campaign.toml",
        &campaign().replace("name = \"short\"", "name = \"a\\nb\""),
    );
    names(&f.bad_run(), &["campaign.toml:23", "control character"]);
    // A 1 MB string where a number belongs.
    f.write(
        "campaign.toml",
        &campaign().replace("record_s = 5.0", &format!("record_s = \"{long}\"")),
    );
    let line = f.bad_run();
    names(&line, &["campaign.toml:24", "invalid type"]);
    assert!(line.len() < 600, "{}", line.len());
    // A 1 MB CSV header.
    f.write("rec.csv", &format!("t_s,{long}\n1,2\n"));
    let line = f.bad_identify();
    names(&line, &["rec.csv", "alpha_deg"]);
    assert!(line.len() < 600, "{}", line.len());
}

// ------------------------------------------------------------------ aircraft file

#[test]
fn aircraft_file_errors() {
    let f = Fixture::new();
    let good = f.read("aircraft.toml");
    let cases: &[(&str, &str, &[&str])] = &[
        ("cl_q = 5.0", "cl_qq = 5.0", &["aircraft.toml:21", "cl_qq"]),
        ("cm_de = -1.02", "", &["aircraft.toml", "cm_de"]),
        (
            "cl_q = 5.0",
            "cl_q = \"five\"",
            &["aircraft.toml:21", "string"],
        ),
        (
            "mass_kg = 45000.0",
            "mass_kg = -45000.0",
            &["aircraft.toml:10", "mass.mass_kg"],
        ),
        (
            "mass_kg = 45000.0",
            "mass_kg = 0.0",
            &["aircraft.toml:10", "mass.mass_kg"],
        ),
        (
            "mass_kg = 45000.0",
            "mass_kg = nan",
            &["aircraft.toml:10", "mass.mass_kg"],
        ),
        (
            "mass_kg = 45000.0",
            "mass_kg = 1e308",
            &["aircraft.toml:10", "mass.mass_kg", "1e308"],
        ),
        (
            "mass_kg = 45000.0",
            "mass_kg = 45.0",
            &["aircraft.toml:10", "mass.mass_kg", "plausible"],
        ),
        (
            "iyy_kg_m2 = 5.0e6",
            "iyy_kg_m2 = inf",
            &["aircraft.toml:11", "iyy_kg_m2"],
        ),
        (
            "mean_chord_m = 4.19",
            "mean_chord_m = 1e-300",
            &["aircraft.toml:15", "mean_chord_m"],
        ),
        ("cd0 = 0.06", "cd0 = inf", &["aircraft.toml:24", "aero.cd0"]),
        (
            "time_constant_s = 0.05",
            "time_constant_s = 0.0",
            &["aircraft.toml:39", "time_constant_s"],
        ),
        // in the file's unit, deg/s (not rad/s)
        (
            "rate_limit_deg_s = 60.0",
            "rate_limit_deg_s = -1.0",
            &["aircraft.toml:40", "rate_limit_deg_s", "-1 must"],
        ),
        (
            "position_limit_deg = 30.0",
            "position_limit_deg = 0.0",
            &["aircraft.toml:41", "position_limit_deg"],
        ),
        (
            "alpha_max_deg = 14.0",
            "alpha_max_deg = 95.0",
            &["aircraft.toml:44", "alpha_max_deg"],
        ),
        (
            "thrust_angle_deg = 2.0",
            "thrust_angle_deg = 200.0",
            &["aircraft.toml:34", "thrust_angle_deg"],
        ),
        ("[limits]", "[limitz]", &["aircraft.toml", "limitz"]),
    ];
    for (from, to, want) in cases {
        f.write("aircraft.toml", &good);
        f.edit("aircraft.toml", from, to);
        names(&f.bad_run(), want);
    }
    f.write("aircraft.toml", "");
    names(&f.bad_run(), &["aircraft.toml", "empty"]);
    f.write(
        "aircraft.toml",
        &good.replace("name = \"research", "name = \"\"\nxname = \"research"),
    );
    names(&f.bad_run(), &["aircraft.toml"]);
}

// ------------------------------------------------------------------ tolerance file

#[test]
fn tolerance_file_errors() {
    let f = Fixture::new();
    let good = f.read("tolerances.toml");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "period_pct = 10.0",
            "period_pct = 10.0\nperiod_pc = 1.0",
            &["tolerances.toml", "period_pc"],
        ),
        ("period_pct = 10.0", "", &["tolerances.toml", "period_pct"]),
        (
            "period_pct = 10.0",
            "period_pct = \"ten\"",
            &["tolerances.toml", "string"],
        ),
        (
            "period_pct = 10.0",
            "period_pct = -10.0",
            &["tolerances.toml", "period_pct"],
        ),
        (
            "window_s = 20.0",
            "window_s = 0.0",
            &["tolerances.toml", "window_s"],
        ),
        (
            "pitch_angle_deg = 1.5",
            "pitch_angle_deg = nan",
            &["tolerances.toml", "pitch_angle_deg"],
        ),
        (
            "pitch_rate_deg_s = 2.0",
            "pitch_rate_deg_s = inf",
            &["tolerances.toml", "pitch_rate_deg_s"],
        ),
    ];
    for (from, to, want) in cases {
        f.write("tolerances.toml", &good);
        f.edit("tolerances.toml", from, to);
        names(&f.bad_run(), want);
    }
    f.write("tolerances.toml", "");
    names(&f.bad_run(), &["tolerances.toml", "empty"]);
}

// ------------------------------------------------------------------ identification file

#[test]
fn identification_file_errors() {
    let f = Fixture::new();
    let o = f.run(&["identify", "ident.toml", "--json"]);
    assert_success(&o);
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "time = \"t_s\"",
            "time = \"t_s\"\ntimes = 1",
            &["ident.toml:4", "times"],
        ),
        ("time = \"t_s\"\n", "", &["ident.toml", "time"]),
        (
            "files = [\"rec.csv\"]",
            "files = \"rec.csv\"",
            &["ident.toml:2", "sequence"],
        ),
        (
            "files = [\"rec.csv\"]",
            "files = []",
            &["ident.toml", "data.files"],
        ),
        (
            "unit = \"deg/s\"",
            "unit = \"deg/fortnight\"",
            &["ident.toml", "data.signals.q.unit", "deg/fortnight"],
        ),
        (
            "unit = \"deg/s\"",
            "unit = \"m/s\"",
            &["ident.toml", "data.signals.q.unit"],
        ),
        (
            "output = \"qdot\"",
            "output = \"pdot\"",
            &["ident.toml", "output", "pdot"],
        ),
        (
            "\"bias\"]",
            "\"beta\"]",
            &["ident.toml", "regressors", "beta"],
        ),
        (
            "regressors = [\"alpha\", \"q\", \"elevator\", \"bias\"]",
            "regressors = []",
            &["ident.toml", "regressors"],
        ),
        (
            "time = \"t_s\"",
            "time = \"t_s\"\nt_start_s = nan",
            &["ident.toml", "t_start_s"],
        ),
        (
            "time = \"t_s\"",
            "time = \"t_s\"\nt_end_s = inf",
            &["ident.toml", "t_end_s"],
        ),
        (
            "time = \"t_s\"",
            "time = \"t_s\"\nt_start_s = 5.0\nt_end_s = 1.0",
            &["ident.toml", "t_end_s"],
        ),
        (
            "time = \"t_s\"",
            "time = \"t_s\"\nairspeed_ref_mps = -5.0",
            &["ident.toml", "airspeed_ref_mps"],
        ),
        (
            "time = \"t_s\"",
            "time = \"t_s\"\nt_start_s = 1.0\nt_end_s = 1.1",
            &["ident.toml", "window", "samples"],
        ),
        (
            "column = \"de_deg\"",
            "column = \"de\"",
            &["ident.toml", "rec.csv", "`de`"],
        ),
        (
            "files = [\"rec.csv\"]",
            "files = [\"nope.csv\"]",
            &["ident.toml", "nope.csv"],
        ),
    ];
    for (from, to, want) in cases {
        f.write("ident.toml", IDENT);
        f.edit("ident.toml", from, to);
        names(&f.bad_identify(), want);
    }
    f.write("ident.toml", "");
    names(&f.bad_identify(), &["ident.toml", "empty"]);
    // Differentiation settings (qdot differentiated from q).
    let diff = support::ident_differentiated();
    for (d, want) in [
        ("half_window_s = -1.0", "half_window_s"),
        ("half_window_s = nan", "half_window_s"),
        ("poly_order = 0", "poly_order"),
        ("poly_order = 1000000", "poly_order"),
        ("half_window_s = 100.0", "half_window_s"),
        ("half_window_s = 5.0", "samples"),
    ] {
        f.write("ident.toml", &format!("{diff}[differentiation]\n{d}\n"));
        names(&f.bad_identify(), &["ident.toml", want]);
    }
}

/// ident-ls: a huge differentiation window overflows (`attempt to multiply with overflow`
/// at crates/ident-ls/src/diff.rs:153) instead of an error.
#[test]
fn huge_differentiation_window_is_an_error() {
    let f = Fixture::new();
    let diff = support::ident_differentiated();
    f.write(
        "ident.toml",
        &format!("{diff}[differentiation]\nhalf_window_s = 1e308\n"),
    );
    names(&f.bad_identify(), &["ident.toml", "half_window_s"]);
}

// ------------------------------------------------------------------ flight CSV

/// The good CSV with the cell of data row `row` (1-based) and column `col` replaced.
fn with_cell(row: usize, col: usize, value: &str) -> String {
    let mut lines: Vec<String> = good_csv(200).lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[row].split(',').map(String::from).collect();
    cells[col] = value.into();
    lines[row] = cells.join(",");
    lines.join("\n") + "\n"
}

#[test]
fn csv_errors() {
    let f = Fixture::new();
    let cases: Vec<(String, Vec<&str>)> = vec![
        (String::new(), vec!["rec.csv", "empty"]),
        (
            support::CSV_HEADER.to_string(),
            vec!["rec.csv", "no data rows"],
        ),
        (
            with_cell(10, 1, "NaN"),
            vec!["rec.csv", "alpha_deg", "row 10", "line 11"],
        ),
        (
            with_cell(10, 1, "nan"),
            vec!["rec.csv", "alpha_deg", "row 10"],
        ),
        (
            with_cell(7, 4, "inf"),
            vec!["rec.csv", "qdot_dps2", "row 7"],
        ),
        (
            with_cell(7, 4, "-inf"),
            vec!["rec.csv", "qdot_dps2", "row 7"],
        ),
        (with_cell(7, 2, ""), vec!["rec.csv", "q_dps", "row 7"]),
        (with_cell(7, 2, "1,5"), vec!["rec.csv", "row 7"]),
        (with_cell(7, 3, "abc"), vec!["rec.csv", "de_deg", "row 7"]),
        (with_cell(50, 0, "1e400"), vec!["rec.csv", "t_s", "row 50"]),
        // duplicated and decreasing time
        (with_cell(5, 0, "0.12"), vec!["rec.csv", "t_s", "row 5"]),
        (with_cell(5, 0, "0.0"), vec!["rec.csv", "t_s", "row 5"]),
        // a gap (irregular sampling)
        (with_cell(5, 0, "0.17"), vec!["rec.csv", "t_s", "row 5"]),
        // too short for the model
        (good_csv(5), vec!["rec.csv", "5 data rows"]),
        // a row with a cell missing
        (
            good_csv(20).replacen("\n0.08,", "\n0.08,1,", 1),
            vec!["rec.csv", "line 4"],
        ),
    ];
    for (csv, want) in cases {
        f.write("rec.csv", &csv);
        names(&f.bad_identify(), &want);
    }
    std::fs::write(f.path("rec.csv"), [0xff, 0xfe, 0, b'\n', 1]).unwrap();
    names(&f.bad_identify(), &["rec.csv"]);
    // A column of constants: an error naming the regressors, never NaN.
    for value in ["1.5", "0"] {
        let mut lines: Vec<String> = good_csv(200).lines().map(String::from).collect();
        for l in lines.iter_mut().skip(1) {
            let mut c: Vec<&str> = l.split(',').collect();
            c[3] = value;
            *l = c.join(",");
        }
        f.write("rec.csv", &(lines.join("\n") + "\n"));
        names(&f.bad_identify(), &["ident.toml", "M_de", "collinear"]);
    }
}

/// ident-ls read_csv: a header naming a column twice is accepted and one of them is used.
#[test]
fn duplicated_csv_column_is_an_error() {
    let f = Fixture::new();
    f.write("rec.csv", &good_csv(200).replacen("qdot_dps2", "de_deg", 1));
    f.edit(
        "ident.toml",
        "column = \"qdot_dps2\"",
        "column = \"de_deg\"",
    );
    names(&f.bad_identify(), &["rec.csv", "de_deg"]);
}

/// ident-ls: a finite but huge value (1e308) overflows the regression: NaN in the JSON,
/// or a misleading "collinear" diagnosis.
#[test]
fn huge_csv_value_is_an_error() {
    let f = Fixture::new();
    f.write("rec.csv", &with_cell(7, 4, "1e308"));
    names(&f.bad_identify(), &["rec.csv", "qdot_dps2", "row 7"]);
}

// ------------------------------------------------------------------ numerical edge cases

/// Fails on a `null` (serde_json's NaN or infinity) anywhere but in the documented optional
/// keys, and on a non-finite number.
fn assert_numbers_finite(v: &serde_json::Value, path: &str) {
    // The documented optional keys: a parameter without a reference value, a check without an
    // alternative, and what a model whose phugoid does not oscillate lacks (its fit, and the
    // model value and error of its phugoid rows, and the period of a real eigenvalue pair).
    const OPTIONAL: [&str; 7] = [
        "reference",
        "relative_error_pct",
        "decided_by",
        "model_fit",
        "model",
        "error",
        "period_s",
    ];
    match v {
        serde_json::Value::Null => {
            let key = path.rsplit('.').next().unwrap_or("");
            assert!(OPTIONAL.contains(&key), "null at {path}");
        }
        serde_json::Value::Number(n) => {
            assert!(n.as_f64().is_some_and(f64::is_finite), "{path}: {n}")
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                assert_numbers_finite(x, &format!("{path}[{i}]"));
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                assert_numbers_finite(x, &format!("{path}.{k}"));
            }
        }
        _ => {}
    }
}

fn run_json(f: &Fixture) -> (Output, Option<serde_json::Value>) {
    let o = f.run(&["run", "campaign.toml", "--json", "--quiet"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("NaN"), "{text}");
    let v = serde_json::from_str(&text).ok();
    (o, v)
}

#[test]
fn no_excitation_is_diagnosed_not_nan() {
    // Closed loop, no excitation and no sensor noise: every regressor is constant.
    let f = Fixture::new();
    let quiet = short_campaign()
        .noise(&[])
        .text()
        .replace("amplitude_deg = 10.0", "amplitude_deg = 0.0");
    f.write("campaign.toml", &quiet);
    let (o, v) = run_json(&f);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(o.status.success(), "{stderr}");
    let v = v.expect("JSON report");
    assert_numbers_finite(&v, "");
    let c = &v["cases"][0];
    let err = c["error"].as_str().unwrap_or("");
    assert!(
        err.contains("collinear") || err.contains("excitation"),
        "{c}"
    );
    // With sensor noise only (no excitation): a collinearity warning or error, never NaN.
    f.write(
        "campaign.toml",
        &campaign().replace("amplitude_deg = 10.0", "amplitude_deg = 0.0"),
    );
    let (o, v) = run_json(&f);
    assert_success(&o);
    let v = v.unwrap();
    assert_numbers_finite(&v, "");
    let c = &v["cases"][0];
    let said = format!("{} {}", c["warnings"], c["error"]);
    assert!(said.contains("collinear"), "{said}");
}

#[test]
fn unstable_airframe_is_diagnosed_not_nan() {
    // Open loop with a strongly positive cm_alpha: the airplane diverges.
    let f = Fixture::new();
    f.edit("aircraft.toml", "cm_alpha = -0.437", "cm_alpha = 3.0");
    f.edit("campaign.toml", "law = \"fbw\"", "law = \"open-loop\"");
    f.edit("campaign.toml", "record_s = 5.0", "record_s = 20.0");
    let (o, v) = run_json(&f);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    match v {
        // The case is reported with its diagnosis.
        Some(v) => {
            assert!(o.status.success());
            assert_numbers_finite(&v, "");
            let said = format!("{} {}", v["cases"][0]["warnings"], v["cases"][0]["error"]);
            assert!(said.contains("diverge"), "{said}");
        }
        // Or the run stops with one line that says so.
        None => {
            assert_eq!(stderr.lines().count(), 1, "{stderr}");
            assert!(stderr.contains("diverged"), "{stderr}");
            assert!(o.stdout.is_empty());
        }
    }
}

#[test]
fn rate_limited_excitation_is_warned() {
    // A fast sweep: 20 deg at 12 rad/s asks for 240 deg/s of a 60 deg/s actuator.
    let f = Fixture::new();
    f.edit(
        "campaign.toml",
        "amplitude_deg = 10.0, start_rad_s = 2.0",
        "amplitude_deg = 20.0, start_rad_s = 12.0",
    );
    let (o, v) = run_json(&f);
    assert_success(&o);
    let v = v.unwrap();
    assert_numbers_finite(&v, "");
    let w = v["cases"][0]["warnings"].to_string();
    assert!(w.contains("rate limited"), "{w}");
    // The gentle case of the fixture is not rate limited.
    f.write("campaign.toml", &campaign());
    let (_, v) = run_json(&f);
    let v = v.unwrap();
    assert_numbers_finite(&v, "");
    assert!(!v["cases"][0]["warnings"]
        .to_string()
        .contains("rate limited"));
}

#[test]
fn failed_trim_is_an_input_error() {
    let f = Fixture::new();
    f.edit(
        "campaign.toml",
        "airspeed_mps = 68.0",
        "airspeed_mps = 30.0",
    );
    names(&f.bad_run(), &["campaign.toml", "trim", "too slow"]);
    let o = f.run(&["trim", "campaign.toml", "--json"]);
    names(&assert_bad(&o), &["campaign.toml", "too slow"]);
    let o = f.run(&[
        "simulate",
        "campaign.toml",
        "--case",
        "short",
        "--out",
        "rec_out.csv",
    ]);
    names(&assert_bad(&o), &["campaign.toml", "too slow"]);
    assert!(!f.path("rec_out.csv").exists());
    assert_no_temporaries(f.dir.path());
}

#[test]
fn identify_json_has_no_null_on_good_data() {
    let f = Fixture::new();
    let o = f.run(&["identify", "ident.toml", "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_numbers_finite(&v, "");
    // Eleven rows: enough for four parameters, and still no NaN.
    f.write("rec.csv", &good_csv(11));
    let o = f.run(&["identify", "ident.toml", "--json"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    if o.status.success() {
        assert_numbers_finite(&serde_json::from_slice(&o.stdout).unwrap(), "");
    } else {
        assert_bad(&o);
    }
}

#[test]
fn an_unknown_method_flag_is_refused_with_the_known_methods() {
    for cmd in [
        &["run", "configs/campaigns/table1.toml"][..],
        &["identify", "configs/attas/attas-ls.toml"],
    ] {
        let o = Command::new(support::BIN)
            .current_dir(support::repo())
            .args(cmd)
            .args(["--method", "magic"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("magic"), "{err}");
        for m in ["ls", "output-error", "ftr", "iv"] {
            assert!(err.contains(m), "{m} missing from: {err}");
        }
        assert!(o.stdout.is_empty());
    }
    let help = Command::new(support::BIN)
        .args(["identify", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(
        help.contains("output-error") && help.contains("Fourier-transform regression"),
        "{help}"
    );
}
