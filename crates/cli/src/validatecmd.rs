//! `aeroid validate CAMPAIGN --case NAME`: identify one case, then run the CCAR-60 objective
//! tests of the identified model against the research airplane (law cut off).

use crate::campaign::load_campaign;
use crate::error::input_error;
use crate::pipeline::{reference, run_case};
use std::path::Path;

/// Runs the validation of one case; returns the text to print.
pub fn run_validate_case(
    path: &Path,
    case: &str,
    json: bool,
    plots: Option<&Path>,
) -> anyhow::Result<String> {
    let plan = load_campaign(path)?;
    if plan.validation.is_none() {
        return Err(input_error(format!(
            "{}: [validation] is disabled in this campaign",
            path.display()
        )));
    }
    let c = plan.case(case)?.clone();
    let r = reference(&plan)?;
    let o = run_case(&plan, &r, &c, plan.noise.seed, &plan.method, true)?;
    if let Some(e) = &o.error {
        anyhow::bail!("case `{}`: {e}", c.name);
    }
    let v = o
        .validation
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("case `{}`: no validation result", c.name))?;
    if let Some(dir) = plots {
        std::fs::create_dir_all(dir)
            .map_err(|e| input_error(format!("{}: cannot create: {e}", dir.display())))?;
        crate::report::write_validation_plot(&dir.join("validation.svg"), &c.name, v)?;
    }
    if json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            case: &'a str,
            seed: u64,
            validation: &'a ccar60_validate::Validation,
        }
        return Ok(serde_json::to_string_pretty(&Out {
            case: &c.name,
            seed: o.seed,
            validation: v,
        })? + "\n");
    }
    Ok(format!(
        "case {} (seed {}), tolerances {}\n{}",
        c.name,
        o.seed,
        v.tolerances,
        v.render_text()
    ))
}

/// `aeroid design CAMPAIGN [--json] [--plots DIR]`: the excitation design of Section 4.
pub fn run_design(path: &Path, json: bool, plots: Option<&Path>) -> anyhow::Result<String> {
    let plan = load_campaign(path)?;
    let r = reference(&plan)?;
    let opts = spectral::DesignOptions {
        dt_s: plan.dt_s(),
        ..spectral::DesignOptions::default()
    };
    let d = spectral::design(&r.trim, &plan.law, &opts)?;
    let mut s = crate::designcmd::render(&d, json);
    if let Some(dir) = plots {
        std::fs::create_dir_all(dir)
            .map_err(|e| input_error(format!("{}: cannot create: {e}", dir.display())))?;
        let files = crate::designcmd::write_plots(&d, dir)?;
        if !json {
            for f in files {
                s.push_str(&format!("wrote {}\n", f.display()));
            }
        }
    }
    Ok(s)
}

/// `aeroid validate IDENT.toml --against FLIGHT.csv`: identify from the identification file,
/// then drive the identified model with the recorded deflection of FLIGHT.csv (read with the
/// identification file's column map) from its recorded initial state.
pub fn run_validate_against(
    ident: &Path,
    flight: &Path,
    json: bool,
    plots: Option<&Path>,
    tolerances: Option<&Path>,
) -> anyhow::Result<String> {
    let loaded = crate::identfile::load(ident)?;
    let est = crate::identfile::run_loaded(&loaded)?;
    let rec_m = load_record_like(ident, flight)?;
    let rec = record_of(&rec_m)?;
    let v0 = loaded.spec.airspeed_ref_mps.unwrap_or(est.airspeed_ref_mps);
    let first = |s: ident_ls::Signal, d: f64| {
        rec_m
            .signal(s)
            .and_then(|x| x.first().copied())
            .unwrap_or(d)
    };
    let alpha0 = first(ident_ls::Signal::Alpha, 0.0);
    let theta0 = first(ident_ls::Signal::Theta, alpha0);
    let rc = ident_ls::ReferenceCondition {
        airspeed_mps: v0,
        flight_path_rad: theta0 - alpha0,
        alpha_rad: alpha0,
        az_mps2: first(ident_ls::Signal::Az, -aero_model::G0_MPS2),
        axk_mps2: first(ident_ls::Signal::Axk, 0.0),
        mean_chord_m: loaded.spec.aircraft.map(|a| a.mean_chord_m),
        qbar_pa: None,
        mass: loaded.spec.aircraft,
    };
    let model = est.to_linear_model(&rc)?;
    let tol = match tolerances {
        Some(p) => crate::campaign::load_tolerances(p)?,
        None => ccar60_validate::ToleranceSet::ccar60(),
    };
    let v = ccar60_validate::validate_against_record(&model, &rec, &tol)?;
    if let Some(dir) = plots {
        std::fs::create_dir_all(dir)
            .map_err(|e| input_error(format!("{}: cannot create: {e}", dir.display())))?;
        crate::report::write_validation_plot(
            &dir.join("validation.svg"),
            &flight.display().to_string(),
            &v,
        )?;
    }
    if json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            validation: &'a ccar60_validate::Validation,
        }
        return Ok(serde_json::to_string_pretty(&Out { validation: &v })? + "\n");
    }
    let mut s = format!(
        "{} against {}, tolerances {}\n{}",
        ident.display(),
        flight.display(),
        v.tolerances,
        v.render_text()
    );
    for c in &v.channels {
        s.push_str(&format!(
            "  {:<22} max exceedance {:.4} {}  out of band {:.1} %  Theil U {:.3}\n",
            c.channel,
            c.max_exceedance,
            c.unit,
            100.0 * c.fraction_out_of_band,
            c.theil_u
        ));
    }
    Ok(s)
}

