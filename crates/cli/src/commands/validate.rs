//! `aeroid validate CAMPAIGN --case NAME` (one case against the research airplane) and
//! `aeroid validate IDENT.toml --against FLIGHT.csv` (an identified model against a measured
//! flight).

use super::{create_dir, write_files};
use std::path::Path;

/// Identifies and validates one case ([`campaign::validate::validate_campaign_case`]);
/// with `plots` writes the overlays (`validation.svg`) into that directory.
pub fn case(path: &Path, case: &str, json: bool, plots: Option<&Path>) -> anyhow::Result<String> {
    let plan = campaign::load_campaign(path)?;
    let v = campaign::validate::validate_campaign_case(&plan, case)?;
    if let Some(dir) = plots {
        create_dir(dir)?;
        let fig =
            report::run::validation_figure(Path::new("validation.svg"), &v.case, &v.validation)?;
        write_files(dir, fig.as_slice())?;
    }
    Ok(report::validate::case(&v, json)?)
}

/// Identifies from `ident` and validates the model against the record `flight`
/// ([`campaign::validate::validate_against_record`]) with the tolerance set `tolerances`
/// (default CCAR-60); with `plots` writes the overlays into that directory.
pub fn against(
    ident: &Path,
    flight: &Path,
    json: bool,
    plots: Option<&Path>,
    tolerances: Option<&Path>,
) -> anyhow::Result<String> {
    let loaded = campaign::ident::load(ident)?;
    let v = campaign::validate::validate_against_record(&loaded, flight, tolerances)?;
    if let Some(dir) = plots {
        create_dir(dir)?;
        let title = flight.file_name().map_or_else(
            || flight.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        let fig = report::run::validation_figure_of(
            Path::new("validation.svg"),
            &title,
            &v,
            "measured (flight record)",
        )?;
        write_files(dir, fig.as_slice())?;
    }
    Ok(report::validate::against_record(ident, flight, &v, json)?)
}
