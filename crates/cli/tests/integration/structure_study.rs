//! The structure-determination study (`campaign::structure_study`, `cargo xtask structure`)
//! on the bundled large-amplitude campaign, cut to two cases and two seeds.

use crate::support;

fn plan(cases: &[&str]) -> campaign::Plan {
    let mut plan =
        campaign::load_campaign(&support::repo().join("configs/campaigns/large-amplitude.toml"))
            .unwrap();
    plan.cases
        .retain(|c| cases.iter().any(|p| c.name.starts_with(p)));
    assert_eq!(plan.cases.len(), cases.len());
    plan
}

#[test]
fn the_study_pairs_the_linear_and_the_selected_model_on_the_same_flights() {
    let study = campaign::structure_study::structure_study(&plan(&["a20", "a80"]), 2).unwrap();
    assert_eq!(study.rows.len(), 2);
    let (small, large) = (&study.rows[0], &study.rows[1]);
    // Where nothing is selected the two identifications are the same model: equal scores.
    assert!(
        small.selected.values().all(|t| t.is_empty()),
        "{:?}",
        small.selected
    );
    assert_eq!(small.linear.worst_rms_pct, small.structure.worst_rms_pct);
    assert_eq!(small.linear.checks_passed, small.structure.checks_passed);
    // At 80 deg the alpha excursion is large and curvature terms enter; the selected
    // model fits each equation with candidates at least as well as the linear one (it
    // contains it).
    assert!(large.alpha_excursion_deg > 3.0 * small.alpha_excursion_deg);
    let entered: usize = large.selected.values().flat_map(|t| t.values()).sum();
    assert!(entered > 0, "{:?}", large.selected);
    for eq in ["Z", "M"] {
        if large.selected[eq].is_empty() {
            continue;
        }
        assert!(
            large.structure.residual_rms[eq] < large.linear.residual_rms[eq],
            "{eq}: {:?} vs {:?}",
            large.structure.residual_rms,
            large.linear.residual_rms
        );
    }
    // The tangent is compared: no selected model is scored on a raw curvature coefficient.
    assert!(large.structure.error_pct.keys().all(|k| !k.contains('^')));
}

#[test]
fn a_campaign_without_candidates_has_nothing_to_compare() {
    let plan =
        campaign::load_campaign(&support::repo().join("configs/campaigns/table1.toml")).unwrap();
    let e = campaign::structure_study::structure_study(&plan, 1).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("no equation has candidates"),
        "{e}"
    );
}
