//! `aeroid validate CAMPAIGN --case NAME` (one case against the research airplane) and
//! `aeroid validate IDENT.toml --against FLIGHT.csv` (an identified model against a measured
//! flight).

use super::{create_dir, write_files};
use crate::error::FailedVerdict;
use std::path::Path;

/// `report` as the command's result: an error carrying it when the validation failed and
/// `no_fail` is not set (exit status 1 after the report is printed).
fn verdict(report: String, passed: bool, what: &str, no_fail: bool) -> anyhow::Result<String> {
    if passed || no_fail {
        Ok(report)
    } else {
        Err(anyhow::Error::new(FailedVerdict {
            report,
            summary: format!("validation FAILED: {what} (exit status 1; --no-fail exits 0)"),
        }))
    }
}

/// The SVG figures among `files`, `(file name, document)`, for an HTML page.
fn inline_figures(files: &[report::OutputFile]) -> Vec<(String, String)> {
    files
        .iter()
        .map(|f| {
            (
                f.path.display().to_string(),
                String::from_utf8_lossy(&f.bytes).into_owned(),
            )
        })
        .collect()
}

/// Identifies and validates one case ([`campaign::validate::validate_campaign_case`]);
/// with `plots` writes one overlay sheet per test (`validation-phugoid.svg`,
/// `validation-short-period.svg`, [`report::run::validation_figures`]) and the page of both (`report.html`,
/// [`report::html::validate_page`]) into that directory. A failed
/// validation is a [`FailedVerdict`] unless `no_fail`.
pub fn case(
    path: &Path,
    case: &str,
    json: bool,
    plots: Option<&Path>,
    no_fail: bool,
) -> anyhow::Result<String> {
    let plan = campaign::load_campaign(path)?;
    let v = campaign::validate::validate_campaign_case(&plan, case)?;
    if let Some(dir) = plots {
        create_dir(dir)?;
        let figs = report::run::validation_figures(
            Path::new(""),
            &v.case,
            &v.validation,
            "reference (research airplane)",
        )?;
        let page = report::html::validate_page(
            &format!("case {}", v.id),
            &report::validate::case_markdown(&v),
            &inline_figures(&figs),
        );
        write_files(dir, &figs)?;
        write_files(dir, &[report::OutputFile::new("report.html", page)])?;
    }
    let passed = v.validation.passed;
    verdict(
        report::validate::case(&v, json)?,
        passed,
        &format!("case `{case}` of {}", path.display()),
        no_fail,
    )
}

/// Identifies from `ident` and validates the model against the record `flight`
/// ([`campaign::validate::validate_against_record`]) with the tolerance set `tolerances`
/// (default CCAR-60); with `plots` writes the overlays and `report.html` into that directory.
pub fn against(
    ident: &Path,
    flight: &Path,
    json: bool,
    plots: Option<&Path>,
    tolerances: Option<&Path>,
    no_fail: bool,
) -> anyhow::Result<String> {
    let loaded = campaign::ident::load(ident)?;
    let v = campaign::validate::validate_against_record(&loaded, flight, tolerances)?;
    if let Some(dir) = plots {
        create_dir(dir)?;
        let title = flight.file_name().map_or_else(
            || flight.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        let figs =
            report::run::validation_figures(Path::new(""), &title, &v, "measured (flight record)")?;
        let page = report::html::validate_page(
            &title,
            &report::validate::against_record_markdown(ident, flight, &v),
            &inline_figures(&figs),
        );
        write_files(dir, &figs)?;
        write_files(dir, &[report::OutputFile::new("report.html", page)])?;
    }
    let passed = v.passed;
    verdict(
        report::validate::against_record(ident, flight, &v, json)?,
        passed,
        &format!("{} against {}", ident.display(), flight.display()),
        no_fail,
    )
}
