//! Reports of a campaign run: the text and Markdown tables (ours beside the paper's), and
//! each case's files (flight record, identification and validation tables, figures).

use crate::plot::{Band, Figure, Panel, Series};
use crate::{OutputFile, ReportError};
use campaign::paper::{Paper, Table1Row, TABLE1_PARAMS};
use campaign::table1::{group, param_stats, Stats};
use campaign::{CaseOutcome, CaseSummary, Reference, Report};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

fn paper_row<'a>(paper: Option<&'a Paper>, c: &CaseSummary) -> Option<(usize, &'a Table1Row)> {
    let p = paper?;
    let e = &c.excitation;
    p.row_for(
        e.start_rad_s?,
        e.end_rad_s?,
        e.amplitude_deg,
        e.duration_s,
        e.record_s,
    )
}

fn cell(s: Option<Stats>, n: usize) -> String {
    match s {
        Some(s) if n > 1 => format!("{:+.1}±{:.1}", s.mean, s.std),
        Some(s) => format!("{:+.1}", s.mean),
        None => "-".into(),
    }
}

/// One row of the comparison table, rendered by [`render_text`] and [`render_markdown`].
struct TableRow<'a> {
    /// Case id.
    id: &'a str,
    /// Case name.
    name: &'a str,
    /// Per Table 1 parameter: ours (over the seeds) and the paper's (`-` when not one of its rows).
    cells: Vec<(String, String)>,
    /// Seeds whose validation passed.
    passed: usize,
    /// Seeds that were validated.
    validated: usize,
    /// Seeds that failed, with their errors.
    errors: Vec<(u64, &'a str)>,
}

/// The rows of the comparison table, one per case (its seeds together).
fn table_rows<'a>(
    groups: &[(&'a str, Vec<&'a CaseSummary>)],
    paper: Option<&Paper>,
) -> Vec<TableRow<'a>> {
    groups
        .iter()
        .map(|(name, cs)| {
            let pr = paper_row(paper, cs[0]);
            let cells = TABLE1_PARAMS
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let ours = cell(param_stats(cs, p), cs.len());
                    let theirs = pr
                        .map(|(_, r)| format!("{:+.1}", r.relative_error_pct[i]))
                        .unwrap_or_else(|| "-".into());
                    (ours, theirs)
                })
                .collect();
            let validated: Vec<bool> = cs
                .iter()
                .filter_map(|c| c.validation.as_ref().map(|v| v.passed))
                .collect();
            TableRow {
                id: &cs[0].id,
                name,
                cells,
                passed: validated.iter().filter(|b| **b).count(),
                validated: validated.len(),
                errors: cs
                    .iter()
                    .filter_map(|c| c.error.as_deref().map(|e| (c.seed, e)))
                    .collect(),
            }
        })
        .collect()
}

