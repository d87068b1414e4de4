//! `aeroid design`: the excitation design report (text or JSON) and its figures.
//!
//! [`render`] turns a [`spectral::Design`] into the JSON of the issue (serde, pretty) or a
//! readable text report: modes, the eq. 10-13 `omega_high` table next to the paper's figures
//! (read from `configs/paper/tables.toml`, `[design]`, when that file can be read), the
//! recommendation next to eq. 15, the amplitude search, the signal-type ranking per law, the
//! notes, and the recommended sweep as a pasteable campaign `[[case]]`.
//!
//! [`figures`] renders the figures a reader compares with the paper's:
//! - `design-fig7-LAW.svg`: time histories of the loaded signal and the final deflection,
//!   one panel per candidate type (Fig. 7);
//! - `design-fig8-LAW.svg`: their amplitude spectra `|F|` on a log frequency axis (Fig. 8);
//! - `design-fig9-terms.svg`: the amplitude responses of the terms of the M, X and Z
//!   equations per unit elevator, in dB, with `omega_p`, `omega_sp`, `3 omega_sp`, the
//!   upper limit and the chosen `omega_high` marked (Fig. 9).

use crate::plot::{Figure, Panel, Series};
use crate::{OutputFile, ReportError};
use spectral::{Design, Equation, FallReference, FallScale, RankEntry};
use std::fmt::Write as _;

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"))
}

