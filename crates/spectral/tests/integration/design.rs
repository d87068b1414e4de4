//! The design procedure on the research airliner (Section 4 of Zhao et al. 2013).
//!
//! Published figures used (paper Section 4.2, copied into /work/shared/paper/tables.toml
//! `[design]`): omega_high upper = 1.37 rad/s, about 2.5 omega_sp; eq. 15: low = omega_p,
//! high in omega_sp .. 3 omega_sp. The assertions are on the structure the paper states, not
//! on our simulated numbers.

use aero_model::{linearise, modes, NoiseModel, Trim};
use excitation::Excitation;
use fcs_law::{simulate_closed_loop, ControlLaw, FbwGains, SimpleGains};
use spectral::{design, multistep_peak, Design, DesignOptions, Equation, SpectralError};
use std::sync::OnceLock;

fn airliner() -> &'static Trim {
    static T: OnceLock<Trim> = OnceLock::new();
    T.get_or_init(|| aero_model::research_trim().unwrap())
}

fn fbw_design() -> &'static Design {
    static D: OnceLock<Design> = OnceLock::new();
    D.get_or_init(|| {
        design(
            airliner(),
            &ControlLaw::Fbw(FbwGains::default()),
            &DesignOptions::default(),
        )
        .unwrap()
    })
}

#[test]
fn modes_are_those_of_the_linear_model() {
    let d = fbw_design();
    let m = modes(&linearise(airliner()).unwrap().a).unwrap();
    assert_eq!(d.modes.short_period.omega_rad_s, m.short_period.omega_rad_s);
    assert_eq!(d.modes.phugoid.damping_ratio, m.phugoid.damping);
}

#[test]
fn upper_limit_lies_between_omega_sp_and_4_omega_sp() {
    let d = fbw_design();
    let w_sp = d.modes.short_period.omega_rad_s;
    let up = d.omega_high_rad_s.upper.unwrap();
    assert!(
        up > w_sp && up < 4.0 * w_sp,
        "upper {up} vs omega_sp {w_sp}"
    );
}

#[test]
fn equation_limits_are_minima_over_terms_and_upper_over_equations() {
    let d = fbw_design();
    let min_of = |eq: Equation| {
        d.omega_high_terms
            .iter()
            .filter(|t| t.equation == eq)
            .filter_map(|t| t.fall.omega_high_rad_s)
            .fold(f64::INFINITY, f64::min)
    };
    let t = d.omega_high_rad_s;
    assert_eq!(t.M.unwrap(), min_of(Equation::M));
    assert_eq!(t.X.unwrap(), min_of(Equation::X));
    assert_eq!(t.Z.unwrap(), min_of(Equation::Z));
    assert_eq!(
        t.upper.unwrap(),
        t.M.unwrap().min(t.X.unwrap()).min(t.Z.unwrap())
    );
    let m = [t.M_V.unwrap(), t.M_alpha.unwrap(), t.M_q.unwrap()];
    assert_eq!(
        t.M.unwrap(),
        m.iter().cloned().fold(f64::INFINITY, f64::min)
    );
    // the elevator terms are flat: no omega_high
    for name in ["X_de", "Z_de", "M_de"] {
        let term = d.omega_high_terms.iter().find(|t| t.term == name).unwrap();
        assert_eq!(term.fall.omega_high_rad_s, None);
    }
}

#[test]
fn recommendation_has_the_structure_of_eq_15() {
    let d = fbw_design();
    let r = d.recommended;
    let (w_sp, w_p) = (
        d.modes.short_period.omega_rad_s,
        d.modes.phugoid.omega_rad_s,
    );
    assert_eq!(r.kind, "sweep");
    // low end = omega_p (rounded to 0.01 rad/s)
    assert!((r.end_rad_s - w_p).abs() <= 0.005 + 1e-12);
    // high end in [omega_sp, min(3 omega_sp, upper)] (rounded down to 0.01 rad/s)
    let top = (3.0 * w_sp).min(d.omega_high_rad_s.upper.unwrap());
    assert!(
        r.start_rad_s >= w_sp - 0.01 && r.start_rad_s <= top,
        "{} not in {w_sp}..{top}",
        r.start_rad_s
    );
    assert_eq!(d.omega_high_range_rad_s, [w_sp, top]);
    // high to low; duration and record per Section 4.2 (4) and conclusions 4-5
    assert!(r.start_rad_s > r.end_rad_s);
    assert!(r.duration_s >= d.modes.short_period.period_or_cycle_s());
    assert!(r.record_s >= d.modes.phugoid.period_or_cycle_s());
    assert!(r.duration_s <= r.record_s);
}

