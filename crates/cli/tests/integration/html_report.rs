//! `run --out` writes `report.html`: one self-contained page with the report, the linked case
//! list and every case's figures inline; rendered in headless Chromium when the machine has
//! it (`/usr/bin/chromium`, Debian's package), which must draw a page that is not blank.
#![cfg(unix)]

use crate::support;
use support::{run_in, sweep, Campaign};

fn two_cases() -> Campaign {
    Campaign::bundled("html")
        .case("first <sweep>", 5.0, sweep(10.0, 2.0, 0.5, 5.0))
        .case("second", 5.0, sweep(10.0, 1.5, 0.5, 5.0))
}

#[test]
fn run_out_writes_one_self_contained_html_page_with_every_case_and_figure() {
    let d = tempfile::tempdir().unwrap();
    two_cases().write_in(d.path());
    let o = run_in(
        d.path(),
        &["run", "campaign.toml", "--out", "out", "--quiet"],
    );
    support::assert_success(&o);
    let out = d.path().join("out");
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert!(
        page.contains("<title>aeroid run: html</title>"),
        "{:.300}",
        page
    );
    // Linked cases, names escaped.
    for id in ["row01", "row02"] {
        assert!(page.contains(&format!("<a href=\"#{id}\">")), "{id}");
        assert!(page.contains(&format!("<section id=\"{id}\">")), "{id}");
    }
    assert!(page.contains("first &lt;sweep&gt;") && !page.contains("first <sweep>"));
    // Every SVG the run wrote is inline, and nothing is referenced outside the page.
    let svgs: usize = ["row01", "row02"]
        .iter()
        .map(|id| {
            std::fs::read_dir(out.join(id))
                .unwrap()
                .filter(|e| {
                    e.as_ref()
                        .unwrap()
                        .path()
                        .extension()
                        .and_then(|x| x.to_str())
                        == Some("svg")
                })
                .count()
        })
        .sum();
    assert!(svgs >= 2);
    assert_eq!(page.matches("<figure>").count(), svgs);
    assert_eq!(page.matches("<svg").count(), svgs);
    assert!(!page.contains("<?xml") && !page.contains("<script") && !page.contains("src=\""));
    // With --plots none there are no figures, and the page still lists the cases.
    let o = run_in(
        d.path(),
        &[
            "run",
            "campaign.toml",
            "--out",
            "out2",
            "--quiet",
            "--plots",
            "none",
        ],
    );
    support::assert_success(&o);
    let page2 = std::fs::read_to_string(d.path().join("out2/report.html")).unwrap();
    assert_eq!(page2.matches("<svg").count(), 0);
    assert!(page2.contains("<a href=\"#row02\">"));

    // In a real browser, when there is one: a screenshot that is not blank.
    let chromium = std::path::Path::new("/usr/bin/chromium");
    if !chromium.is_file() {
        eprintln!("no /usr/bin/chromium: the browser check is skipped (apt-get install chromium)");
        return;
    }
    let shot = d.path().join("shot.png");
    let profile = tempfile::tempdir().unwrap();
    let status = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=1200,1600",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", out.join("report.html").display()))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let png = std::fs::read(&shot).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "not a PNG");
    // A blank page of this size compresses to a few kB; text and figures do not.
    assert!(
        png.len() > 20_000,
        "screenshot of {} bytes: blank?",
        png.len()
    );
}
