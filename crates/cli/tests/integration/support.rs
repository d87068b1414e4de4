//! Fixtures shared by the CLI integration tests: the repository's paths, a campaign-file
//! builder, the identification file and flight record they use, and small helpers to run
//! the built binary and look at what it wrote.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The built `aeroid` binary.
pub const BIN: &str = env!("CARGO_BIN_EXE_aeroid");

/// The bundled research airliner, relative to the repository root.
pub const AIRCRAFT: &str = "configs/aircraft/research-airliner.toml";
/// The bundled CCAR-60 tolerance set, relative to the repository root.
pub const TOLERANCES: &str = "configs/tolerances/ccar60.toml";

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The text of a file of the repository (`rel` to its root).
pub fn repo_text(rel: &str) -> String {
    std::fs::read_to_string(repo().join(rel)).unwrap()
}

/// Copies the bundled aircraft and tolerance files into `dir` as `aircraft.toml` and
/// `tolerances.toml`, so that a campaign there can name them by relative path.
pub fn copy_aircraft_and_tolerances(dir: &Path) {
    std::fs::write(dir.join("aircraft.toml"), repo_text(AIRCRAFT)).unwrap();
    std::fs::write(dir.join("tolerances.toml"), repo_text(TOLERANCES)).unwrap();
}

// ------------------------------------------------------------------ campaign files

/// A campaign file at 50 Hz, trimmed at 68 m/s and 1000 m, flown with the fly-by-wire law.
/// What the tests vary is set by the builder methods; `text()` writes the TOML, with
/// sections separated by blank lines (tests that name line numbers rely on that layout).
#[derive(Clone, Debug)]
pub struct Campaign {
    name: String,
    aircraft: String,
    seed: u64,
    noise: Vec<(String, f64)>,
    validation: Option<String>,
    cases: Vec<(String, f64, String)>,
}

impl Campaign {
    /// Campaign `name` over the aircraft file `aircraft` (a path as written in the file),
    /// seed 1, noise on alpha, q and az (0.05 each), no `[validation]` section and no case.
    pub fn new(name: &str, aircraft: &str) -> Campaign {
        Campaign {
            name: name.into(),
            aircraft: aircraft.into(),
            seed: 1,
            noise: Vec::new(),
            validation: None,
            cases: Vec::new(),
        }
        .noise(&[("alpha_deg", 0.05), ("q_dps", 0.05), ("az_mps2", 0.05)])
    }

    /// The same over the bundled research airliner, named by its absolute path.
    pub fn bundled(name: &str) -> Campaign {
        Campaign::new(name, &repo().join(AIRCRAFT).display().to_string())
    }

    pub fn seed(mut self, seed: u64) -> Campaign {
        self.seed = seed;
        self
    }

    /// Replaces the `[sensors.noise]` entries (none: no such section).
    pub fn noise(mut self, noise: &[(&str, f64)]) -> Campaign {
        self.noise = noise.iter().map(|(k, v)| ((*k).into(), *v)).collect();
        self
    }

    /// `[validation]` with the tolerance file `path` (as written in the file).
    pub fn tolerances(mut self, path: &str) -> Campaign {
        self.validation = Some(format!("tolerances = \"{path}\""));
        self
    }

    /// `[validation]` with the bundled CCAR-60 tolerances, named by their absolute path.
    pub fn bundled_tolerances(self) -> Campaign {
        let path = repo().join(TOLERANCES).display().to_string();
        self.tolerances(&path)
    }

    /// `[validation]` with `enabled = false`.
    pub fn validation_disabled(mut self) -> Campaign {
        self.validation = Some("enabled = false".into());
        self
    }

    /// Adds a `[[case]]` recording `record_s` seconds of `excitation` (an inline table: see
    /// [`sweep`], [`doublet`], [`s3211`]).
    pub fn case(mut self, name: &str, record_s: f64, excitation: String) -> Campaign {
        self.cases.push((name.into(), record_s, excitation));
        self
    }

    pub fn text(&self) -> String {
        let mut s = format!(
            "name = \"{}\"\naircraft = \"{}\"\nsample_rate_hz = 50.0\n\n\
             [trim]\nairspeed_mps = 68.0\naltitude_m = 1000.0\n\n\
             [fcs]\nlaw = \"fbw\"\n\n\
             [sensors]\nseed = {}\n",
            self.name, self.aircraft, self.seed
        );
        if !self.noise.is_empty() {
            s.push_str("[sensors.noise]\n");
            for (k, v) in &self.noise {
                writeln!(s, "{k} = {v:?}").unwrap();
            }
        }
        if let Some(v) = &self.validation {
            write!(s, "\n[validation]\n{v}\n").unwrap();
        }
        for (name, record_s, excitation) in &self.cases {
            write!(
                s,
                "\n[[case]]\nname = \"{name}\"\nrecord_s = {record_s:?}\nexcitation = {excitation}\n"
            )
            .unwrap();
        }
        s
    }