/// The design as pretty JSON (`json = true`) or as a text report.
pub fn render(design: &Design, json: bool) -> String {
    if json {
        return crate::versioned_json("aeroid.design/1", design)
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}\n"));
    }
    let paper = campaign::paper::design_figures();
    let mut s = String::new();
    let d = design;
    let _ = writeln!(s, "Excitation design (Zhao et al. 2013, Section 4, Fig. 6)");
    let _ = writeln!(s, "campaign law: {}", d.law);
    let _ = writeln!(s);
    let _ = writeln!(s, "Open-loop modes of the linear model");
    let sp = d.modes.short_period;
    let ph = d.modes.phugoid;
    let (psp, pph) = paper.as_ref().map_or((String::new(), String::new()), |p| {
        (
            format!("   (paper {:.2} rad/s)", p.modes.short_period_rad_s),
            format!("   (paper {:.2} rad/s)", p.modes.phugoid_rad_s),
        )
    });
    let _ = writeln!(
        s,
        "  short period  omega {:.3} rad/s  damping {:.3}  period {:.1} s{psp}",
        sp.omega_rad_s,
        sp.damping_ratio,
        sp.period_or_cycle_s()
    );
    let _ = writeln!(
        s,
        "  phugoid       omega {:.3} rad/s  damping {:.3}  period {:.1} s{pph}",
        ph.omega_rad_s,
        ph.damping_ratio,
        ph.period_or_cycle_s()
    );
    let _ = writeln!(s);
    let scale = match d.eq10.scale {
        FallScale::Decibel => "dB",
        FallScale::Linear => "linear amplitude",
    };
    let reference = match d.eq10.reference {
        FallReference::Peak => "the curve's maximum",
        FallReference::LowEnd => "its value at the low end",
    };
    let _ = writeln!(
        s,
        "High-frequency end, eqs. 10-13: |A1| = {} |A2|, falls in {scale} from {reference}, {}-{} rad/s",
        d.eq10.k, d.eq10.range_rad_s[0], d.eq10.range_rad_s[1]
    );
    let t = d.omega_high_rad_s;
    let p = paper.as_ref().map(|p| &p.design.omega_high_rad_s);
    let rows: [(&str, Option<f64>, Option<f64>); 7] = [
        ("M_V", t.M_V, p.map(|p| p.M_V)),
        ("M_alpha", t.M_alpha, p.map(|p| p.M_alpha)),
        ("M_q", t.M_q, p.map(|p| p.M_q)),
        ("M", t.M, p.map(|p| p.M)),
        ("X", t.X, p.map(|p| p.X)),
        ("Z", t.Z, p.map(|p| p.Z)),
        ("upper", t.upper, p.map(|p| p.upper)),
    ];
    let _ = writeln!(
        s,
        "  {:<8} {:>14} {:>14}",
        "", "ours / rad/s", "paper / rad/s"
    );
    for (name, ours, theirs) in rows {
        let _ = writeln!(s, "  {name:<8} {:>14} {:>14}", opt(ours), opt(theirs));
    }
    let _ = writeln!(
        s,
        "  every term (omega_high / rad/s, fall from {reference}):"
    );
    for eq in [Equation::M, Equation::X, Equation::Z] {
        let list: Vec<String> = d
            .omega_high_terms
            .iter()
            .filter(|x| x.equation == eq)
            .map(|x| {
                format!(
                    "{} {} (|A2| {:.1})",
                    x.term,
                    opt(x.fall.omega_high_rad_s),
                    x.fall.max_fall
                )
            })
            .collect();
        let _ = writeln!(s, "    {}: {}", eq.name(), list.join(", "));
    }
    let _ = writeln!(s);
    let r = d.recommended;
    let [lo, hi] = d.omega_high_range_rad_s;
    let _ = writeln!(
        s,
        "Recommendation (eqs. 14-15): omega_high in {lo:.2} .. {hi:.2} rad/s (omega_sp .. min(3 omega_sp, upper)), omega_low = omega_p"
    );
    let _ = writeln!(
        s,
        "  sweep {:.2} -> {:.2} rad/s (high to low, linear), {:.1} deg loaded, {:.0} s sweep in a {:.0} s record",
        r.start_rad_s, r.end_rad_s, r.amplitude_deg, r.duration_s, r.record_s
    );
    if let Some(p) = &paper {
        let o = &p.design.omega_high_rad_s;
        if let (Some(low), Some([h0, h1]), Some(a), Some(x)) = (
            o.recommended_low,
            o.recommended_high,
            o.amplitude_deg,
            o.alpha_excursion_deg,
        ) {
            let _ = writeln!(
                s,
                "  paper (eq. 15): omega_low = {low:.2} rad/s, omega_high = {h0:.2} ~ {h1:.2} rad/s, {a:.0} deg loaded for {x:.0} deg of angle of attack"
            );
        }
    }
    if let Some(b) = &d.closed_loop_band {
        let _ = writeln!(
            s,
            "  closed loop ({}): short period {:.2} rad/s (damping {:.2}), eq. 14 gives omega_high in {:.2} .. {:.2} rad/s: sweep {:.2} -> {:.2} rad/s{}",
            d.law,
            b.short_period_rad_s,
            b.short_period_damping,
            b.omega_high_range_rad_s[0],
            b.omega_high_range_rad_s[1],
            b.start_rad_s,
            b.end_rad_s,
            if b.short_period_above_paper_band {
                " (the closed-loop short period lies above the paper's band)"
            } else {
                ""
            }
        );
    }
    if let Some(c) = &d.identification_choice {
        let paper = c
            .paper_sweep_worst_pct
            .map(|p| format!("; the paper's sweep {p:.2} %"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "  for identification: {} ({}), lowest predicted worst error {:.2} % ({}){paper}",
            c.kind, c.description, c.worst_predicted_relative_std_error_pct, c.worst_parameter
        );
    }
    let a = &d.amplitude_search;
    let limited = if a.rate_limited_steps + a.position_limited_steps == 0 {
        "actuator never rate- or position-limited".to_string()
    } else {
        format!(
            "actuator limited on {} (rate) / {} (position) samples",
            a.rate_limited_steps, a.position_limited_steps
        )
    };
    let _ = writeln!(
        s,
        "  amplitude under the {} law: max |dalpha| {:.2} deg (requested {:.2}), max |d de| {:.1} deg, {limited}",
        a.law, a.achieved_alpha_deg, a.target_alpha_deg, a.final_deflection_deg
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Signal type (Section 4.1): loaded vs final deflection at equal loaded energy, band {:.2}-{:.2} rad/s",
        d.band_rad_s[0], d.band_rad_s[1]
    );
    let _ = writeln!(
        s,
        "  score = shape correlation x band-share retention; pulse and sine (ruled out by the paper) ranked after the others"
    );
    let _ = writeln!(
        s,
        "  {:<7} {:>4} {:<8} {:>6} {:>6} {:>8} {:>9} {:>15} {:>23} {:>8}",
        "law",
        "rank",
        "kind",
        "score",
        "shape",
        "band E",
        "in-band",
        "90% band L",
        "-> F / rad/s",
        "A / deg"
    );
    let _ = writeln!(
        s,
        "  {:<7} {:>4} {:<8} {:>6} {:>6} {:>8} {:>9}",
        "", "", "", "", "corr", "kept", "L -> F"
    );
    for e in &d.signal_ranking {
        let _ = writeln!(s, "  {}", rank_line(e));
    }
    if !d.candidates.is_empty() {
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "Predicted accuracy before flight (Cramer-Rao bounds of the linear closed loop, at {:.1} deg alpha excursion), relative %, best first",
            d.candidates[0].alpha_excursion_deg
        );
        let names: Vec<&String> = d.candidates[0]
            .predicted_relative_std_error_pct
            .keys()
            .collect();
        let header: Vec<String> = names.iter().map(|n| format!("{n:>8}")).collect();
        let _ = writeln!(
            s,
            "  {:<13} {:>8}  {}  shape",
            "input",
            "amp deg",
            header.join(" ")
        );
        for c in &d.candidates {
            let cells: Vec<String> = names
                .iter()
                .map(|n| format!("{:>8.2}", c.predicted_relative_std_error_pct[*n]))
                .collect();
            let _ = writeln!(
                s,
                "  {:<13} {:>8.2}  {}  {}{}",
                c.kind,
                c.amplitude_deg,
                cells.join(" "),
                c.description,
                c.peak_factor
                    .map(|p| format!(", relative peak factor {p:.2}"))
                    .unwrap_or_default()
            );
        }
    }
    if !d.notes.is_empty() {
        let _ = writeln!(s);
        let _ = writeln!(s, "Notes");
        for n in &d.notes {
            let _ = writeln!(s, "  - {n}");
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Paste into a campaign:");
    s.push_str(&r.to_toml_case("design-sweep"));
    s
}

fn rank_line(e: &RankEntry) -> String {
    let c = &e.comparison;
    let mark = if e.eligible { "" } else { "*" };
    format!(
        "{:<7} {:>4} {:<8} {:>6.3} {:>6.3} {:>8.4} {:>4.2}->{:<4.2} {:>6.2}-{:<6.2} -> {:>6.2}-{:<6.2} {:>10.2}",
        e.law,
        e.rank,
        format!("{}{mark}", e.kind),
        e.score,
        e.shape_correlation,
        e.band_energy_kept,
        c.band_fraction_loaded,
        c.band_fraction_final,
        c.energy_band_loaded_rad_s[0],
        c.energy_band_loaded_rad_s[1],
        c.energy_band_final_rad_s[0],
        c.energy_band_final_rad_s[1],
        e.amplitude_deg
    )
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.to_degrees()).collect()
}