/// The reference values of the Table 1 parameters: `Z_alpha = -0.4513, ...`.
fn reference_values(report: &Report) -> String {
    TABLE1_PARAMS
        .iter()
        .map(|p| {
            format!(
                "{p} = {:.4}",
                report.reference.get(*p).copied().unwrap_or(f64::NAN)
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The JSON of a run (`aeroid run --json`, `report.json` of `run --out`): the [`Report`]
/// with `schema` (`aeroid.run/1`), `tool` and `tool_version` at the top; every number at
/// full precision. The schema is documented in docs/json.md.
pub fn json(report: &Report) -> Result<String, ReportError> {
    #[derive(serde::Serialize)]
    struct Doc<'a> {
        schema: &'static str,
        tool: &'static str,
        tool_version: &'static str,
        #[serde(flatten)]
        report: &'a Report,
    }
    crate::json_text(&Doc {
        schema: "aeroid.run/1",
        tool: concat!("aeroid ", env!("CARGO_PKG_VERSION")),
        tool_version: env!("CARGO_PKG_VERSION"),
        report,
    })
}

/// The comparison table of a run: relative errors (%) of the Table 1 parameters per case,
/// ours (mean ± std over seeds) beside the paper's when the case is one of its rows.
pub fn render_text(report: &Report, paper: Option<&Paper>) -> String {
    let mut s = String::new();
    let groups = group(report);
    let seeds = groups.first().map(|g| g.1.len()).unwrap_or(1);
    let _ = writeln!(
        s,
        "campaign {}  (law {}, method {}, {} case(s) x {} seed(s))",
        report.campaign,
        report.law,
        report
            .cases
            .first()
            .map(|c| c.method.name())
            .unwrap_or("ls"),
        groups.len(),
        seeds
    );
    let _ = writeln!(
        s,
        "relative error of the identified derivatives, %  (ours{} | paper)",
        if seeds > 1 {
            ": mean±std over seeds"
        } else {
            ""
        }
    );
    let w = if seeds > 1 { 12 } else { 7 };
    let rows = table_rows(&groups, paper);
    let idw = rows
        .iter()
        .map(|r| r.id.chars().count())
        .max()
        .unwrap_or(0)
        .max(5);
    let mut head = format!("{:<idw$} {:<44}", "id", "case");
    for p in TABLE1_PARAMS {
        let _ = write!(head, " {:>w$} {:>6}", p, "paper", w = w);
    }
    let _ = write!(head, "  {:>9}", "CCAR-60");
    let _ = writeln!(s, "{head}");
    let _ = writeln!(s, "{}", "-".repeat(head.len()));
    for row in rows {
        let mut line = format!("{:<idw$} {:<44}", row.id, truncate(row.name, 44));
        for (ours, theirs) in &row.cells {
            let _ = write!(line, " {:>w$} {:>6}", ours, theirs, w = w);
        }
        let v = if row.validated == 0 {
            "-".to_string()
        } else {
            format!("{}/{} pass", row.passed, row.validated)
        };
        let _ = write!(line, "  {v:>9}");
        let _ = writeln!(s, "{line}");
        for (seed, e) in &row.errors {
            let _ = writeln!(s, "    seed {seed}: {e}");
        }
    }
    let _ = writeln!(
        s,
        "\nreference (linearisation at trim): {}",
        reference_values(report)
    );
    s
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n - 1).collect::<String>() + "…"
    }
}

/// The summary of the Markdown report: its title, the comparison table and the reference
/// values (the top of [`render_markdown`], and of `report.html`).
pub fn summary_markdown(report: &Report, paper: Option<&Paper>) -> String {
    let mut s = String::new();
    let groups = group(report);
    let _ = writeln!(s, "# aeroid report: campaign `{}`\n", report.campaign);
    let _ = writeln!(s, "Control law `{}`. Relative errors of the identified derivatives against the linearisation of the research airplane at trim, in % (ours: mean ± std over the seeds; paper: Zhao et al. 2013, Table 1).\n", report.law);
    let _ = write!(s, "| id | case |");
    for p in TABLE1_PARAMS {
        let _ = write!(s, " {p} | paper |");
    }
    let _ = writeln!(s, " CCAR-60 |");
    let _ = writeln!(s, "|---|---|{}---|", "---|---|".repeat(TABLE1_PARAMS.len()));
    for row in table_rows(&groups, paper) {
        let _ = write!(s, "| {} | {} |", row.id, row.name);
        for (ours, theirs) in &row.cells {
            let _ = write!(s, " {ours} | {theirs} |");
        }
        let _ = writeln!(s, " {}/{} |", row.passed, row.validated);
    }
    let _ = writeln!(s, "\nReference values: {}\n", reference_values(report));
    s
}

/// The Markdown report: the comparison table, then each case's parameters and validation.
pub fn render_markdown(report: &Report, paper: Option<&Paper>) -> String {
    let mut s = summary_markdown(report, paper);
    for c in &report.cases {
        let _ = writeln!(s, "## {}: {} (seed {})\n", c.id, c.name, c.seed);
        let _ = writeln!(s, "{}", identification_markdown(c));
        if let Some(v) = &c.validation {
            let _ = writeln!(
                s,
                "### Validation ({})\n\n{}",
                v.tolerances,
                v.render_markdown()
            );
        }
    }
    s
}

/// A case's parameters in the model's order ([`CaseSummary::parameter_order`]), then any
/// the order does not name (alphabetically).
fn ordered_parameters(
    c: &CaseSummary,
) -> impl Iterator<Item = (&str, &campaign::ParameterReport)> + '_ {
    let named = c
        .parameter_order
        .iter()
        .filter_map(|n| c.parameters.get_key_value(n.as_str()));
    let rest = c
        .parameters
        .iter()
        .filter(|(n, _)| !c.parameter_order.contains(n));
    named.chain(rest).map(|(n, p)| (n.as_str(), p))
}

