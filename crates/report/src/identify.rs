//! The report of an identification (`aeroid identify`): the parameter table (estimate,
//! ordinary and coloured-residual standard errors, relative coloured standard error), the
//! per-equation diagnostics and the warnings as aligned text; and the one JSON writer for
//! every method.

use crate::ReportError;
use campaign::{LoadedIdent, Method};
use ident_ls::Estimates;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Serialize)]
struct JsonParameter {
    /// SI unit, angles in rad ([`Estimates::parameter_unit`]; `-` when not known).
    unit: String,
    estimate: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    std_error: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    std_error_colored: Option<f64>,
    /// `100 std_error_colored / |estimate|` (absent when fixed or the estimate is zero).
    #[serde(skip_serializing_if = "Option::is_none")]
    relative_std_error_pct: Option<f64>,
    /// Present (and true) only for a parameter held fixed.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    fixed: bool,
}

#[derive(Serialize)]
struct JsonEquation<'a> {
    samples: usize,
    r_squared: f64,
    residual_rms: f64,
    condition_number: f64,
    max_vif: f64,
    /// The regressors' correlation matrix and VIFs (equation error; empty elsewhere).
    #[serde(skip_serializing_if = "Option::is_none")]
    regressor_correlation: Option<JsonCorrelation<'a>>,
    /// Structure determination: the chosen regressors, in order of entry.
    #[serde(skip_serializing_if = "Option::is_none")]
    selected: Option<&'a [String]>,
    /// Structure determination: every step.
    #[serde(skip_serializing_if = "Option::is_none")]
    structure: Option<&'a [ident_ls::structure::Step]>,
}

#[derive(Serialize)]
struct JsonCorrelation<'a> {
    /// The non-constant regressors, in column order.
    regressors: &'a [String],
    /// Variance-inflation factor of each.
    vif: &'a [f64],
    /// Correlation matrix, row-major in the order of `regressors`.
    matrix: &'a [Vec<f64>],
}

#[derive(Serialize)]
struct JsonReport<'a> {
    /// The schema of this document (`aeroid.identify`, version).
    schema: &'static str,
    /// The program and its version.
    tool: &'static str,
    /// The version of aeroid that wrote the document.
    tool_version: &'static str,
    method: Method,
    parameters: BTreeMap<&'a str, JsonParameter>,
    equations: BTreeMap<&'a str, JsonEquation<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    band_rad_s: Option<[f64; 2]>,
    /// Eigenvalues `[re, im]` of the identified model (output error).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    eigenvalues: &'a [[f64; 2]],
    /// The differentiator used for derivative signals not measured, per sample rate.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    derivatives: &'a [ident_ls::diff::DerivativeUsed],
    warnings: &'a [String],
}

