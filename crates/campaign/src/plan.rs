//! Campaign files: TOML -> a validated [`Plan`] (checked once, then trusted).

use crate::aircraft::{check_name, load_aircraft};
use crate::error::{input, Result};
use crate::tomlutil::read_text;
use crate::tomlutil::{fmt_value, key_error, key_error_nth, parse};
use aero_model::{Aircraft, Channel, NoiseModel, TrimCondition};
use excitation::{Excitation, Schedule};
use fcs_law::{ControlLaw, FbwGains, SimpleGains};
use ident_ls::{
    Differentiation, EquationSpec, EstimationSpec, MassGeometry, OutputKind, Regressor,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    name: String,
    aircraft: String,
    #[serde(default = "default_rate")]
    sample_rate_hz: f64,
    trim: TrimFile,
    fcs: FcsFile,
    #[serde(default)]
    sensors: Option<SensorsFile>,
    #[serde(default)]
    identification: Option<IdentificationFile>,
    #[serde(default)]
    validation: Option<ValidationFile>,
    #[serde(default)]
    case: Vec<CaseFile>,
}

fn default_rate() -> f64 {
    100.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrimFile {
    airspeed_mps: f64,
    altitude_m: f64,
    #[serde(default)]
    flight_path_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FcsFile {
    law: String,
    k_fn: Option<f64>,
    k_nz1: Option<f64>,
    k_q1: Option<f64>,
    k_q: Option<f64>,
    k_alpha: Option<f64>,
    k_nz: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsFile {
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    noise: BTreeMap<String, f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IdentificationFile {
    #[serde(default)]
    method: Option<String>,
    airspeed_ref_mps: Option<f64>,
    #[serde(default)]
    equation: Vec<crate::modelfile::EquationFile>,
    derived: Option<BTreeMap<String, String>>,
    #[serde(default)]
    state: Vec<crate::modelfile::StateFile>,
    #[serde(default)]
    observation: Vec<crate::modelfile::ObservationFile>,
    output_error: Option<crate::modelfile::OutputErrorFile>,
    iv: Option<crate::modelfile::IvFile>,
    ftr: Option<crate::modelfile::FtrFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ValidationFile {
    #[serde(default)]
    tolerances: Option<String>,
    #[serde(default)]
    enabled: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    #[serde(default)]
    id: Option<String>,
    name: String,
    record_s: f64,
    excitation: ExcitationFile,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct ExcitationFile {
    kind: String,
    amplitude_deg: f64,
    #[serde(default)]
    start_s: f64,
    start_rad_s: Option<f64>,
    end_rad_s: Option<f64>,
    omega_rad_s: Option<f64>,
    duration_s: Option<f64>,
    step_s: Option<f64>,
    width_s: Option<f64>,
    schedule: Option<String>,
    band_rad_s: Option<[f64; 2]>,
    spectrum: Option<String>,
}

/// The amplitude spectra a campaign's multisine may ask for (`spectrum = "..."`).
const MULTISINE_SPECTRA: [&str; 1] = ["flat"];

/// The most harmonics of `1 / duration_s` a campaign's multisine may hold (the phase
/// optimisation costs about harmonics^2 x 3200 cosines: well under a second at this bound).
pub const MAX_MULTISINE_HARMONICS: usize = 200;

/// One case of a campaign, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct CasePlan {
    /// The case's short id (`row01`, ... by default, or the file's `id`): `--case`, the
    /// case's directory under `run --out`, the reports' key.
    pub id: String,
    /// Case name (the title in reports and plots).
    pub name: String,
    /// Record length, s.
    pub record_s: f64,
    /// Number of samples of the record.
    pub samples: usize,
    /// The loaded excitation (amplitude in radians).
    pub excitation: Excitation,
}

/// Validation settings of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationPlan {
    /// The tolerance set.
    pub tolerances: ccar60_validate::ToleranceSet,
    /// Where it was read from.
    pub tolerances_path: Option<PathBuf>,
}

/// A validated campaign: everything checked, nothing left to fail on input.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Campaign name.
    pub name: String,
    /// The campaign file.
    pub path: PathBuf,
    /// The aircraft file.
    pub aircraft_path: PathBuf,
    /// The aircraft.
    pub aircraft: Aircraft,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Trim condition.
    pub trim: TrimCondition,
    /// Control law.
    pub law: ControlLaw,
    /// Sensor noise (SI) and the base seed.
    pub noise: NoiseModel,
    /// Sensor noise as written (CSV column -> std in the column's unit), for reports.
    pub noise_columns: BTreeMap<String, f64>,
    /// Identification method (`ls` by default).
    pub method: crate::method::Method,
    /// What to identify.
    pub identification: EstimationSpec,
    /// Validation settings (None: no validation).
    pub validation: Option<ValidationPlan>,
    /// The cases.
    pub cases: Vec<CasePlan>,
}

/// The name of a sensor channel in [`Plan::with_noise_only`].
pub fn channel_name(c: aero_model::Channel) -> &'static str {
    use aero_model::Channel as C;
    match c {
        C::Airspeed => "airspeed",
        C::Alpha => "alpha",
        C::Q => "q",
        C::Theta => "theta",
        C::Altitude => "altitude",
        C::Ax => "ax",
        C::Az => "az",
        C::Axk => "axk",
        C::Nz => "nz",
        C::Elevator => "elevator",
        C::ElevatorLoaded => "elevator-loaded",
    }
}

impl Plan {
    /// The same campaign with the sensor noise of channel `name` (`airspeed`, `alpha`, `q`, ...) only,
    /// every other channel noise-free: which sensor's noise makes which error.
    ///
    /// # Errors
    /// An unknown channel name (an input error listing the names).
    pub fn with_noise_only(mut self, name: &str) -> crate::Result<Plan> {
        let keep = aero_model::Channel::ALL
            .into_iter()
            .find(|c| channel_name(*c) == name)
            .ok_or_else(|| {
                crate::CampaignError::Input(format!(
                    "noise channel `{name}`: expected one of {}",
                    aero_model::Channel::ALL.map(channel_name).join(", ")
                ))
            })?;
        for c in aero_model::Channel::ALL {
            if c != keep {
                self.noise.std[c as usize] = 0.0;
            }
        }
        Ok(self)
    }

    /// Sample interval, s.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }
    /// Finds a case by id (or, as before ids, by its full name); on a miss, an input error
    /// listing the ids with a did-you-mean.
    pub fn case(&self, key: &str) -> Result<&CasePlan> {
        self.cases
            .iter()
            .find(|c| c.id == key)
            .or_else(|| self.cases.iter().find(|c| c.name == key))
            .ok_or_else(|| {
                let ids: Vec<&str> = self.cases.iter().map(|c| c.id.as_str()).collect();
                input(format!(
                    "{}: no case `{key}` (case ids: {}){}",
                    self.path.display(),
                    ids.join(", "),
                    crate::tomlutil::hint(key, ids.iter().copied())
                ))
            })
    }
}

/// The longest case id (`id = "..."` of a `[[case]]`).
pub const MAX_CASE_ID_CHARS: usize = 32;

/// The default id of the case at `index` (0-based) of `count` cases: `row01`, `row02`, ...,
/// zero-padded to the digits of `count` (at least two: `row001` from 100 cases on).
pub fn default_case_id(index: usize, count: usize) -> String {
    let width = count.to_string().len().max(2);
    format!("row{:0width$}", index + 1)
}

/// Checks a case id written in a campaign file: non-empty, at most [`MAX_CASE_ID_CHARS`]
/// characters of ASCII letters, digits, `_` and `-` (it names a directory under `run --out`).
pub fn check_case_id(id: &str) -> std::result::Result<(), String> {
    if id.is_empty() {
        return Err("the id is empty".into());
    }
    let n = id.chars().count();
    if n > MAX_CASE_ID_CHARS {
        return Err(format!(
            "the id is {n} characters long (at most {MAX_CASE_ID_CHARS})"
        ));
    }
    if let Some(c) = id
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        return Err(format!(
            "id `{}` has the character {c:?}: only ASCII letters, digits, `_` and `-`",
            id.escape_debug()
        ));
    }
    Ok(())
}

/// The CSV column names of the flight record, the channel, the unit factor (SI per column
/// unit) and the largest sensor-noise standard deviation a campaign may give it, in the
/// column's unit. The bounds are beyond any flight-test sensor (a vane with 10 deg of noise,
/// an air-data system with 50 m/s) and of the order of the channel's whole range: a larger
/// value is a typo or a unit mistake (1e10 deg), and it would drown every record.
pub const NOISE_COLUMNS: [(&str, Channel, f64, f64); 11] = [
    ("airspeed_mps", Channel::Airspeed, 1.0, 50.0),
    (
        "alpha_deg",
        Channel::Alpha,
        std::f64::consts::PI / 180.0,
        10.0,
    ),
    ("q_dps", Channel::Q, std::f64::consts::PI / 180.0, 50.0),
    (
        "theta_deg",
        Channel::Theta,
        std::f64::consts::PI / 180.0,
        10.0,
    ),
    ("altitude_m", Channel::Altitude, 1.0, 1000.0),
    ("ax_mps2", Channel::Ax, 1.0, 50.0),
    ("az_mps2", Channel::Az, 1.0, 50.0),
    ("axk_mps2", Channel::Axk, 1.0, 50.0),
    ("nz_g", Channel::Nz, 1.0, 5.0),
    (
        "de_deg",
        Channel::Elevator,
        std::f64::consts::PI / 180.0,
        10.0,
    ),
    (
        "de_loaded_deg",
        Channel::ElevatorLoaded,
        std::f64::consts::PI / 180.0,
        10.0,
    ),
];

/// The default identification of the paper's model (X, Z and M equations of eq. 3-5).
pub fn default_equations() -> Vec<EquationSpec> {
    use Regressor::*;
    vec![
        EquationSpec {
            name: "X".into(),
            output: OutputKind::Axk,
            regressors: vec![Airspeed, Alpha, Elevator, Bias],
        },
        EquationSpec {
            name: "Z".into(),
            output: OutputKind::AzOverV0,
            regressors: vec![Airspeed, Alpha, Q, Elevator, Bias],
        },
        EquationSpec {
            name: "M".into(),
            output: OutputKind::Qdot,
            regressors: vec![Airspeed, Alpha, Q, Elevator, Bias],
        },
    ]
}

fn excitation_from(path: &Path, text: &str, ci: usize, c: &CaseFile) -> Result<Excitation> {
    let e = &c.excitation;
    let err = |key: &str, msg: String| {
        key_error_nth(
            path,
            text,
            "case",
            ci,
            key,
            format!("case `{}`: {msg}", c.name),
        )
    };
    let need = |v: Option<f64>, key: &str| {
        v.ok_or_else(|| err(key, format!("excitation kind `{}` needs `{key}`", e.kind)))
    };
    let a = e.amplitude_deg.to_radians();
    let unused = |keys: &[(&str, bool)]| -> Result<()> {
        for (k, present) in keys {
            if *present {
                return Err(err(
                    k,
                    format!("`{k}` does not apply to excitation kind `{}`", e.kind),
                ));
            }
        }
        Ok(())
    };
    // Every key that does not apply to the kind is an error naming it (it was ignored).
    let applies: &[&str] = match e.kind.as_str() {
        "sweep" => &["start_rad_s", "end_rad_s", "duration_s", "schedule"],
        "sine" => &["omega_rad_s", "duration_s"],
        "3211" | "doublet" => &["step_s"],
        "pulse" => &["width_s"],
        "multisine" => &["band_rad_s", "duration_s", "spectrum"],
        _ => &[],
    };
    let given = [
        ("start_rad_s", e.start_rad_s.is_some()),
        ("end_rad_s", e.end_rad_s.is_some()),
        ("omega_rad_s", e.omega_rad_s.is_some()),
        ("duration_s", e.duration_s.is_some()),
        ("step_s", e.step_s.is_some()),
        ("width_s", e.width_s.is_some()),
        ("schedule", e.schedule.is_some()),
        ("band_rad_s", e.band_rad_s.is_some()),
        ("spectrum", e.spectrum.is_some()),
    ];
    if !applies.is_empty() {
        let not_applying: Vec<(&str, bool)> = given
            .iter()
            .filter(|(k, _)| !applies.contains(k))
            .copied()
            .collect();
        unused(&not_applying)?;
    }
    let ex = match e.kind.as_str() {
        "sweep" => {
            let schedule = match e.schedule.as_deref() {
                None => Schedule::Linear,
                Some(s) => s
                    .parse::<Schedule>()
                    .map_err(|x| err("schedule", x.to_string()))?,
            };
            Excitation::Sweep {
                amplitude: a,
                start_s: e.start_s,
                start_rad_s: need(e.start_rad_s, "start_rad_s")?,
                end_rad_s: need(e.end_rad_s, "end_rad_s")?,
                duration_s: need(e.duration_s, "duration_s")?,
                schedule,
            }
        }
        "sine" => Excitation::Sine {
            amplitude: a,
            start_s: e.start_s,
            omega_rad_s: need(e.omega_rad_s, "omega_rad_s")?,
            duration_s: need(e.duration_s, "duration_s")?,
        },
        "3211" => Excitation::ThreeTwoOneOne {
            amplitude: a,
            start_s: e.start_s,
            step_s: need(e.step_s, "step_s")?,
        },
        "doublet" => Excitation::Doublet {
            amplitude: a,
            start_s: e.start_s,
            step_s: need(e.step_s, "step_s")?,
        },
        "pulse" => Excitation::Pulse {
            amplitude: a,
            start_s: e.start_s,
            width_s: need(e.width_s, "width_s")?,
        },
        "multisine" => {
            if let Some(sp) = e.spectrum.as_deref() {
                if !MULTISINE_SPECTRA.contains(&sp) {
                    return Err(err(
                        "spectrum",
                        format!(
                            "unknown multisine spectrum `{sp}` (flat){}",
                            crate::tomlutil::hint(sp, MULTISINE_SPECTRA)
                        ),
                    ));
                }
            }
            let [low, high] = e.band_rad_s.ok_or_else(|| {
                err(
                    "band_rad_s",
                    "excitation kind `multisine` needs `band_rad_s = [low, high]`".into(),
                )
            })?;
            if !(low.is_finite() && high.is_finite() && low > 0.0 && high > low) {
                return Err(err(
                    "band_rad_s",
                    format!(
                        "band [{}, {}] rad/s must be positive and increasing",
                        fmt_value(low),
                        fmt_value(high)
                    ),
                ));
            }
            let duration_s = need(e.duration_s, "duration_s")?;
            if duration_s.is_finite() && duration_s > 0.0 {
                let w0 = std::f64::consts::TAU / duration_s;
                let harmonics = (high / w0).floor() - (low / w0).ceil().max(1.0) + 1.0;
                if harmonics < 1.0 {
                    return Err(err(
                        "band_rad_s",
                        format!(
                            "band [{}, {}] rad/s holds no harmonic of 1/{} s: widen it or lengthen `duration_s`",
                            fmt_value(low),
                            fmt_value(high),
                            fmt_value(duration_s)
                        ),
                    ));
                }
                if harmonics > MAX_MULTISINE_HARMONICS as f64 {
                    return Err(err(
                        "band_rad_s",
                        format!(
                            "band [{}, {}] rad/s over {} s holds {harmonics} harmonics, at most {MAX_MULTISINE_HARMONICS}: narrow it or shorten `duration_s`",
                            fmt_value(low),
                            fmt_value(high),
                            fmt_value(duration_s)
                        ),
                    ));
                }
            }
            Excitation::Multisine {
                amplitude: a,
                start_s: e.start_s,
                low_rad_s: low,
                high_rad_s: high,
                duration_s,
            }
        }
        other => {
            return Err(err(
                "kind",
                format!(
                    "unknown excitation kind `{other}` (sweep, multisine, 3211, doublet, pulse, sine){}",
                    crate::tomlutil::hint(
                        other,
                        ["sweep", "multisine", "3211", "doublet", "pulse", "sine"]
                    )
                ),
            ));
        }
    };
    if !e.amplitude_deg.is_finite() || e.amplitude_deg.abs() > 90.0 {
        return Err(err(
            "amplitude_deg",
            format!(
                "amplitude {} deg is not a physical elevator amplitude",
                fmt_value(e.amplitude_deg)
            ),
        ));
    }
    ex.validate().map_err(|x| err(x.field(), x.to_string()))?;
    Ok(ex)
}

fn law_from(path: &Path, text: &str, f: &FcsFile) -> Result<ControlLaw> {
    let law = match f.law.as_str() {
        "fbw" => {
            let d = FbwGains::default();
            ControlLaw::Fbw(FbwGains {
                k_fn: f.k_fn.unwrap_or(d.k_fn),
                k_nz1: f.k_nz1.unwrap_or(d.k_nz1),
                k_q1: f.k_q1.unwrap_or(d.k_q1),
                k_q: f.k_q.unwrap_or(d.k_q),
                k_alpha: f.k_alpha.unwrap_or(d.k_alpha),
                k_nz: f.k_nz.unwrap_or(d.k_nz),
            })
        }
        "simple" => {
            for (k, v) in [
                ("k_fn", f.k_fn),
                ("k_nz1", f.k_nz1),
                ("k_q1", f.k_q1),
                ("k_nz", f.k_nz),
            ] {
                if v.is_some() {
                    return Err(key_error(
                        path,
                        text,
                        "fcs",
                        k,
                        "this gain belongs to the fbw law, not the simple law",
                    ));
                }
            }
            let d = SimpleGains::default();
            ControlLaw::Simple(SimpleGains {
                k_alpha: f.k_alpha.unwrap_or(d.k_alpha),
                k_q: f.k_q.unwrap_or(d.k_q),
            })
        }
        "open-loop" => {
            let any = [f.k_fn, f.k_nz1, f.k_q1, f.k_q, f.k_alpha, f.k_nz]
                .iter()
                .any(Option::is_some);
            if any {
                return Err(key_error(
                    path,
                    text,
                    "fcs",
                    "law",
                    "open loop takes no gains",
                ));
            }
            ControlLaw::OpenLoop
        }
        other => {
            return Err(key_error(
                path,
                text,
                "fcs",
                "law",
                format!("unknown law `{other}` (fbw, simple, open-loop)"),
            ))
        }
    };
    law.validate().map_err(|e| {
        let key = match &e {
            fcs_law::FcsError::InvalidGain { key, .. } => *key,
            _ => "law",
        };
        key_error(path, text, "fcs", key, e)
    })?;
    Ok(law)
}

fn resolve(base: &Path, rel: &str) -> PathBuf {
    let p = Path::new(rel);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// The file that `section.key` of the file at `path` names (relative to it), which must exist.
fn existing_file(path: &Path, text: &str, section: &str, key: &str, rel: &str) -> Result<PathBuf> {
    let p = resolve(path, rel);
    if !p.is_file() {
        return Err(key_error(
            path,
            text,
            section,
            key,
            format!("no such file: {}", p.display()),
        ));
    }
    Ok(p)
}

/// Reads a tolerance set file.
pub fn load_tolerances(path: &Path) -> Result<ccar60_validate::ToleranceSet> {
    let text = read_text(path)?;
    let t: ccar60_validate::ToleranceSet = parse(path, &text)?;
    t.validate()
        .map_err(|e| input(format!("{}: {e}", path.display())))?;
    let w = t.short_period.window_s;
    if w < MIN_SHORT_PERIOD_WINDOW_S {
        return Err(key_error(
            path,
            &text,
            "short_period",
            "window_s",
            format!(
                "the short-period window {} s is too short to hold the response: at least \
                 {MIN_SHORT_PERIOD_WINDOW_S} s",
                fmt_value(w)
            ),
        ));
    }
    Ok(t)
}

/// The memory one case's record may take while it is flown, identified and validated
/// (1 GB): a campaign whose record would need more is an input error naming `record_s`.
pub const MAX_CASE_MEMORY_BYTES: u64 = 1_000_000_000;

/// Bytes of memory per sample of a case's record, all copies included (the simulated
/// states, the noisy and loaded signals, regressors, differentiated signals and the
/// validation overlays): about 100 f64 per sample, measured (peak memory of `aeroid run
/// --out` on one case at 200 Hz grows by 790 bytes per sample between 200 s and 800 s).
pub const BYTES_PER_SAMPLE: u64 = 800;

/// The most samples a case's record may have: [`MAX_CASE_MEMORY_BYTES`] /
/// [`BYTES_PER_SAMPLE`] (1,250,000: 3600 s at 347 Hz, 125 s at 10 kHz).
pub const MAX_SAMPLES_PER_CASE: usize = (MAX_CASE_MEMORY_BYTES / BYTES_PER_SAMPLE) as usize;

/// The shortest short-period comparison window a tolerance set may give
/// (`short_period.window_s`, 1 s: a few short-period time constants' worth of samples at
/// any rate the campaigns use; 0.001 s held one sample, and failing checks passed with
/// error 0).
pub const MIN_SHORT_PERIOD_WINDOW_S: f64 = 1.0;

/// Reads a campaign file (and the aircraft and tolerance files it names) into a [`Plan`].
pub fn load_campaign(path: &Path) -> Result<Plan> {
    let text = read_text(path)?;
    let f: CampaignFile =
        crate::tomlutil::parse_kind(path, &text, crate::tomlutil::FileKind::Campaign)?;
    check_name(&f.name).map_err(|m| key_error(path, &text, "", "name", m))?;
    let num = |section: &str, key: &str, v: f64, ok: bool, why: &str| -> Result<()> {
        if v.is_finite() && ok {
            Ok(())
        } else {
            Err(key_error(
                path,
                &text,
                section,
                key,
                format!("{} {why}", fmt_value(v)),
            ))
        }
    };
    num(
        "",
        "sample_rate_hz",
        f.sample_rate_hz,
        f.sample_rate_hz > 0.0 && f.sample_rate_hz <= 10_000.0,
        "must lie in (0, 10000] Hz",
    )?;
    num(
        "trim",
        "airspeed_mps",
        f.trim.airspeed_mps,
        f.trim.airspeed_mps > 1.0 && f.trim.airspeed_mps < 400.0,
        "must lie within 1..400 m/s",
    )?;
    num(
        "trim",
        "altitude_m",
        f.trim.altitude_m,
        (-500.0..=20_000.0).contains(&f.trim.altitude_m),
        "must lie within -500..20000 m",
    )?;
    num(
        "trim",
        "flight_path_deg",
        f.trim.flight_path_deg,
        f.trim.flight_path_deg.abs() <= 20.0,
        "must lie within +-20 deg",
    )?;
    let aircraft_path = existing_file(path, &text, "", "aircraft", &f.aircraft)?;
    let aircraft = load_aircraft(&aircraft_path)?;
    let law = law_from(path, &text, &f.fcs)?;

    let mut noise = NoiseModel::none();
    let mut noise_columns = BTreeMap::new();
    if let Some(s) = &f.sensors {
        noise.seed = s.seed;
        for (col, &std) in &s.noise {
            let Some((_, ch, k, max)) = NOISE_COLUMNS.iter().find(|(c, ..)| c == col) else {
                let names: Vec<&str> = NOISE_COLUMNS.iter().map(|c| c.0).collect();
                return Err(key_error(
                    path,
                    &text,
                    "sensors.noise",
                    col,
                    format!("unknown column (columns: {})", names.join(", ")),
                ));
            };
            if !(std.is_finite() && (0.0..=*max).contains(&std)) {
                return Err(key_error(
                    path,
                    &text,
                    "sensors.noise",
                    col,
                    format!(
                        "standard deviation {} must lie in 0..{max} (in the column's unit; more is beyond any sensor)",
                        fmt_value(std)
                    ),
                ));
            }
            noise.std[*ch as usize] = std * k;
            noise_columns.insert(col.clone(), std);
        }
    }

    let mut identification = EstimationSpec {
        aircraft: Some(MassGeometry {
            mass_kg: aircraft.mass.mass_kg,
            iyy_kg_m2: aircraft.mass.iyy_kg_m2,
            wing_area_m2: aircraft.geometry.wing_area_m2,
            mean_chord_m: aircraft.geometry.mean_chord_m,
        }),
        differentiation: Differentiation::default(),
        ..Default::default()
    };
    let method = match &f.identification {
        Some(i) => {
            if let Some(v) = i.airspeed_ref_mps {
                num(
                    "identification",
                    "airspeed_ref_mps",
                    v,
                    (crate::ident::AIRSPEED_RANGE_MPS.0..=crate::ident::AIRSPEED_RANGE_MPS.1)
                        .contains(&v),
                    "m/s is not a plausible airspeed (expected 1..1000)",
                )?;
            }
            identification.airspeed_ref_mps = i.airspeed_ref_mps;
            crate::modelfile::read_model(
                path,
                &text,
                &crate::modelfile::ModelParts {
                    equations: &i.equation,
                    equation_section: "identification.equation",
                    prefix: "identification.",
                    derived: i.derived.as_ref(),
                    states: &i.state,
                    observations: &i.observation,
                    output_error: i.output_error.as_ref(),
                    iv: i.iv.as_ref(),
                    ftr: i.ftr.as_ref(),
                },
                None,
                &mut identification,
            )?;
            if i.equation.is_empty() {
                identification.equations = default_equations();
            }
            i.method.clone().unwrap_or_else(|| "ls".into())
        }
        None => {
            identification.equations = default_equations();
            "ls".to_string()
        }
    };
    let method = crate::method::Method::parse(&method)
        .map_err(|e| key_error(path, &text, "identification", "method", e))?;

    let validation = match &f.validation {
        Some(v) if v.enabled == Some(false) => None,
        Some(ValidationFile {
            tolerances: Some(t),
            ..
        }) => {
            let tp = existing_file(path, &text, "validation", "tolerances", t)?;
            Some(ValidationPlan {
                tolerances: load_tolerances(&tp)?,
                tolerances_path: Some(tp),
            })
        }
        _ => Some(ValidationPlan {
            tolerances: ccar60_validate::ToleranceSet::ccar60(),
            tolerances_path: None,
        }),
    };

    // The objective tests are simulated at the campaign's sample rate: a rate they cannot
    // use is this file's error (it was a bare `invalid test plan` at run time, exit 1).
    if validation.is_some() {
        let tp = ccar60_validate::TestPlan {
            dt_s: 1.0 / f.sample_rate_hz,
            ..ccar60_validate::TestPlan::default()
        };
        if let Err(e) = tp.validate() {
            return Err(key_error(
                path,
                &text,
                "",
                "sample_rate_hz",
                format!(
                    "{} Hz is too low for the validation tests ({e}); sample at 2 Hz or more, or set [validation] enabled = false",
                    fmt_value(f.sample_rate_hz)
                ),
            ));
        }
    }

    if f.case.is_empty() {
        return Err(input(format!(
            "{}: the campaign has no [[case]]",
            path.display()
        )));
    }
    let mut cases = Vec::with_capacity(f.case.len());
    let mut names = std::collections::BTreeSet::new();
    // id -> (index, name) of the case that has it.
    let mut ids: BTreeMap<String, (usize, String)> = BTreeMap::new();
    for (ci, c) in f.case.iter().enumerate() {
        // An error at `case.<key>` of this (the ci-th) case.
        let err = |key: &str, msg: String| key_error_nth(path, &text, "case", ci, key, msg);
        check_name(&c.name).map_err(|m| err("name", format!("case {}: {m}", ci + 1)))?;
        if !names.insert(c.name.clone()) {
            return Err(err("name", format!("case `{}` is given twice", c.name)));
        }
        let id = match &c.id {
            Some(id) => {
                check_case_id(id).map_err(|m| err("id", format!("case `{}`: {m}", c.name)))?;
                id.clone()
            }
            None => default_case_id(ci, f.case.len()),
        };
        if let Some((other, other_name)) = ids.get(&id) {
            let (key, how) = if c.id.is_some() {
                ("id", "")
            } else {
                (
                    "name",
                    "; it is this case's default id: give the case an `id`",
                )
            };
            return Err(err(
                key,
                format!(
                    "case `{}`: id `{id}` is already the id of case {} (`{other_name}`){how}",
                    c.name,
                    other + 1
                ),
            ));
        }
        ids.insert(id.clone(), (ci, c.name.clone()));
        if !(c.record_s.is_finite() && c.record_s > 0.0 && c.record_s <= 3600.0) {
            return Err(err(
                "record_s",
                format!(
                    "case `{}`: record length {} s must lie in (0, 3600]",
                    c.name,
                    fmt_value(c.record_s)
                ),
            ));
        }
        let excitation = excitation_from(path, &text, ci, c)?;
        excitation
            .check_sample_rate(f.sample_rate_hz)
            .map_err(|x| {
                // The sample rate is the campaign's; the frequency that breaks it is the case's.
                let key = match x.field() {
                    "sample_rate_hz" => "excitation",
                    k => k,
                };
                err(key, format!("case `{}`: {x}", c.name))
            })?;
        let samples = (c.record_s * f.sample_rate_hz).round() as usize;
        if samples > MAX_SAMPLES_PER_CASE {
            return Err(err(
                "record_s",
                format!(
                    "case `{}`: {} s at {} Hz is {samples} samples, about {} MB in memory; \
                     at most {MAX_SAMPLES_PER_CASE} samples per case (a {} MB budget at \
                     {BYTES_PER_SAMPLE} bytes per sample)",
                    c.name,
                    fmt_value(c.record_s),
                    fmt_value(f.sample_rate_hz),
                    samples as u64 * BYTES_PER_SAMPLE / 1_000_000,
                    MAX_CASE_MEMORY_BYTES / 1_000_000
                ),
            ));
        }
        if samples < 10 {
            return Err(err(
                "record_s",
                format!("case `{}`: {samples} samples are too few", c.name),
            ));
        }
        cases.push(CasePlan {
            id,
            name: c.name.clone(),
            record_s: c.record_s,
            samples,
            excitation,
        });
    }

    Ok(Plan {
        name: f.name,
        path: path.to_path_buf(),
        aircraft_path,
        aircraft,
        sample_rate_hz: f.sample_rate_hz,
        trim: TrimCondition {
            airspeed_mps: f.trim.airspeed_mps,
            altitude_m: f.trim.altitude_m,
            flight_path_rad: f.trim.flight_path_deg.to_radians(),
        },
        law,
        noise,
        noise_columns,
        method,
        identification,
        validation,
        cases,
    })
}
