//! Result types of a validation and their Table 2 rendering (text and Markdown).

use crate::fit::SinusoidFit;
use aero_model::ModeSummary;

/// One objective-test comparison (one row of Table 2).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Check {
    /// `"phugoid"` or `"short period"`.
    pub subject: String,
    /// `"period"`, `"time to half amplitude"` (or `"time to double amplitude"`),
    /// `"damping ratio"`, `"pitch angle"`, `"pitch rate"`, `"normal acceleration"`.
    pub quantity: String,
    /// Reference value, in `value_unit` (for the largest-difference checks: the reference at
    /// the instant of the largest difference).
    pub reference: f64,
    /// Model value, in `value_unit` (at the same instant for the largest-difference checks);
    /// `None` when the model has no such quantity (a phugoid response that does not
    /// oscillate has no period): the row then fails.
    pub model: Option<f64>,
    /// The error compared with the tolerance, in `unit`: percent of the reference for the
    /// period and the amplitude time, absolute difference otherwise (largest over the window
    /// for the short-period checks); `None` with `model`.
    pub error: Option<f64>,
    /// Unit of `error` and `tolerance` (`"%"`, `""`, `"deg"`, `"deg/s"`, `"g"`).
    pub unit: String,
    /// Unit of `reference` and `model` (`"s"`, `""`, `"deg"`, `"deg/s"`, `"g"`).
    pub value_unit: String,
    /// The tolerance (half-width of the band), in `unit`.
    pub tolerance: f64,
    /// This row's own result: `error <= tolerance`.
    pub passed: bool,
    /// For a row with an alternative (amplitude time OR damping ratio; pitch angle OR pitch
    /// rate): the quantity that decided the pair, i.e. the one with the smaller
    /// `error / tolerance` (the less restrictive, as Part 60 allows). The pair passes when
    /// that quantity passes. `None` for rows without an alternative.
    pub decided_by: Option<String>,
}

/// A reference/model overlay for plotting (Fig. 10 style), with its tolerance band.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Trace {
    /// What is shown (`"short period pitch rate"`).
    pub name: String,
    /// Unit of `reference`, `model` and `tolerance`.
    pub unit: String,
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Reference time history (deviation from the reference point).
    pub reference: Vec<f64>,
    /// Model time history (deviation from the reference point).
    pub model: Vec<f64>,
    /// Half-width of the band around the reference (0 when the quantity has no band, as for
    /// the phugoid airspeed whose tolerances apply to derived quantities).
    pub tolerance: f64,
}

/// Statistics of one channel of a measured-data validation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ChannelStats {
    /// Channel name (`"pitch angle"`, `"pitch rate"`, `"normal acceleration"`,
    /// `"angle of attack"`, `"airspeed"`).
    pub channel: String,
    /// Unit of the band, the exceedance and the RMS error.
    pub unit: String,
    /// The band half-width used for this channel.
    pub tolerance: f64,
    /// Largest amount by which `|model - reference|` exceeds the band (0 when always inside).
    pub max_exceedance: f64,
    /// Fraction of the samples outside the band (0..1).
    pub fraction_out_of_band: f64,
    /// Theil's inequality coefficient `rms(m - r) / (rms(m) + rms(r))` of the deviations
    /// (0: perfect, 1: no agreement); 0 when both are identically zero.
    pub theil_u: f64,
    /// RMS of `model - reference`.
    pub rms_error: f64,
}

/// The phugoid measurements and their eigenvalue cross-check.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct PhugoidCrossCheck {
    /// Start of the fitted free response, s.
    pub fit_start_s: f64,
    /// Damped-sinusoid fit of the reference airspeed deviation.
    pub reference_fit: SinusoidFit,
    /// Damped-sinusoid fit of the model airspeed deviation; `None` when the model's free
    /// response does not oscillate (its phugoid checks then fail, and a note says why).
    pub model_fit: Option<SinusoidFit>,
    /// Phugoid of the linearisation of the reference (virtual flight test only).
    pub reference_eigen: Option<ModeSummary>,
    /// Phugoid from the eigenvalues of the model's `A`.
    pub model_eigen: Option<ModeSummary>,
}

/// The outcome of a validation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Validation {
    /// Name of the tolerance set.
    pub tolerances: String,
    /// True when every test passes (period; amplitude time OR damping ratio; pitch angle OR
    /// pitch rate; normal acceleration). The phugoid tests count only when they were run.
    pub passed: bool,
    /// The rows of Table 2.
    pub checks: Vec<Check>,
    /// Overlays for plotting (not serialised).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub traces: Vec<Trace>,
    /// Measured-data validation: per-channel statistics (empty for a virtual flight test).
    pub channels: Vec<ChannelStats>,
    /// Notes: skipped tests and why, clipped windows, reference point of a record.
    pub notes: Vec<String>,
    /// Phugoid fits and eigenvalue cross-check (`None` when the phugoid tests were skipped).
    pub phugoid: Option<PhugoidCrossCheck>,
}

fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 100.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.3}")
    } else if a >= 1e-3 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// A value the model may not have (the period of a response that does not oscillate).
fn opt_with_unit(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "none".into(), |v| with_unit(v, unit))
}

fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        fmt_num(v)
    } else {
        format!("{} {unit}", fmt_num(v))
    }
}

struct Row {
    cells: [String; 8],
}

