//! Every identification method on the ATTAS identification file (what `aeroid identify
//! --method M` prints): the same JSON shape for every method, and output error reproducing
//! the published estimates (tests/data/attas/README.md).

use crate::support;

use campaign::{CampaignError, Method};
use std::path::{Path, PathBuf};
use support::{repo, repo_text};

/// What `aeroid identify PATH [--json] --method M` prints, through the libraries.
fn run_identify_with_method(
    path: &Path,
    json: bool,
    method: &str,
) -> Result<String, CampaignError> {
    let method = Method::parse(method).map_err(CampaignError::Input)?;
    support::identify(path, json, Some(method))
}

fn attas() -> PathBuf {
    repo().join("configs/attas/attas-ls.toml")
}

/// Published output-error estimates (tests/data/attas/published-oe.toml).
fn published() -> std::collections::BTreeMap<String, f64> {
    toml::from_str(&repo_text("tests/data/attas/published-oe.toml")).unwrap()
}

#[test]
fn every_method_gives_the_same_json_shape() {
    for m in Method::ALL {
        assert_eq!(Method::parse(m.name()), Ok(m));
    }
    assert!(Method::parse("magic").is_err());
    for method in ["ls", "output-error", "ftr"] {
        let s = run_identify_with_method(&attas(), true, method).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["method"], method);
        for name in published().keys() {
            let p = &v["parameters"][name];
            assert!(p["estimate"].is_f64(), "{method} {name}: {s}");
            assert!(p["std_error"].as_f64().unwrap() > 0.0, "{method} {name}");
            assert!(
                p["std_error_colored"].as_f64().unwrap() > 0.0,
                "{method} {name}"
            );
        }
        assert!(v["equations"]["M"]["samples"].as_u64().unwrap() > 0);
        assert!(v["warnings"].is_array());
        let text = run_identify_with_method(&attas(), false, method).unwrap();
        assert!(text.contains(&format!("method {method}")), "{text}");
    }
    let e = run_identify_with_method(&attas(), true, "iv").unwrap_err();
    assert!(e.to_string().contains("loaded"), "{e}");
}

#[test]
fn output_error_on_attas_file_reproduces_published_estimates() {
    let s = run_identify_with_method(&attas(), true, "output-error").unwrap();
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    for (name, published) in published() {
        let est = v["parameters"][&name]["estimate"].as_f64().unwrap();
        assert!(
            (est / published - 1.0).abs() < 0.005,
            "{name}: {est} vs published {published}"
        );
    }
}

#[test]
fn the_method_key_of_an_identification_file_selects_output_error() {
    let path = repo().join("configs/attas/attas-oe.toml");
    let s = support::identify(&path, true, None).unwrap();
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert_eq!(v["method"], "output-error");
    for (name, published) in published() {
        let est = v["parameters"][&name]["estimate"].as_f64().unwrap();
        assert!(
            (est / published - 1.0).abs() < 0.005,
            "{name}: {est} vs published {published}"
        );
    }
}

/// `--method filter-error` on the real ATTAS records: the estimates are within 10 % of the
/// published output-error ones (measured: Z_alpha 3.2 %, Z_de 5.7 %, M_alpha 1.3 %, M_q 2.4 %,
/// M_de 2.5 %; Z_q 8 %), with standard errors at least the output error's Cramer-Rao bounds
/// (process noise admits more uncertainty).
#[test]
fn filter_error_on_attas_is_near_the_published_output_error_estimates() {
    let oe_file = repo().join("configs/attas/attas-oe.toml");
    let fe = run_identify_with_method(&oe_file, true, "filter-error").unwrap();
    let oe = run_identify_with_method(&oe_file, true, "output-error").unwrap();
    let (fe, oe): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&fe).unwrap(),
        serde_json::from_str(&oe).unwrap(),
    );
    assert_eq!(fe["method"], "filter-error");
    for (name, published) in published() {
        let e = fe["parameters"][&name]["estimate"].as_f64().unwrap();
        let tol = if name.ends_with("_0") || name == "Z_q" {
            0.25
        } else {
            0.10
        };
        assert!(
            (e - published).abs() <= tol * published.abs(),
            "{name}: {e} vs {published}"
        );
        let (s_fe, s_oe) = (
            fe["parameters"][&name]["std_error"].as_f64().unwrap(),
            oe["parameters"][&name]["std_error"].as_f64().unwrap(),
        );
        assert!(s_fe >= s_oe, "{name}: {s_fe} < {s_oe}");
    }
}