    /// Writes `campaign.toml` in `dir` and returns its path.
    pub fn write_in(&self, dir: &Path) -> PathBuf {
        let p = dir.join("campaign.toml");
        std::fs::write(&p, self.text()).unwrap();
        p
    }
}

/// A frequency sweep from `start_rad_s` to `end_rad_s` over `duration_s`.
pub fn sweep(amplitude_deg: f64, start_rad_s: f64, end_rad_s: f64, duration_s: f64) -> String {
    format!(
        "{{ kind = \"sweep\", amplitude_deg = {amplitude_deg:?}, start_rad_s = {start_rad_s:?}, \
         end_rad_s = {end_rad_s:?}, duration_s = {duration_s:?} }}"
    )
}

/// A doublet of steps of `step_s`.
pub fn doublet(amplitude_deg: f64, step_s: f64) -> String {
    format!("{{ kind = \"doublet\", amplitude_deg = {amplitude_deg:?}, step_s = {step_s:?} }}")
}

/// A 3-2-1-1 of unit step `step_s`.
pub fn s3211(amplitude_deg: f64, step_s: f64) -> String {
    format!("{{ kind = \"3211\", amplitude_deg = {amplitude_deg:?}, step_s = {step_s:?} }}")
}

// ------------------------------------------------------------------ identification + CSV

/// An identification file over `rec.csv` (the columns of [`good_csv`]): the M equation on
/// alpha, q, elevator and a bias, with qdot measured (its line is [`QDOT_SIGNAL`]).
pub const IDENT: &str = r#"[data]
files = ["rec.csv"]
time = "t_s"
[data.signals]
alpha = { column = "alpha_deg", unit = "deg" }
q = { column = "q_dps", unit = "deg/s" }
elevator = { column = "de_deg", unit = "deg" }
qdot = { column = "qdot_dps2", unit = "deg/s^2" }
[[equation]]
name = "M"
output = "qdot"
regressors = ["alpha", "q", "elevator", "bias"]
"#;

/// The line of [`IDENT`] that reads qdot from its column.
pub const QDOT_SIGNAL: &str = "qdot = { column = \"qdot_dps2\", unit = \"deg/s^2\" }\n";

/// [`IDENT`] with qdot differentiated from q instead of read from a column.
pub fn ident_differentiated() -> String {
    assert!(IDENT.contains(QDOT_SIGNAL));
    IDENT.replace(QDOT_SIGNAL, "")
}

/// The header of [`good_csv`].
pub const CSV_HEADER: &str = "t_s,alpha_deg,q_dps,de_deg,qdot_dps2\n";

/// A noise-free record of `n` rows at 25 Hz of a known M equation
/// (qdot = -4 alpha - 1.5 q - 6 de + 0.3).
pub fn good_csv(n: usize) -> String {
    let mut s = String::from(CSV_HEADER);
    for i in 0..n {
        let t = i as f64 * 0.04;
        let a = 2.0 + (1.1 * t).sin();
        let q = (2.3 * t).cos();
        let de = -1.0 + 0.5 * (0.7 * t).sin();
        let qd = -4.0 * a - 1.5 * q - 6.0 * de + 0.3;
        writeln!(s, "{t},{a},{q},{de},{qd}").unwrap();
    }
    s
}

// ------------------------------------------------------------------ running and looking

/// Asserts that `o` exited successfully, showing its stderr otherwise.
#[track_caller]
/// Runs the binary with `args` in `dir`, without backtraces.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    std::process::Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap()
}

/// Exit `code`, nothing on stdout, exactly one line on stderr said once, no panic; returns
/// that line.
#[track_caller]
pub fn error_line(o: &Output, code: i32) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "status {:?}: {err}", o.status);
    assert!(
        o.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    assert!(
        err.matches("aeroid: error").count() <= 1,
        "said twice: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    err
}

pub fn assert_success(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every directory and file below `dir`, depth first (none when `dir` does not exist).
pub fn walk(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for e in rd {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        }
        out.push(p);
    }
    out
}

/// The files below `dir`: their paths relative to `dir`, and their bytes, sorted by path.
pub fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = walk(dir)
        .into_iter()
        .filter(|p| p.is_file())
        .map(|p| {
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            (rel, std::fs::read(&p).unwrap())
        })
        .collect();
    out.sort();
    out
}

/// What `aeroid identify PATH [--json] [--method M]` prints, through the libraries (the
/// same calls as `crates/cli/src/commands/identify.rs`).
pub fn identify(
    path: &Path,
    json: bool,
    method: Option<campaign::Method>,
) -> Result<String, campaign::CampaignError> {
    let loaded = campaign::ident::load(path)?;
    let method = method.unwrap_or(loaded.method);
    let est = loaded.estimate(Some(method))?;
    if json {
        report::identify::json_report(method, &est)
            .map_err(|e| campaign::CampaignError::Failed(e.to_string()))
    } else {
        Ok(report::identify::text_report(&loaded, method, &est))
    }
}