#[test]
fn recommended_amplitude_gives_the_requested_alpha_excursion() {
    // A second, independent simulation of the pasted case.
    let d = fbw_design();
    let t = airliner();
    let r = d.recommended;
    let dt = 0.01;
    let n = (r.record_s / dt).round() as usize;
    let ex = Excitation::Sweep {
        amplitude: r.amplitude_deg.to_radians(),
        start_s: 0.0,
        start_rad_s: r.start_rad_s,
        end_rad_s: r.end_rad_s,
        duration_s: r.duration_s,
        schedule: excitation::Schedule::Linear,
    };
    let run = simulate_closed_loop(
        t,
        &ControlLaw::Fbw(FbwGains::default()),
        &ex.sample(100.0, n),
        dt,
        &NoiseModel::none(),
    )
    .unwrap();
    let exc = run
        .truth
        .alpha_rad
        .iter()
        .map(|a| (a - t.state.alpha_rad).abs())
        .fold(0.0, f64::max)
        .to_degrees();
    // rounding the amplitude to 0.1 deg moves the excursion by at most 0.1 / A of itself
    assert!(
        (exc / 2.0 - 1.0).abs() < 0.06 / r.amplitude_deg + 0.01,
        "alpha excursion {exc} deg"
    );
    assert!((exc - d.amplitude_search.achieved_alpha_deg).abs() < 1e-9);
    assert_eq!(
        run.rate_limited_steps,
        d.amplitude_search.rate_limited_steps
    );
    // under the FBW law the loaded amplitude is far larger than the excursion (Section 4.2 (3))
    assert!(r.amplitude_deg > 3.0 * exc);
}

#[test]
fn sweep_ranks_first_under_the_fbw_law_and_both_laws_are_ranked() {
    let d = fbw_design();
    let fbw = d.ranking_for("fbw");
    let simple = d.ranking_for("simple");
    assert_eq!(fbw.len(), 5);
    assert_eq!(simple.len(), 5);
    assert_eq!(
        fbw[0].kind,
        "sweep",
        "FBW ranking: {:?}",
        fbw.iter().map(|r| (r.kind, r.score)).collect::<Vec<_>>()
    );
    assert_eq!(fbw[0].rank, 1);
    for list in [&fbw, &simple] {
        let mut ranks: Vec<usize> = list.iter().map(|r| r.rank).collect();
        ranks.sort();
        assert_eq!(ranks, [1, 2, 3, 4, 5]);
        // the paper's candidates come first, then pulse and sine
        assert!(list[..3].iter().all(|r| r.eligible) && list[3..].iter().all(|r| !r.eligible));
        // comparable energy: every candidate loaded with the same energy
        let e: Vec<f64> = list.iter().map(|r| r.comparison.energy_ratio).collect();
        assert!(e.iter().all(|v| v.is_finite()));
    }
    // the high-gain law changes the signals far more than the simple law (Figs. 3-4 vs 7-8)
    let mean = |l: &[&spectral::RankEntry]| {
        l.iter().map(|r| r.shape_correlation).sum::<f64>() / l.len() as f64
    };
    assert!(mean(&fbw) < mean(&simple));
    // and the ranking runs stayed linear and inside the actuator limits
    for r in &d.signal_ranking {
        assert_eq!(r.limited_steps, 0);
        assert!(r.alpha_excursion_deg <= DesignOptions::default().ranking_alpha_limit_deg);
    }
}

#[test]
fn candidates_are_loaded_with_equal_energy() {
    let d = fbw_design();
    for law in ["fbw", "simple"] {
        let e: Vec<f64> = d
            .curves
            .runs
            .iter()
            .filter(|r| r.law == law)
            .map(|r| spectral::energy(&r.loaded_rad, r.dt_s))
            .collect();
        assert_eq!(e.len(), 5);
        for v in &e {
            assert!((v / e[0] - 1.0).abs() < 1e-9, "{law}: {e:?}");
        }
    }
}

