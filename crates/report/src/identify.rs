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

/// The autocorrelation lags a residual plot shows: a quarter of the shortest record, at
/// least 1 and at most [`MAX_ACF_LAG`].
fn acf_lags(segments: &[usize]) -> usize {
    let shortest = segments.iter().copied().min().unwrap_or(0);
    (shortest / 4)
        .clamp(1, MAX_ACF_LAG)
        .min(shortest.saturating_sub(1))
}

/// The most lags of a residual autocorrelation plot.
pub const MAX_ACF_LAG: usize = 200;

/// The half-width of the band a white residual's autocorrelation stays in at 95 %:
/// `1.96 / sqrt(N)` for `N` samples.
pub fn whiteness_band(samples: usize) -> f64 {
    1.96 / (samples.max(1) as f64).sqrt()
}

/// The autocorrelation of `residuals` (mean removed) at lags `0..=max_lag`, the products
/// summed within each record of `segments` only ([`ident_ls::lagsum::lagged_products`]) and
/// divided by the lag-0 sum: 1 at lag 0; all zeros for a constant residual.
pub fn residual_autocorrelation(residuals: &[f64], segments: &[usize], max_lag: usize) -> Vec<f64> {
    let n = residuals.len().max(1) as f64;
    let mean = residuals.iter().sum::<f64>() / n;
    let centred: Vec<f64> = residuals.iter().map(|e| e - mean).collect();
    let prod = ident_ls::lagsum::lagged_products(&centred, segments, max_lag);
    let c0 = prod.first().copied().unwrap_or(0.0);
    if c0.is_nan() || c0 <= 0.0 {
        return vec![0.0; max_lag + 1];
    }
    prod.iter().map(|c| c / c0).collect()
}

/// Writes `v` in the shortest form that reads back as the same `f64` (empty for NaN).
fn csv_num(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    if v.is_nan() {
        return;
    }
    let _ = write!(out, "{v}");
}

/// One equation's fit as the plots show it: measured and model output, stacked over the
/// manoeuvres in order.
struct FitSeries<'a> {
    equation: &'a str,
    /// The output's name (the equation's left-hand side, or output error's matched state).
    output: String,
    r_squared: f64,
    measured: &'a [f64],
    model: Vec<f64>,
    /// The legend of `model` ("model", or "one-step prediction" for filter error).
    model_label: &'static str,
}

/// The fits to plot: equation error's solutions (output and `output - residual`), or output
/// error's matched outputs; an equation whose samples are not the manoeuvres' is left out.
fn fit_series<'a>(est: &'a Estimates, total: usize) -> Vec<FitSeries<'a>> {
    let mut out = Vec::new();
    for (k, eq) in est.equations.iter().enumerate() {
        if let Some(sol) = est.solutions.get(k) {
            if sol.residuals.len() == total && sol.output.len() == total {
                out.push(FitSeries {
                    equation: &eq.name,
                    output: eq.output.to_string(),
                    r_squared: eq.r_squared,
                    measured: &sol.output,
                    model: sol
                        .output
                        .iter()
                        .zip(&sol.residuals)
                        .map(|(z, e)| z - e)
                        .collect(),
                    model_label: "model",
                });
                continue;
            }
        }
        if let Some(f) = est.output_fits.iter().find(|f| f.equation == eq.name) {
            if f.measured.len() == total && f.model.len() == total {
                out.push(FitSeries {
                    equation: &eq.name,
                    output: f.output.clone(),
                    r_squared: eq.r_squared,
                    measured: &f.measured,
                    model: f.model.clone(),
                    model_label: if f.one_step_prediction {
                        "one-step prediction"
                    } else {
                        "model"
                    },
                });
            }
        }
    }
    out
}

/// The last component of a manoeuvre's name (a file path's file name).
fn short_name(name: &str) -> &str {
    name.rsplit(['/', '\\']).next().unwrap_or(name)
}

