//! The rows beyond the paper's twelve (`campaign::table1::extra_plan`) and conclusion 1-fbw.

use crate::support;
use campaign::table1::{conclusions, extra_plan, statement, RowJson, Stats};
use std::collections::BTreeMap;

#[test]
fn the_extra_rows_fly_the_closed_loop_band_at_row_2s_amplitude() {
    let plan =
        campaign::load_campaign(&support::repo().join("configs/campaigns/table1.toml")).unwrap();
    let design = campaign::pipeline::design(&plan).unwrap();
    let band = design.closed_loop_band.unwrap();
    let extra = extra_plan(&plan).unwrap().unwrap();
    assert_eq!(extra.cases.len(), 3);
    // The third is the multisine at row 2's alpha excursion.
    let r = campaign::pipeline::reference_without_tests(&plan).unwrap();
    let target = campaign::pipeline::alpha_excursion_rad(&plan, &r, &plan.cases[1]).unwrap();
    let got = campaign::pipeline::alpha_excursion_rad(&plan, &r, &extra.cases[2]).unwrap();
    assert!(
        (got / target - 1.0).abs() < 0.02,
        "alpha excursion {got} rad against row 2's {target} rad"
    );
    assert_eq!(extra.cases[2].id, "multisine-alpha");
    let excitation::Excitation::Sweep { amplitude: a2, .. } = plan.cases[1].excitation else {
        panic!("row 2 is a sweep")
    };
    match extra.cases[0].excitation {
        excitation::Excitation::Sweep {
            amplitude,
            start_rad_s,
            end_rad_s,
            ..
        } => {
            assert_eq!(amplitude, a2);
            assert_eq!((start_rad_s, end_rad_s), (band.start_rad_s, band.end_rad_s));
        }
        e => panic!("{e:?}"),
    }
    match extra.cases[1].excitation {
        excitation::Excitation::Multisine {
            amplitude,
            low_rad_s,
            high_rad_s,
            ..
        } => {
            assert_eq!(amplitude, a2);
            assert_eq!((low_rad_s, high_rad_s), (band.end_rad_s, band.start_rad_s));
        }
        e => panic!("{e:?}"),
    }
    assert_eq!(extra.cases[0].samples, plan.cases[1].samples);
}

fn row(worst: f64, extra: Option<&'static str>) -> RowJson {
    let s = |v: f64| Stats {
        mean: v,
        std: 0.0,
        rms: v,
    };
    RowJson {
        name: "r".into(),
        extra,
        paper_pct: BTreeMap::new(),
        ours_pct: [
            ("M_alpha".to_string(), s(worst)),
            ("Z_alpha".to_string(), s(0.1)),
        ]
        .into_iter()
        .collect(),
        predicted_std_pct: BTreeMap::new(),
        bound_std_pct: BTreeMap::new(),
        noise_free_pct: BTreeMap::new(),
        predicted_mean_pct: BTreeMap::new(),
        prediction_error: None,
    }
}

#[test]
fn conclusion_1_fbw_holds_within_ten_percent_of_the_better_of_rows_1_and_2() {
    for (fbw, holds) in [(5.4, true), (5.6, false)] {
        // Rows 1 and 2 at 5 % and 8 %: the limit is 5.5 %.
        let mut rows: Vec<RowJson> = (1..=12)
            .map(|i| row(if i == 1 { 5.0 } else { 8.0 }, None))
            .collect();
        rows.push(row(fbw, Some("fbw-sweep")));
        let c = conclusions(&rows);
        let f = c.iter().find(|c| c.id == "1-fbw").unwrap();
        assert_eq!(f.holds, holds, "{}", f.evidence);
        assert!(f.required);
        // The paper's conclusion 1 is reported, no longer required; 2 now is.
        assert!(!c.iter().find(|c| c.id == "1").unwrap().required);
        assert!(c.iter().find(|c| c.id == "2").unwrap().required);
    }
    // Without the extra row there is no 1-fbw.
    let rows: Vec<RowJson> = (1..=12).map(|_| row(1.0, None)).collect();
    assert!(conclusions(&rows).iter().all(|c| c.id != "1-fbw"));
    assert!(statement("1-fbw").contains("closed-loop band"));
    assert!(statement("3").contains("amplitude"));
}

/// Issue 15's test of the predicted accuracy: on the in-band rows flown at the 20 deg budget
/// (rows 2 and 3 of Table 1, and the two extra rows over the closed-loop band), the scatter
/// of the campaign's equation-error estimates over 20 noise seeds agrees with the scatter
/// `pipeline::predicted_scatter` predicts before flight within a factor of 1.5, for every
/// Table 1 derivative. (Row 9, in band at 5 deg, does not: its M-equation scatter is 2.1-2.5
/// times the prediction, with a noise-induced bias larger than the scatter; docs/design.md.)
#[test]
fn predicted_scatter_agrees_with_the_monte_carlo_on_the_in_band_rows_within_1_5() {
    let mut plan =
        campaign::load_campaign(&support::repo().join("configs/campaigns/table1.toml")).unwrap();
    let extra = extra_plan(&plan).unwrap().unwrap();
    plan.cases = vec![
        plan.cases[1].clone(),
        plan.cases[2].clone(),
        extra.cases[0].clone(),
        extra.cases[1].clone(),
    ];
    let opts = campaign::RunOptions {
        seeds: 20,
        method: None,
        validate: false,
        keep_traces: false,
    };
    let (report, reference) = campaign::run_plan(&plan, &opts, &campaign::Silent).unwrap();
    let groups = campaign::table1::group(&report);
    assert_eq!(groups.len(), 4);
    for (case, (name, cs)) in plan.cases.iter().zip(&groups) {
        let predicted = campaign::pipeline::predicted_scatter(&plan, &reference, case).unwrap();
        for p in campaign::paper::TABLE1_PARAMS {
            let mc = campaign::table1::param_stats(cs, p).unwrap().std;
            let r = cs[0].parameters[p].reference.unwrap().abs();
            let pred = 100.0 * predicted[p].std_error / r;
            let ratio = mc / pred;
            eprintln!("{name} {p}: predicted {pred:.3} %, Monte Carlo {mc:.3} %, ratio {ratio:.2}");
            assert!(
                (1.0 / 1.5..=1.5).contains(&ratio),
                "{name} {p}: predicted {pred} %, Monte Carlo {mc} %"
            );
        }
    }
}
