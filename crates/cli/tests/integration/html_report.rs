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
    // The Markdown reports are rendered: tables as <table> (the summary and, per case, the
    // parameters and the validation), headings; nothing left preformatted or as raw pipes.
    assert!(
        page.matches("<table>").count() >= 5, // the summary; per case, parameters and equations
        "{:.2000}",
        page
    );
    assert!(page.contains(">rel. std error (coloured) %</th>"));
    assert!(page.contains("<h3>identification.md</h3>"));
    assert!(!page.contains("<pre>") && !page.contains("|---|"));
    assert!(!page.contains("\n| "), "a table row left as text");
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
    // Every figure of a case renders: its texts inside the canvas, and (with a browser) data
    // drawn (one case's figures, to keep the browser runs few).
    for e in std::fs::read_dir(out.join("row01")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) == Some("svg") {
            crate::rendered::check_svg_figure(&p, 5, 100);
        }
    }
    // The case's fit figures have their data beside them: one row per sample of the record,
    // the model the measured output minus the residual.
    let record_rows = std::fs::read_to_string(out.join("row01/record.csv"))
        .unwrap()
        .lines()
        .count();
    let fit = std::fs::read_to_string(out.join("row01/fit-M.csv")).unwrap();
    let mut lines = fit.lines();
    assert_eq!(lines.next(), Some("manoeuvre,t_s,measured,model,residual"));
    let mut rows = 0;
    for l in lines {
        let v: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
        assert!(
            (v[1] - v[2] - v[3]).abs() <= 1e-9 * (1.0 + v[1].abs()),
            "{l}"
        );
        assert!(l.starts_with("row01,"), "{l}");
        rows += 1;
    }
    assert_eq!(rows + 1, record_rows);
    assert!(
        out.join("row01/residual-acf-M.svg").exists() && out.join("row01/estimates.svg").exists()
    );
    assert_eq!(page.matches("<figure id=\"fig-").count(), svgs);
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

    // In a real browser, when there is one: a screenshot with text and figures.
    if let Some(img) = crate::rendered::screenshot(&out.join("report.html"), 1200, 1600) {
        assert!(
            img.non_white_pixels() > 20_000,
            "{} non-white pixels: blank?",
            img.non_white_pixels()
        );
    }
}

/// `aeroid validate ... --plots DIR` in the repository root, with `--no-fail`.
fn validate_plots(args: &[&str], dir: &std::path::Path) -> String {
    let out = std::process::Command::new(support::BIN)
        .current_dir(support::repo())
        .args(args)
        .arg("--plots")
        .arg(dir)
        .arg("--no-fail")
        .output()
        .unwrap();
    support::assert_success(&out);
    std::fs::read_to_string(dir.join("report.html")).unwrap()
}

/// The page of `validate --plots`: self-contained, one sheet per test (`sheets`, file names)
/// written, rendered (texts inside the canvas, data drawn) and inline, linked from the
/// page's index of figures when there are several; its tables rendered. Returns the sheets'
/// SVG texts.
fn check_validate_page(
    page: &str,
    dir: &std::path::Path,
    title: &str,
    sheets: &[&str],
) -> Vec<String> {
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert!(
        page.contains(&format!("<title>aeroid validate: {title}</title>")),
        "{page:.400}"
    );
    let mut written: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    written.sort();
    let mut want: Vec<String> = sheets.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(written, want, "one sheet per test");
    let mut svgs = Vec::new();
    for name in sheets {
        let svg = std::fs::read_to_string(dir.join(name)).unwrap();
        let k = svg.find("<svg").unwrap();
        assert!(page.contains(&svg[k..]), "{name} is not inline");
        if sheets.len() > 1 {
            assert!(
                page.contains(&format!(
                    "<a href=\"#fig-{}\">{name}</a>",
                    name.replace('.', "-")
                )),
                "{name} not in the index"
            );
        }
        // One test per sheet: at most its six traces' panels (a flight record's comparison),
        // not the 960 x 2920 px of every test's.
        let (_, h) = crate::rendered::svg_size(&svg);
        assert!(h <= 6.0 * 320.0 + 40.0, "{name} is {h} px tall");
        crate::rendered::check_svg_figure(&dir.join(name), 5, 100);
        svgs.push(svg);
    }
    assert_eq!(page.matches("<svg").count(), sheets.len());
    assert!(page.contains("<th>Subject</th>") && page.contains("<th>Result</th>"));
    assert!(!page.contains("<?xml") && !page.contains("<script") && !page.contains("src=\""));
    assert!(!page.contains("|---|"));
    svgs
}