fn db(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| 20.0 * x.max(1e-300).log10()).collect()
}

fn candidate_label(kind: &str) -> &'static str {
    match kind {
        "sweep" => "frequency sweep",
        "3211" => "3211 multistep",
        "doublet" => "doublet (dipole square wave)",
        "pulse" => "pulse (square wave)",
        "sine" => "sine",
        _ => "candidate",
    }
}

fn describe(ex: &excitation::Excitation) -> String {
    use excitation::Excitation as E;
    match *ex {
        E::Sweep {
            start_rad_s,
            end_rad_s,
            duration_s,
            ..
        } => format!("{start_rad_s:.2} -> {end_rad_s:.2} rad/s over {duration_s:.0} s"),
        E::ThreeTwoOneOne { step_s, .. } | E::Doublet { step_s, .. } => {
            format!("step {step_s:.2} s")
        }
        E::Pulse { width_s, .. } => format!("width {width_s:.2} s"),
        E::Sine {
            omega_rad_s,
            duration_s,
            ..
        } => format!("{omega_rad_s:.3} rad/s over {duration_s:.0} s"),
        E::Multisine {
            low_rad_s,
            high_rad_s,
            duration_s,
            ..
        } => format!("{low_rad_s:.2} .. {high_rad_s:.2} rad/s over {duration_s:.0} s"),
    }
}