/// The identification table of one case (Markdown).
pub fn identification_markdown(c: &CaseSummary) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Method `{}`; largest angle-of-attack excursion {:.2} deg.\n",
        c.method, c.alpha_excursion_deg
    );
    let _ = writeln!(
        s,
        "{} The reference is the linearisation at trim, rounded like the estimate; relative error = 100 (identified - reference) / reference, the identified value being the model's tangent at the reference where expression terms contribute.\n",
        crate::identify::PARAMETER_TABLE_NOTE
    );
    let _ = writeln!(
        s,
        "| {} | reference | relative error % |",
        crate::identify::PARAMETER_COLUMNS.join(" | ")
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|");
    for (n, p) in ordered_parameters(c) {
        let [est, se, sc, rel] = crate::number::parameter_cells(
            p.estimate,
            Some(p.std_error),
            Some(p.std_error_colored),
        );
        let decisive = if p.std_error_colored.is_finite() && p.std_error_colored > 0.0 {
            p.std_error_colored
        } else {
            p.std_error
        };
        let _ = writeln!(
            s,
            "| {n} | {} | {est} | {se} | {sc} | {rel} | {} | {} |",
            p.unit,
            p.reference
                .map(|v| crate::number::with_se(v, decisive))
                .unwrap_or_else(|| "-".into()),
            p.relative_error_pct
                .map(|v| format!("{v:+.2}"))
                .unwrap_or_else(|| "-".into())
        );
    }
    if !c.equations.is_empty() {
        let _ = writeln!(
            s,
            "\n| equation | samples | R^2 | residual RMS | condition number | max VIF |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
        for (n, e) in &c.equations {
            let _ = writeln!(
                s,
                "| {n} | {} | {:.5} | {:.3e} | {:.1} | {:.1} |",
                e.samples, e.r_squared, e.residual_rms, e.condition_number, e.max_vif
            );
        }
    }
    for w in &c.warnings {
        let _ = writeln!(s, "\n> warning: {w}");
    }
    if let Some(e) = &c.error {
        let _ = writeln!(s, "\n> **failed**: {e}");
    }
    s
}

/// The records a run writes per case (`run --records`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RecordFormat {
    /// No record.
    None,
    /// `record.csv` at sensor precision ([`crate::csv::Precision::Sensor`]).
    #[default]
    Csv,
}

/// The plots a run writes per case (`run --plots`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlotFormat {
    /// No plot.
    None,
    /// `validation-TEST.svg` per test (when validated, [`validation_figures`]),
    /// `time_histories.svg`, `spectra.svg`.
    #[default]
    Svg,
}

/// What [`case_files`] renders besides the tables (default: the record and the plots).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CaseFileOptions {
    /// The flight record.
    pub records: RecordFormat,
    /// The figures.
    pub plots: PlotFormat,
}