#[test]
fn json_has_the_keys_of_the_issue() {
    let v = serde_json::to_value(fbw_design()).unwrap();
    for mode in ["short_period", "phugoid"] {
        for k in ["omega_rad_s", "damping"] {
            assert!(v["modes"][mode][k].is_number(), "modes.{mode}.{k}");
        }
    }
    for k in ["M_V", "M_alpha", "M_q", "M", "X", "Z", "upper"] {
        assert!(v["omega_high_rad_s"][k].is_number(), "omega_high_rad_s.{k}");
    }
    assert_eq!(v["recommended"]["kind"], "sweep");
    for k in [
        "start_rad_s",
        "end_rad_s",
        "amplitude_deg",
        "duration_s",
        "record_s",
    ] {
        assert!(v["recommended"][k].is_number(), "recommended.{k}");
    }
    let first = &v["signal_ranking"][0];
    for k in ["shape_correlation", "band_energy_kept", "rank"] {
        assert!(first[k].is_number(), "signal_ranking[].{k}");
    }
    assert!(first["kind"].is_string() && first["law"].is_string());
}

#[test]
fn pasteable_case_parses_back_to_the_recommendation() {
    let r = fbw_design().recommended;
    let text = r.to_toml_case("design \"sweep\"");
    let v: toml::Value = toml::from_str(&text).unwrap();
    let case = &v["case"][0];
    assert_eq!(case["name"].as_str().unwrap(), "design \"sweep\"");
    assert_eq!(case["record_s"].as_float().unwrap(), r.record_s);
    let e = &case["excitation"];
    assert_eq!(e["kind"].as_str().unwrap(), "sweep");
    assert_eq!(e["amplitude_deg"].as_float().unwrap(), r.amplitude_deg);
    assert_eq!(e["start_rad_s"].as_float().unwrap(), r.start_rad_s);
    assert_eq!(e["end_rad_s"].as_float().unwrap(), r.end_rad_s);
    assert_eq!(e["duration_s"].as_float().unwrap(), r.duration_s);
}

#[test]
fn multistep_peaks_match_the_closed_form_and_a_sampled_spectrum() {
    // doublet: |F| ~ sin^2(x/2) / x peaks where tan(x/2) = x
    let x = multistep_peak(&[1.0, -1.0]);
    assert!(((x / 2.0).tan() - x).abs() < 1e-6, "{x}");
    // 3211 with a 1 s step: the sampled spectrum peaks at the same omega
    let levels = [1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0];
    let x = multistep_peak(&levels);
    let ex = Excitation::ThreeTwoOneOne {
        amplitude: 1.0,
        start_s: 0.0,
        step_s: 1.0,
    };
    let s = ex.sample(1000.0, 7000);
    let grid: Vec<f64> = (1..=5000).map(|i| i as f64 * 0.002).collect();
    let a = spectral::amplitude_at(&s, 0.001, &grid).unwrap();
    let i = (0..grid.len())
        .max_by(|&p, &q| a[p].total_cmp(&a[q]))
        .unwrap();
    assert!((grid[i] - x).abs() < 0.005, "{} vs {x}", grid[i]);
}

#[test]
fn other_campaign_laws_work_and_bad_options_are_rejected() {
    let t = airliner();
    let d = design(
        t,
        &ControlLaw::Simple(SimpleGains::default()),
        &DesignOptions::default(),
    )
    .unwrap();
    assert_eq!(d.law, "simple");
    // the frequency design does not depend on the law
    assert_eq!(d.omega_high_rad_s, fbw_design().omega_high_rad_s);
    // a lightly augmented airplane needs far less loaded amplitude than the FBW one
    assert!(d.recommended.amplitude_deg < fbw_design().recommended.amplitude_deg / 3.0);
    assert_eq!(d.ranking_for("simple").len(), 5);
    let bad = DesignOptions {
        k: 1.5,
        ..DesignOptions::default()
    };
    assert!(matches!(
        design(t, &ControlLaw::OpenLoop, &bad),
        Err(SpectralError::InvalidParameter { key: "k", .. })
    ));
    let bad = DesignOptions {
        alpha_excursion_deg: -1.0,
        ..DesignOptions::default()
    };
    assert!(design(t, &ControlLaw::OpenLoop, &bad).is_err());
}

