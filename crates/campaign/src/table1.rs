//! The reproduction of the paper's Table 1 (Zhao et al. 2013): the twelve sweeps of
//! `configs/campaigns/table1.toml`, each flown with several noise seeds, and the relative
//! errors of the five derivatives of the table against the linearisation, summarised over
//! the seeds as mean, standard deviation and root mean square; then the paper's five
//! conclusions evaluated on those numbers (rows compared by the worst RMS of the five
//! parameters unless a conclusion names one).
//!
//! Nothing is tuned to make a conclusion hold: a conclusion that does not hold in our model
//! is reported as such (`holds: false`), with its evidence.

use crate::error::{failed, Result};
use crate::method::Method;
use crate::paper::{Paper, TABLE1_PARAMS};
use crate::plan::Plan;
use crate::run::{run_plan, CaseSummary, Report, RunOptions, Silent};
use serde::Serialize;
use std::collections::BTreeMap;

/// Mean, standard deviation and RMS of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub std: f64,
    /// Root mean square.
    pub rms: f64,
}

/// Statistics of `v` (None when empty).
pub fn stats(v: &[f64]) -> Option<Stats> {
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    Some(Stats { mean, std, rms })
}

/// Cases grouped by name (campaign order), with their seeds.
pub fn group(report: &Report) -> Vec<(&str, Vec<&CaseSummary>)> {
    let mut out: Vec<(&str, Vec<&CaseSummary>)> = Vec::new();
    for c in &report.cases {
        match out.iter_mut().find(|(n, _)| *n == c.name) {
            Some((_, v)) => v.push(c),
            None => out.push((&c.name, vec![c])),
        }
    }
    out
}

/// Relative-error statistics of one parameter over the seeds of a case.
pub fn param_stats(cases: &[&CaseSummary], param: &str) -> Option<Stats> {
    let v: Vec<f64> = cases
        .iter()
        .filter_map(|c| c.parameters.get(param).and_then(|p| p.relative_error_pct))
        .collect();
    stats(&v)
}

/// One row of the reproduced table: the paper's relative errors and ours.
#[derive(Debug, Clone, Serialize)]
pub struct RowJson {
    /// The case (row) name.
    pub name: String,
    /// `fbw-sweep` or `multisine` for the rows beyond the paper's twelve
    /// ([`reproduce`]); absent for the paper's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extra: Option<&'static str>,
    /// The paper's relative error per parameter, % (empty for the extra rows).
    pub paper_pct: BTreeMap<String, f64>,
    /// Ours over the seeds, %.
    pub ours_pct: BTreeMap<String, Stats>,
    /// The predicted standard deviation of the relative error, %, for the campaign's own
    /// estimator: the first-order scatter of equation error from the sensor noise on the
    /// row's noise-free flight (`pipeline::predicted_scatter`), beside `ours_pct[..].std`,
    /// the Monte Carlo scatter. Empty for methods other than `ls`.
    pub predicted_std_pct: BTreeMap<String, f64>,
    /// The Cramér-Rao bound of the relative error, %: output error on alpha and q of the
    /// linear closed loop for this row's input and the campaign's alpha and q noise
    /// (`spectral::accuracy::predict`), the best any unbiased estimator could do.
    pub bound_std_pct: BTreeMap<String, f64>,
    /// The relative error of the estimate from the row's noise-free flight, %: the error of
    /// the model and the method alone; `ours_pct[..].mean` minus this is the bias the noise
    /// itself causes (second order: errors in variables, noise fed back by the law). Empty
    /// for methods other than `ls`.
    pub noise_free_pct: BTreeMap<String, f64>,
    /// The predicted mean relative error, %: the noise-free flight's plus the second-order
    /// bias from the noise in the regressors (`ident_ls::scatter`), beside
    /// `ours_pct[..].mean`. Empty for methods other than `ls`.
    pub predicted_mean_pct: BTreeMap<String, f64>,
    /// Why the row has no prediction, when `predicted_scatter` failed on its noise-free
    /// flight (the prediction columns are then empty; the Monte Carlo is unaffected).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prediction_error: Option<String>,
}