/// One case's files under `dir/` (the case's directory, [`campaign::run::case_dir`]): the
/// flight record (unless `opts.records` is `None`), the identification table, the
/// validation table and its figures (when the case was validated), the fit figures of the
/// identification ([`crate::identify::fit_figures_of`]: measured vs model, residual, residual
/// autocorrelation, estimates, each with its CSV), the time histories and the spectra
/// (figures unless `opts.plots` is `None`), in the order they are to be written.
pub fn case_files(
    dir: &str,
    o: &CaseOutcome,
    summary: &CaseSummary,
    r: &Reference,
    opts: &CaseFileOptions,
) -> Result<Vec<OutputFile>, ReportError> {
    let d = Path::new(dir);
    let plots = opts.plots == PlotFormat::Svg;
    let mut files = Vec::new();
    if opts.records == RecordFormat::Csv {
        files.push(OutputFile::new(
            d.join("record.csv"),
            crate::csv::to_csv(&o.run.measured, false, crate::csv::Precision::Sensor),
        ));
    }
    files.push(OutputFile::new(
        d.join("identification.md"),
        identification_markdown(summary),
    ));
    if let Some(v) = &o.validation {
        files.push(OutputFile::new(
            d.join("validation.md"),
            v.render_markdown(),
        ));
        if plots {
            files.extend(validation_figures(
                d,
                &o.name,
                v,
                "reference (research airplane)",
            )?);
        }
    }
    if let (true, Some(est)) = (plots, &o.estimates) {
        // measured against model, the residual and its autocorrelation, the estimates
        let t = &o.run.measured.t_s;
        let dt_s = match t.len() {
            0 | 1 => f64::NAN,
            n => (t[n - 1] - t[0]) / (n - 1) as f64,
        };
        let record = crate::identify::FitRecord {
            name: &o.id,
            t_s: t,
            dt_s,
        };
        for mut f in crate::identify::fit_figures_of(&[record], est)? {
            f.path = d.join(&f.path);
            files.push(f);
        }
    }
    if plots {
        files.push(time_history_figure(&d.join("time_histories.svg"), o, r)?);
        files.extend(crate::spectra::spectra_figure(
            &d.join("spectra.svg"),
            o,
            r,
        )?);
    }
    Ok(files)
}

fn time_history_figure(
    path: &Path,
    o: &CaseOutcome,
    r: &Reference,
) -> Result<OutputFile, ReportError> {
    let rec = &o.run.measured;
    let t = &rec.t_s;
    let de0 = r.trim.elevator_rad;
    let loaded: Vec<f64> = rec.de_loaded_rad.iter().map(|v| v.to_degrees()).collect();
    let fin: Vec<f64> = rec.de_rad.iter().map(|v| (v - de0).to_degrees()).collect();
    let alpha: Vec<f64> = rec
        .alpha_rad
        .iter()
        .map(|v| (v - r.trim.state.alpha_rad).to_degrees())
        .collect();
    let q: Vec<f64> = rec.q_rad_s.iter().map(|v| v.to_degrees()).collect();
    let az: Vec<f64> = rec.az_mps2.clone();
    let dv: Vec<f64> = rec
        .airspeed_mps
        .iter()
        .map(|v| v - r.trim.state.airspeed_mps)
        .collect();
    let theta: Vec<f64> = rec
        .theta_rad
        .iter()
        .map(|v| (v - r.trim.state.theta_rad).to_degrees())
        .collect();
    let fig = Figure::new(format!("{} (seed {}): virtual flight test", o.name, o.seed))
        .panel(
            Panel::new(
                "elevator: loaded signal and final deflection",
                "t / s",
                "de - de_trim / deg",
            )
            .series(Series::solid("loaded", t, &loaded))
            .series(Series::solid("final deflection", t, &fin)),
        )
        .panel(
            Panel::new("angle of attack", "t / s", "alpha - alpha_trim / deg")
                .series(Series::solid("alpha (measured)", t, &alpha)),
        )
        .panel(
            Panel::new("pitch rate", "t / s", "q / deg/s").series(Series::solid(
                "q (measured)",
                t,
                &q,
            )),
        )
        .panel(
            Panel::new("pitch attitude", "t / s", "theta - theta_trim / deg")
                .series(Series::solid("theta (measured)", t, &theta)),
        )
        .panel(
            Panel::new("airspeed", "t / s", "V - V_trim / m/s").series(Series::solid(
                "V (measured)",
                t,
                &dv,
            )),
        )
        .panel(
            Panel::new("normal specific force", "t / s", "a_z / m/s^2").series(Series::solid(
                "a_z (measured)",
                t,
                &az,
            )),
        );
    OutputFile::svg(path, &fig)
}