#[test]
fn the_closed_loop_band_uses_the_airplanes_own_actuator_lag() {
    let law = ControlLaw::Fbw(FbwGains::default());
    let mut slow = airliner().clone();
    slow.airframe.aircraft.actuator.time_constant_s = 0.2;
    let d = design(&slow, &law, &DesignOptions::default()).unwrap();
    let lin = linearise(&slow).unwrap();
    let want = fcs_law::ClosedLoopLinear::new(&lin, &law, 0.2)
        .short_period()
        .unwrap();
    let b = d.closed_loop_band.unwrap();
    assert_eq!(b.short_period_rad_s, want.omega_rad_s);
    // a lag four times the research airliner's moves the closed-loop short period
    let usual = fbw_design().closed_loop_band.as_ref().unwrap();
    assert!(
        (b.short_period_rad_s - usual.short_period_rad_s).abs() > 1e-3,
        "{} vs {}",
        b.short_period_rad_s,
        usual.short_period_rad_s
    );
}

#[test]
fn the_closed_loop_band_follows_the_short_period_the_law_makes() {
    let d = fbw_design();
    let lin = linearise(airliner()).unwrap();
    let law = ControlLaw::Fbw(FbwGains::default());
    let tau_s = airliner().airframe.aircraft.actuator.time_constant_s;
    let cl = fcs_law::ClosedLoopLinear::new(&lin, &law, tau_s);
    let sp = cl.short_period().unwrap();
    let b = d.closed_loop_band.unwrap();
    assert_eq!(b.short_period_rad_s, sp.omega_rad_s);
    // Eq. 14 on the closed loop: the range starts at its short period, the sweep inside it
    // (rounded down to 0.01 rad/s), ending at a slow mode well below.
    assert_eq!(b.omega_high_range_rad_s[0], sp.omega_rad_s);
    assert!(b.start_rad_s <= b.omega_high_range_rad_s[1]);
    assert!(b.start_rad_s > b.omega_high_range_rad_s[0] - 0.01);
    assert!(b.end_rad_s < 0.5 * b.start_rad_s);
    // The FBW law moves the short period above the paper's band, and the design says so.
    assert!(sp.omega_rad_s > d.recommended.start_rad_s);
    assert!(b.short_period_above_paper_band);
    assert!(
        d.notes.iter().any(|n| n.contains("misses the mode")),
        "{:?}",
        d.notes
    );
    // Both closed-loop inputs are candidates, and the choice is the one of lowest bound.
    let kinds: Vec<&str> = d.candidates.iter().map(|c| c.kind).collect();
    assert!(
        kinds.contains(&"fbw-sweep") && kinds.contains(&"fbw-multisine"),
        "{kinds:?}"
    );
    let worst = |c: &spectral::Candidate| {
        c.predicted_relative_std_error_pct
            .values()
            .copied()
            .fold(0.0f64, f64::max)
    };
    let best = d.candidates.iter().map(worst).fold(f64::INFINITY, f64::min);
    let choice = d.identification_choice.as_ref().unwrap();
    assert_eq!(choice.worst_predicted_relative_std_error_pct, best);
    let paper = d.candidates.iter().find(|c| c.kind == "sweep").unwrap();
    assert_eq!(choice.paper_sweep_worst_pct, Some(worst(paper)));

    // Without a law the closed loop is the airframe behind the actuator: its short period
    // stays near the bare one and inside the paper's band.
    let open = design(airliner(), &ControlLaw::OpenLoop, &DesignOptions::default()).unwrap();
    let ob = open.closed_loop_band.unwrap();
    let bare = d.modes.short_period.omega_rad_s;
    assert!(
        (ob.short_period_rad_s - bare).abs() < 0.05 * bare,
        "{} vs {bare}",
        ob.short_period_rad_s
    );
    assert!(!ob.short_period_above_paper_band);
}
