//! Every JSON document the commands emit is documented in docs/json.md: the commands are run
//! on the bundled configs, and each key of their output must be one of the key paths the
//! doc lists for the document's schema (undocumented keys fail); each documented path not
//! marked `optional` must occur in some emitted document of that schema (documented keys
//! that vanished fail).
//!
//! The doc's machine-readable part is one fenced block per schema, opened by
//! ```` ```keys NAME ````, one key path per line: the first word is the path, `optional`
//! as the second word marks a key that may be absent, the rest is the description. Paths
//! are dotted; `*` stands for any key of a map (parameter names, equation names), `[]` for
//! the elements of an array of objects (an array of numbers or strings is a leaf), and a
//! path ending in `.**` documents an object whose content is not itemised.

use crate::support;

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;
use support::{assert_success, repo, BIN};

/// Documented key paths of one schema: path -> optional.
type Keys = BTreeMap<String, bool>;

/// The `keys` blocks of docs/json.md, by schema name.
fn documented() -> BTreeMap<String, Keys> {
    let doc = support::repo_text("docs/json.md");
    let mut out = BTreeMap::new();
    let mut current: Option<(String, Keys)> = None;
    for line in doc.lines() {
        if let Some((name, keys)) = current.as_mut() {
            if line.trim_start().starts_with("```") {
                let (name, keys) = (std::mem::take(name), std::mem::take(keys));
                assert!(
                    out.insert(name.clone(), keys).is_none(),
                    "docs/json.md: two blocks for {name}"
                );
                current = None;
                continue;
            }
            let mut words = line.split_whitespace();
            let Some(path) = words.next() else { continue };
            let optional = words.next() == Some("optional");
            assert!(
                keys.insert(path.to_string(), optional).is_none(),
                "docs/json.md: {name}: {path} listed twice"
            );
        } else if let Some(name) = line.trim().strip_prefix("```keys ") {
            current = Some((name.trim().to_string(), Keys::new()));
        }
    }
    assert!(current.is_none(), "docs/json.md: an unclosed keys block");
    out
}

/// True when `path` or something below it is documented.
fn has(keys: &Keys, path: &str) -> bool {
    keys.keys().any(|k| {
        k == path
            || k.strip_prefix(path)
                .is_some_and(|rest| rest.starts_with('.') || rest.starts_with("[]"))
    })
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Walks `v` at documented path `prefix`, recording the paths met in `seen` and the
/// undocumented ones in `bad`.
fn walk(v: &Value, prefix: &str, keys: &Keys, seen: &mut BTreeSet<String>, bad: &mut Vec<String>) {
    seen.insert(prefix.to_string());
    match v {
        Value::Object(map) => {
            if keys.contains_key(&join(prefix, "**")) {
                seen.insert(join(prefix, "**"));
                return;
            }
            for (k, x) in map {
                let exact = join(prefix, k);
                let any = join(prefix, "*");
                let path = if has(keys, &exact) {
                    exact
                } else if has(keys, &any) {
                    any
                } else {
                    bad.push(exact);
                    continue;
                };
                walk(x, &path, keys, seen, bad);
            }
        }
        Value::Array(items) => {
            for x in items {
                match x {
                    Value::Object(_) => walk(x, &format!("{prefix}[]"), keys, seen, bad),
                    Value::Array(_) => walk(x, prefix, keys, seen, bad),
                    _ => {}
                }
            }
        }
        _ => {}
    }
}

/// Runs `aeroid args` from the repository root and parses its standard output as JSON.
fn json_of(args: &[&str]) -> Value {
    let out = Command::new(BIN)
        .current_dir(repo())
        .args(args)
        .output()
        .unwrap();
    assert_success(&out);
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("aeroid {}: not JSON: {e}", args.join(" ")))
}

