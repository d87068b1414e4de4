//! `aeroid completions SHELL` and `aeroid man`: scripts and pages that name every subcommand.

use crate::support;
use std::process::Output;

fn aeroid(args: &[&str]) -> Output {
    std::process::Command::new(support::BIN)
        .args(args)
        .output()
        .unwrap()
}

const SUBCOMMANDS: [&str; 9] = [
    "trim", "simulate", "run", "design", "validate", "compat", "identify", "init", "man",
];

#[test]
fn completion_scripts_name_every_subcommand_for_bash_zsh_and_fish() {
    for shell in ["bash", "zsh", "fish"] {
        let o = aeroid(&["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let s = String::from_utf8(o.stdout).unwrap();
        for sub in SUBCOMMANDS {
            assert!(s.contains(sub), "{shell}: {sub}");
        }
        assert!(s.contains("method"), "{shell}");
    }
    let o = aeroid(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn the_man_page_is_roff_naming_every_subcommand_and_out_writes_one_per_subcommand() {
    let o = aeroid(&["man"]);
    assert_eq!(o.status.code(), Some(0));
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(
        s.starts_with(".ie") || s.contains(".TH aeroid"),
        "{}",
        &s[..200]
    );
    for sub in SUBCOMMANDS {
        assert!(s.contains(sub), "{sub}");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("man1");
    let o = aeroid(&["man", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let page = std::fs::read_to_string(out.join("aeroid-identify.1")).unwrap();
    assert!(
        page.contains("aeroid\\-identify") && page.contains("method"),
        "{page}"
    );
    assert!(out.join("aeroid.1").is_file() && out.join("aeroid-init.1").is_file());
}
