//! The real ATTAS elevator 3-2-1-1 records (tests/data/attas, source in its README).

use ident_ls::{estimate, EstimationSpec, OutputKind};

mod support;
use support::{attas_manoeuvres as manoeuvres, published_oe};

#[test]
fn attas_least_squares_signs_and_size() {
    let m = manoeuvres();
    assert_eq!(m[0].len(), 626);
    assert_eq!(m[1].len(), 626);
    let est = estimate(&m, &EstimationSpec::short_period(OutputKind::Alphadot)).unwrap();
    for (name, published) in published_oe() {
        let p = est.get(&name).unwrap();
        eprintln!(
            "{name:8} LS {:>10.5} +- {:.5} (coloured {:.5})   OE {published:>9.5}",
            p.estimate, p.std_error, p.std_error_colored
        );
    }
    for w in &est.warnings {
        eprintln!("warning: {w}");
    }
    for e in &est.equations {
        eprintln!("{e:?}");
    }
    for name in ["M_alpha", "M_de"] {
        let ls = est.get(name).unwrap().estimate;
        let oe = published_oe()[name];
        assert!(ls.signum() == oe.signum(), "{name}: {ls} vs {oe}");
        let ratio = ls / oe;
        assert!((0.5..=2.0).contains(&ratio), "{name}: {ls} vs {oe}");
    }
    for p in &est.parameters {
        assert!(p.std_error.is_finite() && p.std_error > 0.0);
        assert!(p.std_error_colored.is_finite() && p.std_error_colored > 0.0);
    }
    let m_fit = est.equation("M").unwrap();
    assert_eq!(m_fit.samples, 1252);
    assert!(m_fit.r_squared > 0.8, "{}", m_fit.r_squared);
}

#[test]
fn attas_az_variant_runs() {
    let m = manoeuvres();
    let est = estimate(&m, &EstimationSpec::short_period(OutputKind::AzOverV0)).unwrap();
    let v0 = est.airspeed_ref_mps;
    assert!((120.0..135.0).contains(&v0), "{v0}");
    // az/V0 on alpha is negative (more alpha, more lift, more negative az).
    assert!(est.get("Z_alpha").unwrap().estimate < 0.0);
    for p in &est.parameters {
        eprintln!(
            "{:8} {:>10.5} +- {:.5} (coloured {:.5})",
            p.name, p.estimate, p.std_error, p.std_error_colored
        );
    }
}