/// The fit plots of an identification (`aeroid identify --plots DIR`), each SVG with the
/// data behind it as CSV of the same stem:
/// - `fit-EQUATION.svg`/`.csv`: for each manoeuvre the output the equation was fitted to
///   (output error: the state output it is matched on) and the model over time, and the
///   residual (measured - model) below it; CSV `manoeuvre,t_s,measured,model,residual`;
/// - `residual-acf-EQUATION.svg`/`.csv`: the residual's autocorrelation
///   ([`residual_autocorrelation`]) against the lag, with the band `±1.96/sqrt(N)`
///   ([`whiteness_band`]) a white residual stays in at 95 %; CSV
///   `lag,lag_s,autocorrelation,band`;
/// - `estimates.svg`/`.csv`: per equation, each parameter's estimate normalised by its
///   magnitude (`+1` or `-1`) with bars of `±2` coloured std errors over that magnitude: a
///   bar that crosses zero is a parameter not significantly different from zero; CSV
///   `parameter,unit,estimate,std_error,std_error_colored,normalised_lower,normalised_upper`
///   (fixed parameters with no bar).
///
/// Output error (linear and nonlinear) plots the simulated output; filter error the filter's
/// one-step prediction (so its residual is the innovation). FTR, without a time-domain fit,
/// gives only `estimates`; a method with no parameters, nothing.
pub fn fit_figures(
    loaded: &LoadedIdent,
    est: &Estimates,
) -> Result<Vec<crate::OutputFile>, ReportError> {
    let records: Vec<FitRecord<'_>> = loaded
        .manoeuvres
        .iter()
        .map(|m| FitRecord {
            name: &m.name,
            t_s: &m.t_s,
            dt_s: m.dt_s(),
        })
        .collect();
    fit_figures_of(&records, est)
}

/// One record of [`fit_figures_of`]: its name (the plots label its last path component), its
/// sample times and its sample interval.
#[derive(Debug, Clone, Copy)]
pub struct FitRecord<'a> {
    /// The record's name (a file path for `identify`, the case's name for `run`).
    pub name: &'a str,
    /// Sample times, s.
    pub t_s: &'a [f64],
    /// Sample interval, s.
    pub dt_s: f64,
}