/// The schema of a document: its `schema` key, else the one the doc gives the command.
fn check(docs: &[(&str, Value)]) {
    let schemas = documented();
    let mut seen: BTreeMap<&str, BTreeSet<String>> = BTreeMap::new();
    let mut bad = Vec::new();
    for (schema, v) in docs {
        if let Some(s) = v.get("schema") {
            assert_eq!(s.as_str(), Some(*schema), "the document's schema key");
        }
        let keys = schemas
            .get(*schema)
            .unwrap_or_else(|| panic!("docs/json.md has no keys block for {schema}"));
        let mut b = Vec::new();
        walk(v, "", keys, seen.entry(schema).or_default(), &mut b);
        bad.extend(b.into_iter().map(|p| format!("{schema}: {p}")));
    }
    assert!(bad.is_empty(), "undocumented keys: {bad:#?}");
    let mut missing = Vec::new();
    for (schema, seen) in &seen {
        for (path, optional) in &schemas[*schema] {
            if !optional && !seen.contains(path) {
                missing.push(format!("{schema}: {path}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "documented as always present, but absent from every document: {missing:#?}"
    );
}

#[test]
fn identify_json_of_every_bundled_identification_file_is_documented() {
    let docs: Vec<(&str, Value)> = [
        "configs/attas/attas-ls.toml",
        "configs/attas/attas-ls-az.toml",
        "configs/attas/attas-oe.toml",
    ]
    .iter()
    .map(|f| ("aeroid.identify/1", json_of(&["identify", "--json", f])))
    .collect();
    for (_, v) in &docs {
        let params = v["parameters"].as_object().unwrap();
        assert!(!params.is_empty());
        for (name, p) in params {
            let unit = p["unit"].as_str().unwrap();
            assert!(!unit.is_empty(), "{name}");
            if p.get("fixed").is_none() {
                let rel = p["relative_std_error_pct"].as_f64().unwrap();
                let want = 100.0 * p["std_error_colored"].as_f64().unwrap()
                    / p["estimate"].as_f64().unwrap().abs();
                assert!((rel - want).abs() <= 1e-12 * want.abs(), "{name}");
            }
        }
        assert_eq!(v["tool_version"], env!("CARGO_PKG_VERSION"));
    }
    check(&docs);
}

#[test]
fn run_json_of_a_bundled_campaign_is_documented() {
    let v = json_of(&[
        "run",
        "--quiet",
        "--json",
        "configs/campaigns/multisine.toml",
    ]);
    let case = &v["cases"][0];
    assert_eq!(case["parameters"]["M_q"]["unit"], "1/s");
    assert_eq!(case["parameters"]["M_alpha"]["unit"], "1/s^2");
    assert_eq!(v["tool_version"], env!("CARGO_PKG_VERSION"));
    check(&[("aeroid.run/1", v)]);
}

#[test]
fn the_other_commands_json_names_its_schema_and_version_and_is_documented_at_the_top_level() {
    let table1 = "configs/campaigns/table1.toml";
    let docs = [
        ("aeroid.trim/1", json_of(&["trim", "--json", table1])),
        ("aeroid.design/1", json_of(&["design", "--json", table1])),
        (
            "aeroid.compat/1",
            json_of(&["compat", "--json", "configs/attas/attas-ls.toml"]),
        ),
        (
            "aeroid.validate/1",
            json_of(&["validate", "--json", "--no-fail", table1, "--case", "row01"]),
        ),
        (
            "aeroid.validate/1",
            json_of(&[
                "validate",
                "--json",
                "--no-fail",
                "configs/attas/attas-ls.toml",
                "--against",
                "tests/data/attas/attas_elv2.csv",
            ]),
        ),
    ];
    for (schema, v) in &docs {
        assert_eq!(v["schema"], *schema);
        assert_eq!(v["tool_version"], env!("CARGO_PKG_VERSION"), "{schema}");
    }
    check(&docs);
}

#[test]
fn run_markdown_parameter_tables_follow_the_model_order_with_units() {
    let d = tempfile::tempdir().unwrap();
    let out = Command::new(BIN)
        .current_dir(repo())
        .args(["run", "--quiet", "--records", "none", "--plots", "none"])
        .arg("configs/campaigns/multisine.toml")
        .arg("--out")
        .arg(d.path().join("out"))
        .output()
        .unwrap();
    assert_success(&out);
    let md = std::fs::read_to_string(d.path().join("out/sweep-row02/identification.md")).unwrap();
    // The campaign's equations are X (axk), Z (az/V0), M (qdot), each V, alpha, (q,) de, 0.
    let want = [
        ("X_V", "1/s"),
        ("X_alpha", "m/s^2"),
        ("X_de", "m/s^2"),
        ("X_0", "m/s^2"),
        ("Z_V", "1/m"),
        ("Z_alpha", "1/s"),
        ("Z_q", "1"),
        ("Z_de", "1/s"),
        ("Z_0", "1/s"),
        ("M_V", "1/(m s)"),
        ("M_alpha", "1/s^2"),
        ("M_q", "1/s"),
        ("M_de", "1/s^2"),
        ("M_0", "1/s^2"),
    ];
    let rows: Vec<(String, String)> = md
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells.len() > 3 && want.iter().any(|(n, _)| *n == cells[1]))
                .then(|| (cells[1].to_string(), cells[2].to_string()))
        })
        .collect();
    let want: Vec<(String, String)> = want
        .iter()
        .map(|(n, u)| (n.to_string(), u.to_string()))
        .collect();
    assert_eq!(rows, want, "{md}");
}