/// One of the paper's conclusions, evaluated on our numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Conclusion {
    /// `1` to `5` as numbered in [`STATEMENTS`], and `1-fbw`, conclusion 1 restated for the
    /// closed-loop band ([`statement`]).
    pub id: String,
    /// Whether it holds in our model.
    pub holds: bool,
    /// Whether `cargo xtask table1` requires it (exit status 1 when a required one fails).
    pub required: bool,
    /// The numbers it was decided on.
    pub evidence: String,
}

/// The reproduced Table 1 (the JSON of `cargo xtask table1 --json`).
#[derive(Debug, Clone, Serialize)]
pub struct Table1Json {
    /// Campaign name.
    pub campaign: String,
    /// Identification method.
    pub method: Method,
    /// Noise seeds per row.
    pub seeds: u64,
    /// The rows, in the paper's order.
    pub rows: Vec<RowJson>,
    /// The five conclusions.
    pub conclusions: Vec<Conclusion>,
}

impl Table1Json {
    /// True when every required conclusion holds.
    pub fn required_hold(&self) -> bool {
        self.conclusions.iter().all(|c| c.holds || !c.required)
    }
}

/// Worst (largest) RMS relative error over the five parameters of a row.
pub fn worst(row: &BTreeMap<String, Stats>) -> (f64, String) {
    TABLE1_PARAMS
        .iter()
        .filter_map(|p| row.get(*p).map(|s| (s.rms, p.to_string())))
        .fold((f64::NEG_INFINITY, String::new()), |a, b| {
            if b.0 > a.0 {
                b
            } else {
                a
            }
        })
}

/// Evaluates the paper's five conclusions on the rows (in the paper's order).
pub fn conclusions(rows: &[RowJson]) -> Vec<Conclusion> {
    let r = |i: usize| &rows[i - 1].ours_pct;
    let w = |i: usize| worst(r(i));
    let fmt = |i: usize| {
        let (v, p) = w(i);
        format!("row {i} worst RMS {v:.2} % ({p})")
    };
    let mut out = Vec::new();
    // (1) inside the designed band accurate, outside worse: rows 1 and 12 against row 2
    let holds1 = w(2).0 < w(1).0 && w(2).0 < w(12).0;
    out.push(Conclusion {
        id: "1".into(),
        holds: holds1,
        required: false,
        evidence: format!("{}; {}; {}", fmt(2), fmt(1), fmt(12)),
    });
    // (2) high-to-low better than low-to-high, Z_de above all: row 10 against 11
    let zde = |i: usize| r(i).get("Z_de").map(|s| s.rms).unwrap_or(f64::NAN);
    let holds2 = w(10).0 < w(11).0 && zde(10) < zde(11);
    out.push(Conclusion {
        id: "2".into(),
        holds: holds2,
        required: true,
        evidence: format!(
            "{}; {}; Z_de RMS row 10 {:.2} % vs row 11 {:.2} %",
            fmt(10),
            fmt(11),
            zde(10),
            zde(11)
        ),
    });
    // (3) larger amplitude better: row 2 (20 deg) against row 9 (5 deg)
    out.push(Conclusion {
        id: "3".into(),
        holds: w(2).0 < w(9).0,
        required: true,
        evidence: format!("{}; {}", fmt(2), fmt(9)),
    });
    // (4) a sweep shorter than ~3 s worse: row 5 (1 s) against row 6 (3 s)
    out.push(Conclusion {
        id: "4".into(),
        holds: w(6).0 < w(5).0,
        required: true,
        evidence: format!("{}; {}", fmt(6), fmt(5)),
    });
    // (5) a record shorter than the phugoid period worse: row 8 (6 s) against row 7 (11 s)
    out.push(Conclusion {
        id: "5".into(),
        holds: w(7).0 < w(8).0,
        required: true,
        evidence: format!("{}; {}", fmt(7), fmt(8)),
    });
    // (multisine) beyond the paper, not required: the multisine over the closed-loop band at
    // row 2's alpha excursion is at least as accurate as the better of rows 1 and 2.
    if let Some(k) = rows.iter().position(|r| r.extra == Some("multisine-alpha")) {
        let (v, p) = worst(&rows[k].ours_pct);
        let better = w(1).0.min(w(2).0);
        out.push(Conclusion {
            id: "multisine".into(),
            holds: v <= better,
            required: false,
            evidence: format!(
                "multisine at row 2's alpha excursion worst RMS {v:.2} % ({p}); {}; {}",
                fmt(1),
                fmt(2)
            ),
        });
    }
    // (1-fbw) the sweep over the closed-loop band at least as good as the better of rows 1
    // and 2, within 10 %
    if let Some(k) = rows.iter().position(|r| r.extra == Some("fbw-sweep")) {
        let (v, p) = worst(&rows[k].ours_pct);
        let better = w(1).0.min(w(2).0);
        out.push(Conclusion {
            id: "1-fbw".into(),
            holds: v <= 1.1 * better,
            required: true,
            evidence: format!(
                "closed-loop-band sweep worst RMS {v:.2} % ({p}); 1.1 x the better of rows 1 and 2: {:.2} %; {}; {}",
                1.1 * better,
                fmt(1),
                fmt(2)
            ),
        });
    }
    out
}