/// The CCAR-60 test a validation trace belongs to, from its name: `phugoid`,
/// `short period` or `record` (a flight record's comparison); any other name is its own test.
pub fn trace_test(trace_name: &str) -> &str {
    ["phugoid", "short period", "record"]
        .into_iter()
        .find(|t| {
            trace_name == *t
                || trace_name
                    .strip_prefix(t)
                    .is_some_and(|r| r.starts_with(' '))
        })
        .unwrap_or(trace_name)
}

/// The file name of a test's validation sheet: `validation-TEST.svg`, the test's name in
/// lower case with every run of other characters than letters and digits turned into `-`
/// (`validation-short-period.svg`).
pub fn validation_file_name(test: &str) -> String {
    let mut slug = String::new();
    for c in test.chars() {
        if c.is_ascii_alphanumeric() {
            slug.push(c.to_ascii_lowercase());
        } else if !slug.ends_with('-') && !slug.is_empty() {
            slug.push('-');
        }
    }
    let slug = slug.trim_end_matches('-');
    format!(
        "validation-{}.svg",
        if slug.is_empty() { "test" } else { slug }
    )
}

/// The worst point of `tr` outside its tolerance band: `(t, model value, label)` at the
/// largest `|model - reference| - tolerance` when that is positive (none for a trace without
/// a band, or entirely inside it). The label reads
/// `fails: |error| 2.31 > 1.543 deg/s at t = 4.2 s`.
pub fn worst_exceedance(tr: &ccar60_validate::Trace) -> Option<(f64, f64, String)> {
    if tr.tolerance.is_nan() || tr.tolerance <= 0.0 {
        return None;
    }
    let mut worst: Option<(usize, f64)> = None;
    for (i, ((t, r), m)) in tr.t_s.iter().zip(&tr.reference).zip(&tr.model).enumerate() {
        let excess = (m - r).abs() - tr.tolerance;
        if !(t.is_finite() && excess.is_finite()) || excess <= 0.0 {
            continue;
        }
        if worst.is_none_or(|(_, w)| excess > w) {
            worst = Some((i, excess));
        }
    }
    let (i, _) = worst?;
    let err = (tr.model[i] - tr.reference[i]).abs();
    Some((
        tr.t_s[i],
        tr.model[i],
        format!(
            "fails: |error| {} > {} {} at t = {} s",
            short_number(err),
            short_number(tr.tolerance),
            tr.unit,
            short_number(tr.t_s[i])
        ),
    ))
}

/// One validation sheet per CCAR-60 test ([`trace_test`]: the phugoid, the short period, a
/// flight record's comparison), each `dir/validation-TEST.svg` ([`validation_file_name`]):
/// the test's traces, reference (labelled `reference`) against identified model, tolerance
/// bands shaded, and in each panel the worst point outside the band marked
/// ([`worst_exceedance`]). Tests in the order of their first trace; none without traces.
pub fn validation_figures(
    dir: &Path,
    name: &str,
    v: &ccar60_validate::Validation,
    reference: &str,
) -> Result<Vec<OutputFile>, ReportError> {
    let mut tests: Vec<(&str, Vec<&ccar60_validate::Trace>)> = Vec::new();
    for tr in &v.traces {
        let t = trace_test(&tr.name);
        match tests.iter_mut().find(|(n, _)| *n == t) {
            Some((_, trs)) => trs.push(tr),
            None => tests.push((t, vec![tr])),
        }
    }
    let mut files = Vec::new();
    for (test, traces) in tests {
        let title = format!(
            "{name}: {test} ({}), {} vs identified model",
            v.tolerances,
            reference.split(" (").next().unwrap_or(reference)
        );
        let path = dir.join(validation_file_name(test));
        files.extend(overlay_figure(&path, title, &traces, reference)?);
    }
    Ok(files)
}

