//! The whole method on the research airliner: the designed in-band sweep of Table 1 (row 2,
//! 1.50-0.15 rad/s, 20 deg, 50/50 s) identifies the five derivatives of Table 1 within 10 % of
//! the linearisation, and its identified model passes CCAR-60; the out-of-band row 12 fails.

use crate::support;

use campaign::load_campaign;
use campaign::pipeline::{reference, run_case};
use campaign::Method;

#[test]
fn in_band_case_identifies_within_ten_percent_and_validates() {
    let path = support::repo().join("configs/campaigns/table1.toml");
    let plan = load_campaign(&path).unwrap();
    let r = reference(&plan).unwrap();
    let row2 = &plan.cases[1];
    assert!(row2.name.starts_with("row02"));
    let o = run_case(&plan, &r, row2, plan.noise.seed, Method::Ls, true).unwrap();
    assert!(o.error.is_none(), "{:?}", o.error);
    for p in ["Z_alpha", "M_alpha", "M_q", "Z_de", "M_de"] {
        let rel = o.parameters[p].relative_error_pct.unwrap();
        assert!(rel.abs() < 10.0, "{p}: {rel:+.2} %");
    }
    assert!(
        o.validation.as_ref().unwrap().passed,
        "{}",
        o.validation.as_ref().unwrap().render_text()
    );

    let row12 = &plan.cases[11];
    let o12 = run_case(&plan, &r, row12, plan.noise.seed, Method::Ls, true).unwrap();
    let v12 = o12.validation.as_ref().unwrap();
    assert!(!v12.passed, "the out-of-band case should fail CCAR-60");
    // and its short-period errors are clearly larger than the in-band case's
    let worst = |v: &ccar60_validate::Validation| {
        v.checks
            .iter()
            .filter(|c| c.subject == "short period")
            .map(|c| c.error.unwrap().abs() / c.tolerance)
            .fold(0.0, f64::max)
    };
    assert!(worst(v12) > 2.0 * worst(o.validation.as_ref().unwrap()));
}

/// A campaign in the coefficient form (Cm from qdot, qbar from the measured altitude's
/// density): the record carries the density it needs, and the identified Cm_alpha is the
/// dimensional M_alpha scaled by qbar S c / Iyy.
#[test]
fn coefficient_form_campaign_identifies_cm() {
    use ident_ls::{EquationSpec, OutputKind, Regressor};
    let path = support::repo().join("configs/campaigns/table1.toml");
    let mut plan = load_campaign(&path).unwrap();
    plan.identification.equations = vec![EquationSpec {
        name: "Cm".into(),
        output: OutputKind::Cm,
        regressors: vec![
            Regressor::Alpha,
            Regressor::QHat,
            Regressor::Elevator,
            Regressor::Bias,
        ],
    }];
    let r = reference(&plan).unwrap();
    let o = run_case(
        &plan,
        &r,
        &plan.cases[1],
        plan.noise.seed,
        Method::Ls,
        false,
    )
    .unwrap();
    assert!(o.error.is_none(), "{:?}", o.error);
    let cm_alpha = o.parameters["Cm_alpha"].estimate;
    let ac = &plan.aircraft;
    let qbar = r.trim.evaluation.qbar_pa;
    let m_alpha =
        cm_alpha * qbar * ac.geometry.wing_area_m2 * ac.geometry.mean_chord_m / ac.mass.iyy_kg_m2;
    let reference = r.derivatives.get("M_alpha").unwrap();
    assert!(
        (m_alpha / reference - 1.0).abs() < 0.2,
        "{m_alpha} vs {reference}"
    );
}