impl Validation {
    fn rows(&self) -> Vec<Row> {
        self.checks
            .iter()
            .map(|c| {
                let decided = match &c.decided_by {
                    None => String::new(),
                    Some(q) => {
                        let pair_passed = self
                            .checks
                            .iter()
                            .find(|o| o.subject == c.subject && &o.quantity == q)
                            .is_some_and(|o| o.passed);
                        format!(
                            "{q} (pair {})",
                            if pair_passed { "passes" } else { "fails" }
                        )
                    }
                };
                Row {
                    cells: [
                        c.subject.clone(),
                        c.quantity.clone(),
                        if c.unit.is_empty() {
                            format!("+-{}", c.tolerance)
                        } else {
                            format!("+-{} {}", c.tolerance, c.unit)
                        },
                        opt_with_unit(c.error, &c.unit),
                        if c.passed {
                            "pass".into()
                        } else {
                            "FAIL".into()
                        },
                        decided,
                        with_unit(c.reference, &c.value_unit),
                        opt_with_unit(c.model, &c.value_unit),
                    ],
                }
            })
            .collect()
    }

    fn summary_line(&self) -> String {
        format!(
            "Validation against {} tolerances: {}",
            self.tolerances,
            if self.passed { "PASSED" } else { "FAILED" }
        )
    }

    fn cross_check_lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(p) = &self.phugoid {
            let f = |name: &str, s: &SinusoidFit| {
                format!(
                    "{name} phugoid fit (airspeed, from t = {:.1} s): period {} s, damping {}, {} {} s, residual rms {} m/s, {:.1} cycles",
                    p.fit_start_s,
                    fmt_num(s.period_s),
                    fmt_num(s.damping_ratio),
                    s.amplitude_change.quantity(),
                    fmt_num(s.amplitude_time_s),
                    fmt_num(s.residual_rms),
                    s.cycles
                )
            };
            out.push(f("reference", &p.reference_fit));
            match &p.model_fit {
                Some(m) => out.push(f("model", m)),
                None => out.push("model phugoid fit: the free response does not oscillate".into()),
            }
            let e = |name: &str, m: &Option<ModeSummary>| {
                m.map(|m| {
                    format!(
                        "{name} phugoid eigenvalues (cross-check): period {}, damping {}",
                        m.period_s
                            .map_or("none (a real pair)".into(), |p| format!("{} s", fmt_num(p))),
                        fmt_num(m.damping_ratio)
                    )
                })
            };
            out.extend(e("reference linearisation", &p.reference_eigen));
            out.extend(e("model", &p.model_eigen));
        }
        for c in &self.channels {
            out.push(format!(
                "channel {} [{}]: band +-{:.4}, max exceedance {}, out of band {:.1} %, Theil U {}, rms error {}",
                c.channel,
                c.unit,
                c.tolerance,
                fmt_num(c.max_exceedance),
                100.0 * c.fraction_out_of_band,
                fmt_num(c.theil_u),
                fmt_num(c.rms_error)
            ));
        }
        out.extend(self.notes.iter().map(|n| format!("note: {n}")));
        out
    }

    /// Table 2 as aligned plain text: subject, quantity, tolerance, actual error, pass/fail,
    /// the deciding alternative, then reference and model values; cross-checks and notes below.
    pub fn render_text(&self) -> String {
        let header = [
            "Subject",
            "Quantity",
            "Tolerance",
            "Actual error",
            "Result",
            "Decided by",
            "Reference",
            "Model",
        ];
        let rows = self.rows();
        let mut width: Vec<usize> = header.iter().map(|h| h.len()).collect();
        for r in &rows {
            for (w, c) in width.iter_mut().zip(&r.cells) {
                *w = (*w).max(c.chars().count());
            }
        }
        let line = |cells: &[String]| {
            let mut s = String::new();
            for (i, c) in cells.iter().enumerate() {
                if i > 0 {
                    s.push_str("  ");
                }
                s.push_str(c);
                if i + 1 < cells.len() {
                    s.push_str(&" ".repeat(width[i] - c.chars().count()));
                }
            }
            s.trim_end().to_string()
        };
        let mut out = String::new();
        out.push_str(&self.summary_line());
        out.push('\n');
        let h: Vec<String> = header.iter().map(|s| s.to_string()).collect();
        out.push_str(&line(&h));
        out.push('\n');
        out.push_str(
            &width
                .iter()
                .map(|w| "-".repeat(*w))
                .collect::<Vec<_>>()
                .join("  "),
        );
        out.push('\n');
        for r in &rows {
            out.push_str(&line(&r.cells));
            out.push('\n');
        }
        for l in self.cross_check_lines() {
            out.push_str(&l);
            out.push('\n');
        }
        out
    }

    /// Table 2 as a Markdown table, with cross-checks and notes as a list below.
    pub fn render_markdown(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!("**{}**\n\n", self.summary_line()));
        out.push_str("| Subject | Quantity | Tolerance | Actual error | Result | Decided by | Reference | Model |\n");
        out.push_str("|---|---|---|---|---|---|---|---|\n");
        for r in self.rows() {
            out.push_str("| ");
            out.push_str(&r.cells.join(" | "));
            out.push_str(" |\n");
        }
        let extra = self.cross_check_lines();
        if !extra.is_empty() {
            out.push('\n');
            for l in extra {
                out.push_str(&format!("- {l}\n"));
            }
        }
        out
    }
}