/// The JSON report of any method, in the shape of `aeroid identify --json`:
/// `{"method", "parameters": {name: {unit, estimate, std_error, std_error_colored}},
/// "equations": {name: {samples, r_squared, residual_rms, condition_number, max_vif}},
/// "warnings"}` (with `schema`, `tool` and `tool_version`, and each parameter's
/// `relative_std_error_pct`); a parameter held fixed is `{unit, estimate, "fixed": true}`
/// (no standard errors), and a frequency-domain method adds its `band_rad_s`. Numbers keep
/// full precision. The schema is documented in docs/json.md (`aeroid.identify/1`).
pub fn json_report(method: Method, est: &Estimates) -> Result<String, ReportError> {
    let report = JsonReport {
        schema: "aeroid.identify/1",
        tool: concat!("aeroid ", env!("CARGO_PKG_VERSION")),
        tool_version: env!("CARGO_PKG_VERSION"),
        method,
        parameters: est
            .parameters
            .iter()
            .map(|p| {
                (
                    p.name.as_str(),
                    JsonParameter {
                        unit: est.parameter_unit(&p.name),
                        estimate: p.estimate,
                        std_error: (!p.fixed).then_some(p.std_error),
                        std_error_colored: (!p.fixed).then_some(p.std_error_colored),
                        relative_std_error_pct: (!p.fixed)
                            .then(|| crate::number::relative_pct(p.std_error_colored, p.estimate))
                            .flatten(),
                        fixed: p.fixed,
                    },
                )
            })
            .collect(),
        equations: est
            .equations
            .iter()
            .map(|e| {
                let st = est.structure.iter().find(|s| s.equation == e.name);
                (
                    e.name.as_str(),
                    JsonEquation {
                        samples: e.samples,
                        r_squared: e.r_squared,
                        residual_rms: e.residual_rms,
                        condition_number: e.condition_number,
                        max_vif: e.max_vif,
                        regressor_correlation: (!e.regressors.is_empty()).then_some(
                            JsonCorrelation {
                                regressors: &e.regressors,
                                vif: &e.vif,
                                matrix: &e.correlation,
                            },
                        ),
                        selected: st.map(|s| s.selected.as_slice()),
                        structure: st.map(|s| s.steps.as_slice()),
                    },
                )
            })
            .collect(),
        band_rad_s: est.band_rad_s,
        eigenvalues: &est.eigenvalues,
        derivatives: &est.derivatives,
        warnings: &est.warnings,
    };
    crate::json_text(&report)
}

/// The columns of every parameter table (identify's text, run's Markdown).
pub(crate) const PARAMETER_COLUMNS: [&str; 6] = [
    "parameter",
    "unit",
    "estimate",
    "std error",
    "std error (coloured)",
    "rel. std error (coloured) %",
];

/// The note above every parameter table: units, order, digits and the relative error.
pub(crate) const PARAMETER_TABLE_NOTE: &str = "Parameters in the model's order. Units: SI with angles in rad (a parameter's unit is its output's over its regressor's; per rad is not written). Estimates are rounded to a tenth of the coloured std error (2 significant digits of it); rel. std error = 100 std error (coloured) / |estimate|.";

/// A number with 6 significant digits, plain when 1e-4 <= |v| < 1e6, else exponential.
fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 || (1e-4..1e6).contains(&a) {
        let digits = if a == 0.0 {
            5
        } else {
            (5 - a.log10().floor() as i32).clamp(0, 10) as usize
        };
        format!("{v:.digits$}")
    } else {
        format!("{v:.5e}")
    }
}

fn table(header: &[&str], rows: &[Vec<String>], left: usize) -> String {
    let n = header.len();
    let mut w: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate() {
            w[i] = w[i].max(c.len());
        }
    }
    let fmt_row = |cells: Vec<String>| -> String {
        let mut line = String::new();
        for (i, c) in cells.iter().enumerate() {
            if i > 0 {
                line.push_str("  ");
            }
            if i < left {
                line.push_str(&format!("{c:<width$}", width = w[i]));
            } else {
                line.push_str(&format!("{c:>width$}", width = w[i]));
            }
        }
        line.trim_end().to_string() + "\n"
    };
    let mut s = fmt_row(header.iter().map(|h| h.to_string()).collect());
    let total: usize = w.iter().sum::<usize>() + 2 * (n - 1);
    s.push_str(&"-".repeat(total));
    s.push('\n');
    for r in rows {
        s.push_str(&fmt_row(r.clone()));
    }
    s
}