/// The statement of conclusion `id` (`1` to `5`, `1-fbw`).
pub fn statement(id: &str) -> &'static str {
    match id {
        "multisine" => "beyond the paper: the optimised multisine over the closed-loop band, at the alpha excursion of row 2's sweep, is at least as accurate as the better of rows 1 and 2",
        "1-fbw" => "conclusion 1 with the band from the closed loop: the sweep over the closed-loop band (eq. 14 on the closed-loop short period) is at least as accurate as the better of rows 1 and 2, within 10 %",
        _ => id
            .parse::<usize>()
            .ok()
            .and_then(|i| STATEMENTS.get(i.wrapping_sub(1)))
            .copied()
            .unwrap_or("unknown conclusion"),
    }
}

/// The paper's conclusions, as [`Conclusion::id`] numbers them (index `id - 1`).
pub const STATEMENTS: [&str; 5] = [
    "inside the designed band the result is accurate, outside it degrades (rows 1 and 12 against row 2)",
    "high-to-low sweeps are more accurate than low-to-high, Z_de above all (row 10 against row 11)",
    "in the linear range a larger amplitude is better (row 2 against row 9)",
    "a sweep shorter than about 3 s is worse (row 5 against row 6)",
    "a record shorter than the phugoid period is worse (row 8 against row 7)",
];