/// The panels of `traces` (one each) under `title`; none without traces.
fn overlay_figure(
    path: &Path,
    title: String,
    traces: &[&ccar60_validate::Trace],
    reference: &str,
) -> Result<Option<OutputFile>, ReportError> {
    let bands: Vec<(Vec<f64>, Vec<f64>)> = traces
        .iter()
        .map(|tr| {
            (
                tr.reference.iter().map(|x| x - tr.tolerance).collect(),
                tr.reference.iter().map(|x| x + tr.tolerance).collect(),
            )
        })
        .collect();
    let mut fig = Figure::new(title);
    for (tr, (lo, hi)) in traces.iter().zip(&bands) {
        let mut p = Panel::new(
            tr.name.clone(),
            "t / s",
            format!("{} / {}", tr.name, tr.unit),
        )
        .series(Series::solid(reference, &tr.t_s, &tr.reference))
        .series(Series::dashed("identified model", &tr.t_s, &tr.model));
        if tr.tolerance > 0.0 {
            p = p.band(Band::new(
                format!("tolerance ±{} {}", short_number(tr.tolerance), tr.unit),
                &tr.t_s,
                lo,
                hi,
            ));
        }
        if let Some((t, y, label)) = worst_exceedance(tr) {
            p = p.marker(t, y, label);
        }
        fig = fig.panel(p);
    }
    if fig.panels.is_empty() {
        return Ok(None);
    }
    OutputFile::svg(path, &fig).map(Some)
}

/// Fig. 10-style overlays of every test on one sheet (the paper's figure): reference against
/// identified model, tolerance band shaded, the worst point outside each band marked (none
/// when the validation kept no traces).
pub fn validation_figure(
    path: &Path,
    name: &str,
    v: &ccar60_validate::Validation,
) -> Result<Option<OutputFile>, ReportError> {
    validation_figure_of(path, name, v, "reference (research airplane)")
}

/// [`validation_figure`] with the reference trace labelled `reference` (a flight record's
/// measured response, say).
pub fn validation_figure_of(
    path: &Path,
    name: &str,
    v: &ccar60_validate::Validation,
    reference: &str,
) -> Result<Option<OutputFile>, ReportError> {
    let title = format!(
        "{name}: validation ({}), {} vs identified model",
        v.tolerances,
        reference.split(" (").next().unwrap_or(reference)
    );
    let traces: Vec<&ccar60_validate::Trace> = v.traces.iter().collect();
    overlay_figure(path, title, &traces, reference)
}

/// Parameter values by name across the cases of a report (used by xtask).
pub fn parameter_table(report: &Report) -> BTreeMap<String, BTreeMap<String, Vec<f64>>> {
    let mut out: BTreeMap<String, BTreeMap<String, Vec<f64>>> = BTreeMap::new();
    for c in &report.cases {
        for (p, v) in &c.parameters {
            if let Some(e) = v.relative_error_pct {
                out.entry(c.name.clone())
                    .or_default()
                    .entry(p.clone())
                    .or_default()
                    .push(e);
            }
        }
    }
    out
}