/// The human report: parameters (estimate, standard errors, relative coloured standard
/// error), per-equation diagnostics and the warnings, as aligned plain-text tables.
pub fn text_report(loaded: &LoadedIdent, method: Method, est: &Estimates) -> String {
    let samples: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    let mut s = format!(
        "Identification: {} (method {method}: {})\n",
        loaded.path.display(),
        method.describe()
    );
    if method == Method::OutputError && campaign::method::needs_nonlinear(&loaded.spec) {
        s.push_str(
            "Output error: the model's state equations simulated (nonlinear output error, finite-difference sensitivities; std error: Cramer-Rao bound)\n",
        );
    } else if method == Method::OutputError {
        s.push_str(&format!(
            "Output error: {} (std error: Cramer-Rao bound)\n",
            if ident_ls::output_error::contiguous(&loaded.manoeuvres) {
                "manoeuvres contiguous in time, joined into one record started once from the first sample"
            } else {
                "each manoeuvre its own record, started from its first sample"
            }
        ));
    }
    s.push_str(&format!(
        "{} manoeuvre(s), {samples} samples; reference airspeed V0 = {} m/s\n",
        loaded.manoeuvres.len(),
        if est.airspeed_ref_mps.is_finite() {
            format!("{:.3}", est.airspeed_ref_mps)
        } else {
            "n/a".into()
        }
    ));
    for m in &loaded.manoeuvres {
        s.push_str(&format!(
            "  {}: {} samples, {:.3} s to {:.3} s, dt {:.4} s\n",
            m.name,
            m.len(),
            m.t_s[0],
            m.t_s[m.len() - 1],
            m.dt_s()
        ));
    }
    if let Some(x) = loaded.alpha_vane_ahead_m {
        s.push_str(&format!(
            "alpha referred from a vane {x} m ahead to the reference point (alpha + x q / V)\n"
        ));
    }
    if let Some([lo, hi]) = est.band_rad_s {
        s.push_str(&format!("Frequency band: {lo:.4} to {hi:.4} rad/s\n"));
    }
    for d in &est.derivatives {
        s.push_str(&format!(
            "Differentiation at {:.4} Hz: {}, degree {}, {} points ({:.4} s half window), cut-off {:.4} rad/s, gain error {:.3} / {:.3} / {:.3} % at 1 / 5 / 10 rad/s: {}\n",
            d.sample_rate_hz,
            d.kind,
            d.poly_order,
            d.points,
            d.half_window_s,
            d.cutoff_rad_s,
            d.gain_error_pct[0],
            d.gain_error_pct[1],
            d.gain_error_pct[2],
            d.signals.join(", ")
        ));
    }
    s.push_str(PARAMETER_TABLE_NOTE);
    s.push_str("\n\n");
    let rows: Vec<Vec<String>> = est
        .parameters
        .iter()
        .map(|p| {
            let (se, sc) = if p.fixed {
                (None, None)
            } else {
                (Some(p.std_error), Some(p.std_error_colored))
            };
            let mut row = vec![p.name.clone(), est.parameter_unit(&p.name)];
            row.extend(crate::number::parameter_cells(p.estimate, se, sc));
            row
        })
        .collect();
    s.push_str(&table(&PARAMETER_COLUMNS, &rows, 2));
    s.push('\n');
    let rows: Vec<Vec<String>> = est
        .equations
        .iter()
        .map(|e| {
            vec![
                e.name.clone(),
                e.output.name().to_string(),
                e.samples.to_string(),
                format!("{:.5}", e.r_squared),
                num(e.residual_rms),
                format!("{:.2}", e.condition_number),
                format!("{:.2}", e.max_vif),
                e.max_lag.to_string(),
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "equation",
            "output",
            "samples",
            "R^2",
            "residual RMS",
            "cond(H scaled)",
            "max VIF",
            "max lag",
        ],
        &rows,
        2,
    ));
    s.push('\n');
    for e in est.equations.iter().filter(|e| e.regressors.len() > 1) {
        s.push_str(&format!(
            "Regressor correlation of equation `{}` (|r| above 0.9 makes their parameters hard to separate):\n",
            e.name
        ));
        let mut header = vec![String::new()];
        header.extend(e.regressors.iter().cloned());
        header.push("VIF".into());
        let rows: Vec<Vec<String>> = e
            .regressors
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut row = vec![r.clone()];
                row.extend(
                    e.correlation
                        .get(i)
                        .map(|c| c.iter().map(|v| format!("{v:+.3}")).collect::<Vec<_>>())
                        .unwrap_or_default(),
                );
                row.push(e.vif.get(i).map_or(String::new(), |v| format!("{v:.2}")));
                row
            })
            .collect();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        s.push_str(&table(&header, &rows, 2));
        s.push('\n');
    }
    for st in &est.structure {
        s.push_str(&format!(
            "Structure of equation `{}` (selected: {}):\n",
            st.equation,
            st.selected.join(", ")
        ));
        let rows: Vec<Vec<String>> = st
            .steps
            .iter()
            .enumerate()
            .map(|(k, p)| {
                vec![
                    (k + 1).to_string(),
                    match p.action {
                        ident_ls::structure::StepAction::Added => "+".to_string(),
                        ident_ls::structure::StepAction::Removed => "-".to_string(),
                        ident_ls::structure::StepAction::Pruned => "- (PSE)".to_string(),
                    },
                    p.label.clone(),
                    format!("{:.2}", p.partial_f),
                    format!("{:.5}", p.r_squared),
                    num(p.s2),
                    num(p.pse),
                    num(p.press),
                ]
            })
            .collect();
        s.push_str(&table(
            &[
                "step",
                "",
                "term",
                "partial F",
                "R^2",
                "s^2",
                "PSE",
                "PRESS",
            ],
            &rows,
            2,
        ));
        s.push('\n');
    }
    if est.warnings.is_empty() {
        s.push_str("Warnings: none\n");
    } else {
        s.push_str("Warnings:\n");
        for w in &est.warnings {
            s.push_str(&format!("  - {w}\n"));
        }
    }
    s
}