/// Runs the Table 1 campaign with `seeds` noise seeds per row (no validation) and builds the
/// table; also returns the run's report (its reference values and failed cases).
pub fn reproduce(
    plan: &Plan,
    paper: &Paper,
    seeds: u64,
    method: Option<Method>,
) -> Result<(Table1Json, Report)> {
    if plan.cases.len() != paper.table1.row.len() {
        return Err(failed(format!(
            "the campaign has {} cases, the paper's Table 1 {} rows",
            plan.cases.len(),
            paper.table1.row.len()
        )));
    }
    let opts = RunOptions {
        seeds,
        method,
        validate: false,
        keep_traces: false,
    };
    let (report, reference) = run_plan(plan, &opts, &Silent)?;
    let dt = plan.dt_s();
    let noise = [
        plan.noise.std[aero_model::Channel::Alpha as usize],
        plan.noise.std[aero_model::Channel::Q as usize],
    ];
    let bound = |c: &crate::plan::CasePlan| -> BTreeMap<String, f64> {
        let mut u = vec![0.0; c.samples];
        c.excitation.sample_into(plan.sample_rate_hz, &mut u);
        let tau_s = plan.aircraft.actuator.time_constant_s;
        spectral::accuracy::predict(&reference.linear, &plan.law, tau_s, &u, dt, noise)
            .map(|p| p.relative_std_error_pct.into_iter().collect())
            .unwrap_or_default()
    };
    let equation_error = method.unwrap_or(plan.method) == Method::Ls;
    // Relative to the parameter's reference value, as the Monte Carlo's relative errors.
    // (std %, noise-free error %), relative to the parameter's reference value as the
    // Monte Carlo's relative errors are.
    type Pct = BTreeMap<String, f64>;
    let predicted =
        |c: &crate::plan::CasePlan, cs: &[&CaseSummary]| -> (Pct, Pct, Pct, Option<String>) {
            if !equation_error {
                return Default::default();
            }
            let pr = match crate::pipeline::predicted_scatter(plan, &reference, c) {
                Ok(pr) => pr,
                Err(e) => return (Pct::new(), Pct::new(), Pct::new(), Some(e.to_string())),
            };
            let mut out: (Pct, Pct, Pct, Option<String>) = Default::default();
            for p in TABLE1_PARAMS {
                let (Some(reference), Some(x)) = (
                    cs.first()
                        .and_then(|c| c.parameters.get(p))
                        .and_then(|q| q.reference),
                    pr.get(p),
                ) else {
                    continue;
                };
                out.0
                    .insert(p.to_string(), 100.0 * x.std_error / reference.abs());
                out.1.insert(
                    p.to_string(),
                    100.0 * (x.noise_free - reference) / reference,
                );
                out.2.insert(
                    p.to_string(),
                    100.0 * (x.noise_free + x.bias - reference) / reference,
                );
            }
            out
        };
    let mut rows = Vec::new();
    for (i, (name, cs)) in group(&report).iter().enumerate() {
        let pr = &paper.table1.row[i];
        let paper_pct = TABLE1_PARAMS
            .iter()
            .zip(&pr.relative_error_pct)
            .map(|(p, v)| (p.to_string(), *v))
            .collect();
        let (predicted_std, noise_free_pct, predicted_mean_pct, prediction_error) =
            predicted(&plan.cases[i], cs);
        rows.push(RowJson {
            name: name.to_string(),
            extra: None,
            paper_pct,
            ours_pct: ours(cs),
            predicted_std_pct: predicted_std,
            bound_std_pct: bound(&plan.cases[i]),
            noise_free_pct,
            predicted_mean_pct,
            prediction_error,
        });
    }
    // Beyond the paper: the closed-loop-band sweep and a multisine over that band, at row
    // 2's loaded amplitude, duration and record.
    if let Some(extra) = extra_plan(plan)? {
        let (ext, _) = run_plan(&extra, &opts, &Silent)?;
        for ((name, cs), (case, kind)) in group(&ext).iter().zip(extra.cases.iter().zip([
            "fbw-sweep",
            "multisine",
            "multisine-alpha",
        ])) {
            let (predicted_std, noise_free_pct, predicted_mean_pct, prediction_error) =
                predicted(case, cs);
            rows.push(RowJson {
                name: name.to_string(),
                extra: Some(kind),
                paper_pct: BTreeMap::new(),
                ours_pct: ours(cs),
                predicted_std_pct: predicted_std,
                bound_std_pct: bound(case),
                noise_free_pct,
                predicted_mean_pct,
                prediction_error,
            });
        }
    }
    let conclusions = conclusions(&rows);
    let table = Table1Json {
        campaign: plan.name.clone(),
        method: method.unwrap_or(plan.method),
        seeds,
        rows,
        conclusions,
    };
    Ok((table, report))
}

/// Relative-error statistics of the Table 1 parameters over the seeds of a case.
fn ours(cs: &[&CaseSummary]) -> BTreeMap<String, Stats> {
    let mut out = BTreeMap::new();
    for p in TABLE1_PARAMS {
        if let Some(s) = param_stats(cs, p) {
            out.insert(p.to_string(), s);
        }
    }
    out
}