/// A number for a legend: four significant digits, trailing zeros dropped (`1.543`, `0.25`,
/// `1500`).
fn short_number(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod legend_tests {
    use super::short_number;

    #[test]
    fn legend_numbers_have_four_significant_digits_without_trailing_zeros() {
        assert_eq!(short_number(1.5433333333333334), "1.543");
        assert_eq!(short_number(0.25), "0.25");
        assert_eq!(short_number(1500.0), "1500");
        assert_eq!(short_number(0.0012345), "0.001234");
        assert_eq!(short_number(2.0), "2");
    }
}

#[cfg(test)]
mod validation_sheet_tests {
    use super::*;
    use ccar60_validate::{Trace, Validation};

    fn trace(name: &str, unit: &str, tolerance: f64, model_offset_at_2s: f64) -> Trace {
        let t: Vec<f64> = (0..41).map(|i| i as f64 * 0.1).collect();
        let reference: Vec<f64> = t.iter().map(|t| (2.0 * t).sin()).collect();
        let model = t
            .iter()
            .zip(&reference)
            .map(|(t, r)| r + model_offset_at_2s * (-(t - 2.0) * (t - 2.0) * 20.0).exp())
            .collect();
        Trace {
            name: name.into(),
            unit: unit.into(),
            t_s: t,
            reference,
            model,
            tolerance,
        }
    }

    fn validation(traces: Vec<Trace>) -> Validation {
        Validation {
            tolerances: "CCAR-60".into(),
            passed: false,
            checks: Vec::new(),
            traces,
            channels: Vec::new(),
            notes: Vec::new(),
            phugoid: None,
        }
    }

    #[test]
    fn traces_belong_to_the_test_their_name_starts_with() {
        assert_eq!(trace_test("phugoid airspeed"), "phugoid");
        assert_eq!(trace_test("short period pitch rate"), "short period");
        assert_eq!(trace_test("record angle of attack"), "record");
        assert_eq!(trace_test("phugoidal"), "phugoidal");
        assert_eq!(trace_test("something else"), "something else");
        assert_eq!(
            validation_file_name("short period"),
            "validation-short-period.svg"
        );
        assert_eq!(validation_file_name("a / b"), "validation-a-b.svg");
        assert_eq!(validation_file_name("?"), "validation-test.svg");
    }

    #[test]
    fn the_worst_point_outside_the_band_is_found_and_labelled() {
        // Out by 3 at t = 2 s against a band of ±1: the excess peaks there.
        let tr = trace("short period pitch rate", "deg/s", 1.0, 3.0);
        let (t, y, label) = worst_exceedance(&tr).expect("out of band");
        assert!((t - 2.0).abs() < 1e-12, "{t}");
        assert!((y - tr.model[20]).abs() < 1e-12);
        assert_eq!(label, "fails: |error| 3 > 1 deg/s at t = 2 s");
        // Inside its band, or without a band: nothing to mark.
        assert!(worst_exceedance(&trace("short period pitch rate", "deg/s", 4.0, 3.0)).is_none());
        assert!(worst_exceedance(&trace("phugoid airspeed", "m/s", 0.0, 3.0)).is_none());
    }

    #[test]
    fn one_sheet_per_test_with_the_failing_point_marked_on_its_panel() {
        let v = validation(vec![
            trace("phugoid airspeed", "m/s", 0.0, 0.0),
            trace("phugoid pitch angle", "deg", 0.0, 0.0),
            trace("short period pitch rate", "deg/s", 1.0, 3.0),
            trace("short period normal acceleration", "g", 0.1, 0.05),
        ]);
        let files = validation_figures(Path::new("row01"), "row01", &v, "reference").unwrap();
        let names: Vec<String> = files.iter().map(|f| f.path.display().to_string()).collect();
        assert_eq!(
            names,
            [
                "row01/validation-phugoid.svg",
                "row01/validation-short-period.svg"
            ]
        );
        let text = |i: usize| String::from_utf8(files[i].bytes.clone()).unwrap();
        let (phugoid, short) = (text(0), text(1));
        assert!(
            phugoid.contains("phugoid airspeed\n</text>"),
            "{phugoid:.2000}"
        );
        assert!(!phugoid.contains("short period"));
        assert!(short.contains("row01: short period (CCAR-60), reference vs identified model"));
        assert!(!short.contains("phugoid"));
        assert!(!phugoid.contains("fails:"));
        assert_eq!(
            short
                .matches("fails: |error| 3 &gt; 1 deg/s at t = 2 s")
                .count(),
            1
        );
        assert_eq!(
            short.matches("fails:").count(),
            1,
            "the a_z trace is inside its band"
        );
        // Each sheet is as tall as its panels: 2 x 320 px and the title.
        assert!(short.starts_with("<svg width=\"960\" height=\"680\""));
        // No traces: no sheet.
        assert!(
            validation_figures(Path::new(""), "x", &validation(Vec::new()), "reference")
                .unwrap()
                .is_empty()
        );
    }
}