/// The Fig. 7, 8 and 9 counterparts, in the order they are to be written (file names
/// only: the caller chooses the directory).
pub fn figures(design: &Design) -> Result<Vec<OutputFile>, ReportError> {
    let mut written = Vec::new();
    let mut laws: Vec<&str> = Vec::new();
    for r in &design.curves.runs {
        if !laws.contains(&r.law) {
            laws.push(r.law);
        }
    }
    let sp = design.modes.short_period.omega_rad_s;
    let php = design.modes.phugoid.omega_rad_s;
    for law in laws {
        let runs: Vec<_> = design.curves.runs.iter().filter(|r| r.law == law).collect();
        // Fig. 7: time histories.
        let data: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = runs
            .iter()
            .map(|r| {
                let t: Vec<f64> = (0..r.loaded_rad.len()).map(|k| k as f64 * r.dt_s).collect();
                (t, deg(&r.loaded_rad), deg(&r.final_rad))
            })
            .collect();
        let mut fig = Figure::new(format!(
            "Origin vs final elevator signal, {law} law, equal loaded energy (cf. Fig. 7)"
        ))
        .size(1000, 260);
        for (r, (t, l, f)) in runs.iter().zip(&data) {
            fig = fig.panel(
                Panel::new(
                    format!(
                        "{} ({}, {:.2} deg loaded)",
                        candidate_label(r.kind),
                        describe(&r.excitation),
                        r.excitation.amplitude().to_degrees()
                    ),
                    "t / s",
                    "elevator deviation / deg",
                )
                .series(Series::solid("origin (loaded) signal", t, l))
                .series(Series::solid("final deflection", t, f)),
            );
        }
        let path = format!("design-fig7-{law}.svg");
        written.push(OutputFile::svg(path, &fig)?);
        // Fig. 8: spectra.
        let spectra: Vec<(Vec<f64>, Vec<f64>)> = runs
            .iter()
            .map(|r| (deg(&r.spectra.loaded), deg(&r.spectra.final_)))
            .collect();
        let mut fig = Figure::new(format!(
            "Spectra |F| of origin and final signals, {law} law (cf. Fig. 8)"
        ))
        .size(1000, 260);
        for (r, (l, f)) in runs.iter().zip(&spectra) {
            let entry = design
                .signal_ranking
                .iter()
                .find(|e| e.law == law && e.kind == r.kind);
            let title = match entry {
                Some(e) => format!(
                    "{}: shape corr. {:.3}, band E kept {:.3}, 90% band {:.2}-{:.2} -> {:.2}-{:.2} rad/s",
                    r.kind,
                    e.shape_correlation,
                    e.band_energy_kept,
                    e.comparison.energy_band_loaded_rad_s[0],
                    e.comparison.energy_band_loaded_rad_s[1],
                    e.comparison.energy_band_final_rad_s[0],
                    e.comparison.energy_band_final_rad_s[1]
                ),
                None => candidate_label(r.kind).to_string(),
            };
            fig = fig.panel(
                Panel::new(title, "omega / rad/s", "|F| / deg s")
                    .log_x(true)
                    .series(Series::solid(
                        "origin (loaded) signal",
                        &r.spectra.omega_rad_s,
                        l,
                    ))
                    .series(Series::solid("final deflection", &r.spectra.omega_rad_s, f))
                    .vline(design.band_rad_s[0], "band low")
                    .vline(design.band_rad_s[1], "band high"),
            );
        }
        let path = format!("design-fig8-{law}.svg");
        written.push(OutputFile::svg(path, &fig)?);
    }
    // Fig. 9: term responses.
    let resp = &design.curves.responses;
    let w = &resp.omega_rad_s;
    let mut fig = Figure::new(format!(
        "Term amplitude responses per unit elevator (cf. Fig. 9), eq. 10 k = {}",
        design.eq10.k
    ))
    .size(1000, 380);
    let chosen = design.recommended.start_rad_s;
    let upper = design.omega_high_rad_s.upper;
    struct Curves {
        eq: Equation,
        terms: Vec<(String, Vec<f64>)>,
        extra: Vec<(String, Vec<f64>)>,
    }
    let mut all = Vec::new();
    for eq in [Equation::M, Equation::X, Equation::Z] {
        let terms: Vec<(String, Vec<f64>)> = resp
            .terms_of(eq)
            .map(|t| {
                let state = t
                    .state
                    .map_or("de".to_string(), |j| spectral::STATE_NAMES[j].to_string());
                let label = match design
                    .omega_high_terms
                    .iter()
                    .find(|x| x.term == t.name)
                    .and_then(|x| x.fall.omega_high_rad_s)
                {
                    Some(h) => format!("|{} {state}/de|, omega_high {h:.2}", t.name),
                    None => format!("|{} de/de|", t.name),
                };
                (label, db(&t.amplitude))
            })
            .collect();
        let mut extra = vec![(format!("|{}|", eq.lhs_name()), db(&resp.lhs_amplitude(eq)))];
        if eq == Equation::M {
            extra.push((
                "|q/de| (dB re 1 rad/s per rad)".to_string(),
                db(&resp.state_amplitude(2)),
            ));
        }
        all.push(Curves { eq, terms, extra });
    }
    for c in &all {
        let unit = match c.eq {
            Equation::M => "dB re 1 rad/s^2 per rad",
            Equation::X => "dB re 1 m/s^2 per rad",
            Equation::Z => "dB re 1 rad/s per rad",
        };
        let eq_high = match c.eq {
            Equation::M => design.omega_high_rad_s.M,
            Equation::X => design.omega_high_rad_s.X,
            Equation::Z => design.omega_high_rad_s.Z,
        };
        let mut panel = Panel::new(
            format!(
                "{} equation: terms per unit elevator (omega_high,{} = {})",
                c.eq.name(),
                c.eq.name(),
                opt(eq_high)
            ),
            "omega / rad/s",
            format!("amplitude / {unit}"),
        )
        .log_x(true);
        for (label, y) in &c.terms {
            panel = panel.series(Series::solid(label.clone(), w, y));
        }
        for (label, y) in &c.extra {
            panel = panel.series(Series::dashed(label.clone(), w, y));
        }
        panel = panel
            .vline(php, "omega_p")
            .vline(sp, "omega_sp")
            .vline(3.0 * sp, "3 omega_sp")
            .vline(chosen, format!("chosen omega_high {chosen:.2}"));
        if let Some(u) = upper {
            if (u - chosen).abs() > 0.02 {
                panel = panel.vline(u, format!("upper {u:.2}"));
            }
        }
        fig = fig.panel(panel);
    }
    let path = "design-fig9-terms.svg";
    written.push(OutputFile::svg(path, &fig)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    use fcs_law::{ControlLaw, FbwGains};
    use spectral::{design, DesignOptions};
    use std::sync::OnceLock;

    fn fbw() -> &'static Design {
        static D: OnceLock<Design> = OnceLock::new();
        D.get_or_init(|| {
            let t = aero_model::research_trim().unwrap();
            design(
                &t,
                &ControlLaw::Fbw(FbwGains::default()),
                &DesignOptions::default(),
            )
            .unwrap()
        })
    }

    #[test]
    fn json_round_trips_the_issue_keys() {
        let text = render(fbw(), true);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            v["recommended"]["start_rad_s"].as_f64().unwrap(),
            fbw().recommended.start_rad_s
        );
        assert_eq!(v["signal_ranking"][0]["kind"], "sweep");
        assert!(v["omega_high_rad_s"]["upper"].is_number());
        assert!(v.get("curves").is_none());
    }

    #[test]
    fn text_report_has_the_tables_and_a_pasteable_case() {
        let text = render(fbw(), false);
        for needle in [
            "omega_high",
            "upper",
            "fbw",
            "simple",
            "sweep",
            "3211",
            "doublet",
        ] {
            assert!(text.contains(needle), "missing {needle}");
        }
        let case = text.split("Paste into a campaign:\n").nth(1).unwrap();
        let v: toml::Value = toml::from_str(case).unwrap();
        assert_eq!(v["case"][0]["excitation"]["kind"].as_str(), Some("sweep"));
        // the paper's column is there when the bundled tables can be read
        if campaign::paper::design_figures().is_some() {
            assert!(text.contains("1.37"));
        }
    }

    #[test]
    fn plots_are_written_with_labelled_axes() {
        let files = figures(fbw()).unwrap();
        assert_eq!(files.len(), 5); // fig. 7 and 8 per law, fig. 9
        for f in &files {
            let svg = String::from_utf8(f.bytes.clone()).unwrap();
            assert!(
                svg.contains("rad/s") || svg.contains("t / s"),
                "{}",
                f.path.display()
            );
        }
        let fig9 = files
            .iter()
            .find(|f| f.path == std::path::Path::new("design-fig9-terms.svg"))
            .map(|f| String::from_utf8(f.bytes.clone()).unwrap())
            .unwrap();
        assert!(fig9.contains("chosen omega_high"));
        assert!(fig9.contains("M_alpha"));
    }
}