/// The campaign with the two extra cases instead of the paper's: a sweep over the band the
/// design finds for the closed loop (`spectral::Design::closed_loop_band`) and a multisine
/// over the same band, both at row 2's loaded amplitude over row 2's duration and record.
/// `None` when the design finds no closed-loop band.
pub fn extra_plan(plan: &Plan) -> Result<Option<Plan>> {
    let design = crate::pipeline::design(plan)?;
    let Some(band) = design.closed_loop_band else {
        return Ok(None);
    };
    let row2 = &plan.cases[1];
    let (amplitude, duration_s) = match row2.excitation {
        excitation::Excitation::Sweep {
            amplitude,
            duration_s,
            ..
        } => (amplitude, duration_s),
        _ => return Ok(None),
    };
    let (hi, lo) = (band.start_rad_s, band.end_rad_s);
    let mut extra = plan.clone();
    extra.cases = vec![
        crate::plan::CasePlan {
            id: "fbw-sweep".into(),
            name: format!(
                "closed-loop band sweep {hi:.2}-{lo:.2} rad/s, {:.0} deg",
                amplitude.to_degrees()
            ),
            record_s: row2.record_s,
            samples: row2.samples,
            excitation: excitation::Excitation::Sweep {
                amplitude,
                start_s: 0.0,
                start_rad_s: hi,
                end_rad_s: lo,
                duration_s,
                schedule: excitation::Schedule::Linear,
            },
        },
        crate::plan::CasePlan {
            id: "multisine".into(),
            name: format!(
                "closed-loop band multisine {lo:.2}-{hi:.2} rad/s, {:.0} deg peak",
                amplitude.to_degrees()
            ),
            record_s: row2.record_s,
            samples: row2.samples,
            excitation: excitation::Excitation::Multisine {
                amplitude,
                start_s: 0.0,
                low_rad_s: lo,
                high_rad_s: hi,
                duration_s,
            },
        },
    ];
    // The multisine again, its amplitude scaled so that its noise-free flight reaches row
    // 2's peak alpha excursion (the budget the issue compares inputs at): two secant steps
    // on the loaded amplitude, the response being close to linear in it.
    let r = crate::pipeline::reference_without_tests(plan)?;
    let target = crate::pipeline::alpha_excursion_rad(plan, &r, row2)?;
    let mut ms = extra.cases[1].clone();
    let mut a = amplitude;
    for _ in 0..2 {
        let got = crate::pipeline::alpha_excursion_rad(plan, &r, &ms)?;
        if got.is_nan() || got <= 0.0 {
            break;
        }
        a *= target / got;
        if let excitation::Excitation::Multisine { amplitude, .. } = &mut ms.excitation {
            *amplitude = a;
        }
    }
    ms.id = "multisine-alpha".into();
    ms.name = format!(
        "closed-loop band multisine {lo:.2}-{hi:.2} rad/s, {:.1} deg peak (row 2's {:.2} deg of alpha)",
        a.to_degrees(),
        target.to_degrees()
    );
    extra.cases.push(ms);
    Ok(Some(extra))
}

/// The cases whose identification or model assembly failed, as `NAME seed N: diagnosis`.
pub fn failures(report: &Report) -> Vec<String> {
    report
        .cases
        .iter()
        .filter_map(|c| {
            c.error
                .as_ref()
                .map(|e| format!("{} seed {}: {e}", c.name, c.seed))
        })
        .collect()
}

/// Runs the Table 1 campaign once per method ([`Method::ALL`]), for the side-by-side table of
/// every method.
pub fn every_method(plan: &Plan, seeds: u64) -> Result<Vec<(Method, Report)>> {
    let mut per_method = Vec::new();
    for m in Method::ALL {
        let opts = RunOptions {
            seeds,
            method: Some(m),
            validate: false,
            keep_traces: false,
        };
        let (report, _) = run_plan(plan, &opts, &Silent)?;
        per_method.push((m, report));
    }
    Ok(per_method)
}

/// Rows of Table 1 inside the designed band (omega_high in omega_sp..3 omega_sp, down to
/// omega_p, a record of at least one phugoid period): 1.50-0.15 rad/s, 50 s records.
pub const IN_BAND_ROWS: [usize; 3] = [2, 3, 9];

/// Fraction of (seed, parameter) pairs whose 95 % interval `estimate +- 1.96 se` holds the
/// reference, with the ordinary and the coloured standard errors.
pub fn coverage(cases: &[&CaseSummary]) -> (f64, f64, usize) {
    let (mut n, mut ord, mut col) = (0usize, 0usize, 0usize);
    for c in cases {
        for p in TABLE1_PARAMS {
            if let Some(v) = c.parameters.get(p) {
                if let Some(r) = v.reference {
                    n += 1;
                    if (v.estimate - r).abs() <= 1.96 * v.std_error {
                        ord += 1;
                    }
                    if (v.estimate - r).abs() <= 1.96 * v.std_error_colored {
                        col += 1;
                    }
                }
            }
        }
    }
    let f = |k: usize| if n > 0 { k as f64 / n as f64 } else { f64::NAN };
    (f(ord), f(col), n)
}