/// [`fit_figures`] for the records an estimate was made from, stacked in order (the
/// estimate's residuals have their total length; equations whose samples are not these are
/// left out): what `aeroid run --out` writes into each case folder.
pub fn fit_figures_of(
    records: &[FitRecord<'_>],
    est: &Estimates,
) -> Result<Vec<crate::OutputFile>, ReportError> {
    use crate::plot::{Band, Figure, Panel, Series};
    use std::fmt::Write as _;
    let total: usize = records.iter().map(|m| m.t_s.len()).sum();
    let segments: Vec<usize> = records.iter().map(|m| m.t_s.len()).collect();
    let dt = records.first().map(|m| m.dt_s).unwrap_or(f64::NAN);
    let same_dt =
        dt.is_finite() && dt > 0.0 && records.iter().all(|m| (m.dt_s - dt).abs() <= 1e-6 * dt);
    let mut out = Vec::new();
    for fit in fit_series(est, total) {
        let stem = file_stem(fit.equation);
        let residual: Vec<f64> = fit
            .measured
            .iter()
            .zip(&fit.model)
            .map(|(z, y)| z - y)
            .collect();
        let mut fig = Figure::new(format!(
            "equation {} (output {}): fit, R^2 = {:.4}",
            fit.equation, fit.output, fit.r_squared
        ));
        let mut csv = String::from("manoeuvre,t_s,measured,model,residual\n");
        let mut start = 0;
        for m in records {
            let n = m.t_s.len();
            let range = start..start + n;
            let label = short_name(m.name).to_string();
            for (i, k) in range.clone().enumerate() {
                csv.push_str(&label.replace([',', '"', '\n'], "_"));
                csv.push(',');
                csv_num(&mut csv, m.t_s[i]);
                for v in [fit.measured[k], fit.model[k], residual[k]] {
                    csv.push(',');
                    csv_num(&mut csv, v);
                }
                csv.push('\n');
            }
            fig = fig
                .panel(
                    Panel::new(
                        format!("{label}: output and model"),
                        "t / s",
                        format!("{} (SI)", fit.output),
                    )
                    .series(Series::solid(
                        "measured",
                        m.t_s,
                        &fit.measured[range.clone()],
                    ))
                    .series(Series::dashed(
                        fit.model_label,
                        m.t_s,
                        &fit.model[range.clone()],
                    )),
                )
                .panel(
                    Panel::new(format!("{label}: residual"), "t / s", "residual (SI)")
                        .series(Series::solid("residual", m.t_s, &residual[range])),
                );
            start += n;
        }
        out.push(crate::OutputFile::svg(format!("fit-{stem}.svg"), &fig)?);
        out.push(crate::OutputFile::new(format!("fit-{stem}.csv"), csv));

        let lags = acf_lags(&segments);
        let acf = residual_autocorrelation(&residual, &segments, lags);
        let band = whiteness_band(total);
        let x: Vec<f64> = (0..=lags)
            .map(|k| if same_dt { k as f64 * dt } else { k as f64 })
            .collect();
        let lower = vec![-band; x.len()];
        let upper = vec![band; x.len()];
        let mut csv = String::from("lag,lag_s,autocorrelation,band\n");
        for (k, r) in acf.iter().enumerate() {
            let _ = write!(csv, "{k},");
            if same_dt {
                csv_num(&mut csv, k as f64 * dt);
            }
            csv.push(',');
            csv_num(&mut csv, *r);
            csv.push(',');
            csv_num(&mut csv, band);
            csv.push('\n');
        }
        let outside = acf.iter().skip(1).filter(|r| r.abs() > band).count();
        let fig = Figure::new(format!(
            "equation {}: residual autocorrelation ({outside} of {lags} lags outside ±{band:.3})",
            fit.equation
        ))
        .panel(
            Panel::new(
                format!("residual of {} ({total} samples)", fit.output),
                if same_dt { "lag / s" } else { "lag / samples" },
                "autocorrelation",
            )
            .band(Band::new(
                format!("±1.96/sqrt(N) = ±{band:.3}"),
                &x,
                &lower,
                &upper,
            ))
            .series(Series::solid("autocorrelation", &x, &acf)),
        )
        .size(960, 360);
        out.push(crate::OutputFile::svg(
            format!("residual-acf-{stem}.svg"),
            &fig,
        )?);
        out.push(crate::OutputFile::new(
            format!("residual-acf-{stem}.csv"),
            csv,
        ));
    }
    if let Some(files) = estimates_figure(est)? {
        out.extend(files);
    }
    Ok(out)
}

/// The parameter of `name` in the equation of `eq`: the equation's own parameters are named
/// `EQ_term`.
fn in_equation(eq: &str, name: &str) -> bool {
    name.strip_prefix(eq)
        .is_some_and(|rest| rest.starts_with('_'))
}

/// `estimates.svg` and `estimates.csv` (see [`fit_figures`]); `None` with no parameters.
fn estimates_figure(est: &Estimates) -> Result<Option<[crate::OutputFile; 2]>, ReportError> {
    use crate::plot::{Figure, Panel, Series};
    if est.parameters.is_empty() {
        return Ok(None);
    }
    let mut csv = String::from(
        "parameter,unit,estimate,std_error,std_error_colored,normalised_lower,normalised_upper\n",
    );
    // Group the parameters by equation (in the model's order); the rest in one panel.
    let mut groups: Vec<(String, Vec<&ident_ls::Parameter>)> = Vec::new();
    for p in &est.parameters {
        let eq = est
            .equations
            .iter()
            .find(|e| in_equation(&e.name, &p.name))
            .map_or("other parameters", |e| e.name.as_str());
        match groups.iter_mut().find(|(g, _)| g == eq) {
            Some((_, v)) => v.push(p),
            None => groups.push((eq.to_string(), vec![p])),
        }
    }
    struct Data {
        title: String,
        names: Vec<String>,
        mark_x: Vec<f64>,
        mark_y: Vec<f64>,
        bar_x: Vec<f64>,
        bar_y: Vec<f64>,
        zero_x: Vec<f64>,
        zero_y: Vec<f64>,
    }
    let mut data = Vec::new();
    for (eq, params) in &groups {
        let mut d = Data {
            title: if eq == "other parameters" {
                eq.clone()
            } else {
                format!("equation {eq}")
            },
            names: Vec::new(),
            mark_x: Vec::new(),
            mark_y: Vec::new(),
            bar_x: Vec::new(),
            bar_y: Vec::new(),
            zero_x: vec![-0.5, params.len() as f64 - 0.5],
            zero_y: vec![0.0, 0.0],
        };
        for (i, p) in params.iter().enumerate() {
            let x = i as f64;
            let mag = p.estimate.abs();
            let sign = if mag == 0.0 {
                0.0
            } else if p.estimate < 0.0 {
                -1.0
            } else {
                1.0
            };
            let bar = (!p.fixed && mag > 0.0 && p.std_error_colored.is_finite())
                .then(|| 2.0 * p.std_error_colored / mag);
            d.names.push(if p.fixed {
                format!("{} (fixed)", p.name)
            } else {
                p.name.clone()
            });
            // A short horizontal mark at the normalised estimate, the bar through it.
            d.mark_x.extend([x - 0.2, x + 0.2, f64::NAN]);
            d.mark_y.extend([sign, sign, f64::NAN]);
            if let Some(b) = bar {
                d.bar_x.extend([x, x, f64::NAN]);
                d.bar_y.extend([sign - b, sign + b, f64::NAN]);
            }
            let _ = std::fmt::Write::write_fmt(
                &mut csv,
                format_args!("{},{},", p.name, est.parameter_unit(&p.name)),
            );
            csv_num(&mut csv, p.estimate);
            csv.push(',');
            if !p.fixed {
                csv_num(&mut csv, p.std_error);
            }
            csv.push(',');
            if !p.fixed {
                csv_num(&mut csv, p.std_error_colored);
            }
            csv.push(',');
            if let Some(b) = bar {
                csv_num(&mut csv, sign - b);
                csv.push(',');
                csv_num(&mut csv, sign + b);
            } else {
                csv.push(',');
            }
            csv.push('\n');
        }
        data.push(d);
    }
    let mut fig = Figure::new("estimates / |estimate| with ±2 std error (coloured)");
    for d in &data {
        fig = fig.panel(
            Panel::new(&d.title, "parameter", "estimate / |estimate|")
                .categories(d.names.iter().cloned())
                .series(Series::dashed(
                    "zero (a bar across it: not significant)",
                    &d.zero_x,
                    &d.zero_y,
                ))
                .series(Series::solid(
                    "±2 std error (coloured) / |estimate|",
                    &d.bar_x,
                    &d.bar_y,
                ))
                .series(Series::solid("estimate / |estimate|", &d.mark_x, &d.mark_y)),
        );
    }
    let fig = fig.size(960, 300);
    Ok(Some([
        crate::OutputFile::svg("estimates.svg", &fig)?,
        crate::OutputFile::new("estimates.csv", csv),
    ]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence in [-0.5, 0.5) (xorshift).
    fn noise(n: usize, mut state: u64) -> Vec<f64> {
        (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    #[test]
    fn white_residuals_stay_in_the_whiteness_band_and_coloured_ones_leave_it() {
        let n = 4000;
        let white = noise(n, 0x9e37_79b9_7f4a_7c15);
        let acf = residual_autocorrelation(&white, &[n], 50);
        assert_eq!(acf.len(), 51);
        assert!((acf[0] - 1.0).abs() < 1e-12);
        let band = whiteness_band(n);
        let outside = acf[1..].iter().filter(|r| r.abs() > band).count();
        assert!(outside <= 6, "{outside} of 50 lags outside ±{band}");
        // A first-order filtered residual: r(1) near its pole 0.9.
        let mut coloured = vec![0.0; n];
        for k in 1..n {
            coloured[k] = 0.9 * coloured[k - 1] + white[k];
        }
        let acf = residual_autocorrelation(&coloured, &[n], 50);
        assert!((acf[1] - 0.9).abs() < 0.05, "{}", acf[1]);
        assert!(acf[1..10].iter().all(|r| *r > band));
    }

    #[test]
    fn the_autocorrelation_never_pairs_samples_of_different_records_and_ignores_the_mean() {
        // Two records, each a constant of its own plus a step at the joint: within each
        // record the centred residual is constant, so every lag that stays in a record
        // correlates fully, and lags that would cross the joint add nothing.
        let mut e = vec![1.0; 100];
        e.extend(vec![-1.0; 100]);
        let split = residual_autocorrelation(&e, &[100, 100], 10);
        let joined = residual_autocorrelation(&e, &[200], 10);
        for k in 1..=10 {
            assert!((split[k] - (100 - k) as f64 / 100.0).abs() < 1e-12, "{k}");
            assert!(
                (joined[k] - (200 - 3 * k) as f64 / 200.0).abs() < 1e-12,
                "{k}"
            );
        }
        // A constant residual has no autocorrelation to show.
        assert_eq!(residual_autocorrelation(&[3.0; 50], &[50], 5), vec![0.0; 6]);
        assert!((whiteness_band(400) - 0.098).abs() < 1e-12);
    }

    #[test]
    fn acf_lags_are_a_quarter_of_the_shortest_record_within_bounds() {
        assert_eq!(acf_lags(&[400, 1000]), 100);
        assert_eq!(acf_lags(&[100_000]), MAX_ACF_LAG);
        assert_eq!(acf_lags(&[3]), 1);
        assert_eq!(acf_lags(&[1]), 0);
    }
}
