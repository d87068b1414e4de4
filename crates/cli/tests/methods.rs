//! `run_identify_with_method` on the ATTAS identification file: the same JSON shape for every
//! method, and output error reproducing the published estimates (tests/data/attas/README.md).

use aeroid::methods::{check_method_name, run_identify_with_method, METHODS};
use std::path::PathBuf;

fn attas() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/attas/attas-ls.toml")
}

const PUBLISHED: [(&str, f64); 8] = [
    ("Z_0", -0.00899),
    ("Z_alpha", -0.48336),
    ("Z_q", 0.10420),
    ("Z_de", 0.67632),
    ("M_0", 0.47523),
    ("M_alpha", -4.92651),
    ("M_q", -2.00573),
    ("M_de", -7.20806),
];

#[test]
fn every_method_gives_the_same_json_shape() {
    for m in METHODS {
        check_method_name(m).unwrap();
    }
    assert!(check_method_name("magic").is_err());
    for method in ["ls", "output-error", "ftr"] {
        let s = run_identify_with_method(&attas(), true, method).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["method"], method);
        for (name, _) in PUBLISHED {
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
    for (name, published) in PUBLISHED {
        let est = v["parameters"][name]["estimate"].as_f64().unwrap();
        assert!(
            (est / published - 1.0).abs() < 0.005,
            "{name}: {est} vs published {published}"
        );
    }
}