#[test]
fn validate_plots_write_a_self_contained_page_with_the_tables_and_the_overlays() {
    let d = tempfile::tempdir().unwrap();
    // A measured flight: the ATTAS LS model fails CCAR-60 on the second record; the page
    // shows each check's verdict and the per-channel statistics as tables.
    let against = d.path().join("against");
    let page = validate_plots(
        &[
            "validate",
            "configs/attas/attas-ls.toml",
            "--against",
            "tests/data/attas/attas_elv2.csv",
        ],
        &against,
    );
    let sheets = check_validate_page(
        &page,
        &against,
        "attas_elv2.csv",
        &["validation-record.svg"],
    );
    assert!(page.contains("<td>FAIL</td>"), "{page:.3000}");
    // The failing point is marked: a ring and its label at the worst point outside a band.
    let texts = crate::rendered::text_contents(&sheets[0]);
    let fails: Vec<&String> = texts
        .iter()
        .filter(|t| t.starts_with("fails: |error| "))
        .collect();
    assert!(!fails.is_empty(), "no failing point marked in {texts:?}");
    assert!(fails.iter().all(|t| t.contains(" at t = ")), "{fails:?}");
    assert!(page.contains(">Theil U</th>") && page.contains("<td>pitch rate</td>"));
    // A campaign case against the research airplane.
    let case = d.path().join("case");
    let page = validate_plots(
        &[
            "validate",
            "configs/campaigns/table1.toml",
            "--case",
            "row02",
        ],
        &case,
    );
    let sheets = check_validate_page(
        &page,
        &case,
        "case row02",
        &["validation-phugoid.svg", "validation-short-period.svg"],
    );
    let (phugoid, short) = (
        crate::rendered::text_contents(&sheets[0]),
        crate::rendered::text_contents(&sheets[1]),
    );
    assert!(
        phugoid.iter().any(|t| t == "phugoid pitch angle"),
        "{phugoid:?}"
    );
    assert!(
        !phugoid.iter().any(|t| t.starts_with("short period")),
        "{phugoid:?}"
    );
    assert!(
        short.iter().any(|t| t == "short period pitch rate"),
        "{short:?}"
    );
    assert!(!short.iter().any(|t| t.starts_with("phugoid")), "{short:?}");
    assert!(page.contains("<td>pass</td>"), "{page:.3000}");
    assert!(page.contains("<h2>Case <code>row02</code>"), "{page:.600}");
    if let Some(img) = crate::rendered::screenshot(&case.join("report.html"), 1200, 1600) {
        assert!(img.non_white_pixels() > 20_000, "blank page?");
        assert!(img.coloured_pixels() > 1_000, "no figure drawn?");
    }
}

#[test]
fn with_several_seeds_the_page_inlines_each_cases_first_seed_and_points_to_the_others() {
    let d = tempfile::tempdir().unwrap();
    two_cases().write_in(d.path());
    let o = run_in(
        d.path(),
        &[
            "run",
            "campaign.toml",
            "--out",
            "out",
            "--quiet",
            "--seeds",
            "2",
        ],
    );
    support::assert_success(&o);
    let out = d.path().join("out");
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let mut dirs: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    dirs.sort();
    assert_eq!(dirs.len(), 4, "{dirs:?}");
    let svgs_in = |dir: &str| {
        std::fs::read_dir(out.join(dir))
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
    };
    // each case's folder of its lowest seed inline, the other pointed to
    let seed_of = |d: &str| -> (String, u64) {
        let (id, seed) = d.split_once("_seed").unwrap();
        (id.to_string(), seed.parse().unwrap())
    };
    let mut first: Vec<&String> = Vec::new();
    let mut second: Vec<&String> = Vec::new();
    for d in &dirs {
        let (id, seed) = seed_of(d);
        let lowest = dirs
            .iter()
            .map(|e| seed_of(e))
            .filter(|(i, _)| *i == id)
            .map(|(_, s)| s)
            .min()
            .unwrap();
        if seed == lowest {
            first.push(d);
        } else {
            second.push(d);
        }
    }
    assert_eq!((first.len(), second.len()), (2, 2));
    let inline: usize = first.iter().map(|d| svgs_in(d)).sum();
    assert!(inline > 0);
    assert_eq!(page.matches("<svg").count(), inline);
    for d in second {
        assert!(svgs_in(d) > 0);
        assert!(
            page.contains(&format!(
                "The figures of this seed are in <code>{d}/</code>"
            )),
            "{d}"
        );
    }
}