fn record_of(m: &ident_ls::Manoeuvre) -> anyhow::Result<aero_model::FlightRecord> {
    use ident_ls::Signal as S;
    let n = m.len();
    let get = |s: S| m.signal(s).map(|v| v.to_vec());
    let need = |s: S, what: &str| {
        get(s).ok_or_else(|| {
            input_error(format!(
                "{}: the record needs a `{what}` signal for validation",
                m.name
            ))
        })
    };
    let alpha = need(S::Alpha, "alpha")?;
    let q = need(S::Q, "q")?;
    let de = need(S::Elevator, "elevator")?;
    let zeros = vec![0.0; n];
    let theta = get(S::Theta).unwrap_or_else(|| zeros.clone());
    let az = get(S::Az).unwrap_or_else(|| zeros.clone());
    Ok(aero_model::FlightRecord {
        t_s: m.t_s.clone(),
        airspeed_mps: get(S::Airspeed).unwrap_or_else(|| zeros.clone()),
        nz_g: az.iter().map(|a| -a / aero_model::G0_MPS2).collect(),
        alpha_rad: alpha,
        q_rad_s: q,
        theta_rad: theta,
        altitude_m: get(S::Altitude).unwrap_or_else(|| zeros.clone()),
        ax_mps2: get(S::Ax).unwrap_or_else(|| zeros.clone()),
        az_mps2: az,
        axk_mps2: get(S::Axk).unwrap_or_else(|| zeros.clone()),
        de_loaded_rad: de.clone(),
        de_rad: de,
        qdot_rad_s2: get(S::Qdot).unwrap_or_else(|| zeros.clone()),
        alphadot_rad_s: get(S::Alphadot).unwrap_or_else(|| zeros.clone()),
    })
}

/// Reads `flight` with the time column and signal map of the identification file `ident`.
fn load_record_like(ident: &Path, flight: &Path) -> anyhow::Result<ident_ls::Manoeuvre> {
    #[derive(serde::Deserialize)]
    struct Sig {
        column: String,
        unit: String,
    }
    #[derive(serde::Deserialize)]
    struct Data {
        time: String,
        signals: std::collections::BTreeMap<String, Sig>,
    }
    #[derive(serde::Deserialize)]
    struct File {
        data: Data,
    }
    let text = crate::fsio::read_text(ident)?;
    let f: File = crate::tomlutil::parse(ident, &text)?;
    let mut cols = Vec::new();
    for (name, s) in &f.data.signals {
        let signal = ident_ls::Signal::parse(name)
            .map_err(|e| input_error(format!("{}: [data.signals] {name}: {e}", ident.display())))?;
        let unit = ident_ls::Unit::parse(&s.unit)
            .map_err(|e| input_error(format!("{}: [data.signals] {name}: {e}", ident.display())))?;
        cols.push(ident_ls::ColumnSpec {
            signal,
            column: s.column.clone(),
            unit,
        });
    }
    ident_ls::read_csv(flight, &f.data.time, &cols)
        .map_err(|e| input_error(format!("{}: {e}", flight.display())))
}