/// A file-name-safe form of an equation name (letters, digits, `-`, `_`; anything else `_`).
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The fit plots of an identification (`aeroid identify --plots DIR`): one SVG per equation,
/// `fit-EQUATION.svg`, with for each manoeuvre the output the equation was fitted to and the
/// model (`z - residual`) over time, and the residuals below it. Methods whose solutions are
/// not in the time domain (output error, FTR) give no fit plots.
pub fn fit_figures(
    loaded: &LoadedIdent,
    est: &Estimates,
) -> Result<Vec<crate::OutputFile>, ReportError> {
    use crate::plot::{Figure, Panel, Series};
    let total: usize = loaded.manoeuvres.iter().map(|m| m.len()).sum();
    let mut out = Vec::new();
    for (eq, sol) in est.equations.iter().zip(&est.solutions) {
        if sol.residuals.len() != total || sol.output.len() != total {
            continue;
        }
        let model: Vec<f64> = sol
            .output
            .iter()
            .zip(&sol.residuals)
            .map(|(z, e)| z - e)
            .collect();
        let mut fig = Figure::new(format!(
            "equation {} (output {}): fit, R^2 = {:.4}",
            eq.name, eq.output, eq.r_squared
        ));
        let mut start = 0;
        for m in &loaded.manoeuvres {
            let n = m.len();
            let range = start..start + n;
            let label = m
                .name
                .rsplit(['/', '\\'])
                .next()
                .unwrap_or(&m.name)
                .to_string();
            fig = fig
                .panel(
                    Panel::new(
                        format!("{label}: output and model"),
                        "t / s",
                        format!("{} (SI)", eq.output),
                    )
                    .series(Series::solid(
                        "measured",
                        &m.t_s,
                        &sol.output[range.clone()],
                    ))
                    .series(Series::dashed(
                        "model",
                        &m.t_s,
                        &model[range.clone()],
                    )),
                )
                .panel(
                    Panel::new(format!("{label}: residual"), "t / s", "residual (SI)")
                        .series(Series::solid("residual", &m.t_s, &sol.residuals[range])),
                );
            start += n;
        }
        out.push(crate::OutputFile::svg(
            format!("fit-{}.svg", file_stem(&eq.name)),
            &fig,
        )?);
    }
    Ok(out)
}
