//! The validation reports (`aeroid validate`): one campaign case against the research
//! airplane, or an identified model against a measured flight record.

use crate::ReportError;
use campaign::validate::CaseValidation;
use ccar60_validate::Validation;
use std::path::Path;

/// The report of one campaign case's validation; JSON or text.
pub fn case(v: &CaseValidation, json: bool) -> Result<String, ReportError> {
    if json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            id: &'a str,
            case: &'a str,
            seed: u64,
            validation: &'a Validation,
        }
        return crate::versioned_json(
            "aeroid.validate/1",
            &Out {
                id: &v.id,
                case: &v.case,
                seed: v.seed,
                validation: &v.validation,
            },
        );
    }
    Ok(format!(
        "case {}: {} (seed {}), tolerances {}\n{}",
        v.id,
        v.case,
        v.seed,
        v.validation.tolerances,
        v.validation.render_text()
    ))
}

/// The report of an identified model's validation against the flight record `flight`, with
/// per channel the largest exceedance, the time out of band and Theil's U; JSON or text.
pub fn against_record(
    ident: &Path,
    flight: &Path,
    v: &Validation,
    json: bool,
) -> Result<String, ReportError> {
    if json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            validation: &'a Validation,
        }
        return crate::versioned_json("aeroid.validate/1", &Out { validation: v });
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

/// The Markdown report of one campaign case's validation (the `report.html` of
/// `validate --plots`): the case, the tolerance set and the validation's table.
pub fn case_markdown(v: &CaseValidation) -> String {
    format!(
        "## Case `{}`: {} (seed {})\n\nTolerances: {}\n\n{}",
        v.id,
        v.case,
        v.seed,
        v.validation.tolerances,
        v.validation.render_markdown()
    )
}

/// The Markdown report of a validation against the flight record `flight` (the
/// `report.html` of `validate --against F --plots D`): the validation's table, then per
/// channel the largest exceedance, the time out of band and Theil's U.
pub fn against_record_markdown(ident: &Path, flight: &Path, v: &Validation) -> String {
    let mut s = format!(
        "## `{}` against `{}`\n\nTolerances: {}\n\n{}\n\n| channel | max exceedance | unit | out of band % | Theil U |\n|---|---:|---|---:|---:|\n",
        ident.display(),
        flight.display(),
        v.tolerances,
        v.render_markdown().trim_end()
    );
    for c in &v.channels {
        s.push_str(&format!(
            "| {} | {:.4} | {} | {:.1} | {:.3} |\n",
            c.channel.replace('|', "\\|"),
            c.max_exceedance,
            c.unit,
            100.0 * c.fraction_out_of_band,
            c.theil_u
        ));
    }
    s
}
