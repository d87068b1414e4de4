//! A file given to the command of another kind is named for what it is ("is a campaign file;
//! use `aeroid run`"), and a misspelt key, unit, signal or method gets the closest valid one.

use crate::support::{self, repo};
use std::path::Path;

/// Runs the binary; asserts exit status 2 and one line on stderr, which it returns.
fn bad(args: &[&str]) -> String {
    let out = std::process::Command::new(support::BIN)
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).trim().to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

#[test]
fn a_campaign_file_given_to_identify_says_to_use_run() {
    let f = "configs/campaigns/table1.toml";
    let e = bad(&["identify", f]);
    assert!(
        e.contains(&format!(
            "{f} is a campaign file, not an identification file; use `aeroid run {f}`"
        )),
        "{e}"
    );
    let e = bad(&["compat", f]);
    assert!(e.contains("is a campaign file"), "{e}");
}

#[test]
fn an_identification_file_given_to_run_says_to_use_identify() {
    let f = "configs/attas/attas-ls.toml";
    for cmd in ["run", "trim", "design"] {
        let e = bad(&[cmd, f]);
        assert!(
            e.contains(&format!(
                "{f} is an identification file, not a campaign file; use `aeroid identify {f}`"
            )),
            "{cmd}: {e}"
        );
    }
}

#[test]
fn an_aircraft_file_given_to_either_command_says_what_it_is() {
    let f = "configs/aircraft/research-airliner.toml";
    for cmd in ["run", "identify"] {
        let e = bad(&[cmd, f]);
        assert!(
            e.contains(&format!("{f} is an aircraft file, not a")),
            "{e}"
        );
        assert!(e.contains("a campaign file names it"), "{e}");
    }
}

fn attas_with(dir: &Path, from: &str, to: &str) -> String {
    let text = support::repo_text("configs/attas/attas-ls.toml").replace(
        "../../tests/data",
        &repo().join("tests/data").display().to_string(),
    );
    assert!(text.contains(from), "{from}");
    let p = dir.join("ident.toml");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p.display().to_string()
}

#[test]
fn misspelt_keys_units_signals_and_methods_get_the_closest_valid_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (
            "regressors = [",
            "regresors = [",
            "unknown key `regresors` in [[equation]] (did you mean `regressors`?)",
        ),
        (
            "unit = \"deg\" }",
            "unti = \"deg\" }",
            "unknown key `unti` in [data.signals] (did you mean `unit`?)",
        ),
        (
            "unit = \"deg\" }",
            "unit = \"dge\" }",
            "unknown unit `dge` (did you mean `deg`?)",
        ),
        (
            "\"alpha\", \"q\"",
            "\"alfa\", \"q\"",
            "unknown signal `alfa` in `alfa` (did you mean `alpha`?)",
        ),
        (
            "method = \"ls\"",
            "method = \"output_error\"",
            "unknown identification method `output_error` (did you mean `output-error`?)",
        ),
    ];
    for (from, to, want) in cases {
        let p = attas_with(d, from, to);
        let e = bad(&["identify", &p]);
        assert!(e.contains(want), "{to}: {e}");
    }
    // A key far from every valid one keeps the list of valid keys.
    let p = attas_with(d, "regressors = [", "zzzzzzzz = 1\nregressors = [");
    let e = bad(&["identify", &p]);
    assert!(
        e.contains("unknown key `zzzzzzzz` in [[equation]]; expected one of"),
        "{e}"
    );
}

#[test]
fn a_misspelt_method_flag_gets_the_similar_method_from_clap() {
    let o = std::process::Command::new(support::BIN)
        .args([
            "identify",
            "configs/attas/attas-ls.toml",
            "--method",
            "output_error",
        ])
        .current_dir(repo())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("a similar value exists: 'output-error'"),
        "{err}"
    );
}
