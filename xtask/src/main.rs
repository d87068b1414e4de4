//! `cargo xtask`: reproductions of the paper's results through the aeroid library.
//!
//! `cargo xtask table1 [--seeds N] [--json] [--method M] [--no-write]` runs
//! `configs/campaigns/table1.toml`, prints our Table 1 beside the paper's and evaluates the
//! paper's five conclusions on our numbers (root-mean-square relative error over the seeds).

use aeroid::campaign::load_campaign;
use aeroid::paper::{load as load_paper, Paper, TABLE1_PARAMS};
use aeroid::report::{group, param_stats, Stats};
use aeroid::runcmd::{run_plan, RunOptions};
use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "xtask")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Reproduce Table 1 and evaluate the paper's five conclusions.
    Table1 {
        /// Noise seeds per row.
        #[arg(long, default_value_t = 20)]
        seeds: u64,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Identification method (default: the campaign's, `ls`).
        #[arg(long)]
        method: Option<String>,
        /// Do not rewrite docs/table1.md.
        #[arg(long)]
        no_write: bool,
        /// `all`: every identification method side by side per row, with the coverage of
        /// their 95 % intervals (writes docs/table1-methods.md).
        #[arg(long)]
        methods: Option<String>,
    },
}

#[derive(Serialize)]
struct RowJson {
    name: String,
    paper_pct: BTreeMap<String, f64>,
    ours_pct: BTreeMap<String, Stats>,
}

#[derive(Serialize)]
struct Conclusion {
    id: u32,
    holds: bool,
    required: bool,
    evidence: String,
}

#[derive(Serialize)]
struct Table1Json {
    campaign: String,
    method: String,
    seeds: u64,
    rows: Vec<RowJson>,
    conclusions: Vec<Conclusion>,
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Worst (largest) RMS relative error over the five parameters of a row.
fn worst(row: &BTreeMap<String, Stats>) -> (f64, String) {
    TABLE1_PARAMS
        .iter()
        .filter_map(|p| row.get(*p).map(|s| (s.rms, p.to_string())))
        .fold((f64::NEG_INFINITY, String::new()), |a, b| {
            if b.0 > a.0 {
                b
            } else {
                a
            }
        })
}

fn conclusions(rows: &[RowJson]) -> Vec<Conclusion> {
    let r = |i: usize| &rows[i - 1].ours_pct;
    let w = |i: usize| worst(r(i));
    let fmt = |i: usize| {
        let (v, p) = w(i);
        format!("row {i} worst RMS {v:.2} % ({p})")
    };
    let mut out = Vec::new();
    // (1) inside the designed band accurate, outside worse: rows 1 and 12 against row 2
    let holds1 = w(2).0 < w(1).0 && w(2).0 < w(12).0;
    out.push(Conclusion {
        id: 1,
        holds: holds1,
        required: true,
        evidence: format!("{}; {}; {}", fmt(2), fmt(1), fmt(12)),
    });
    // (2) high-to-low better than low-to-high, Z_de above all: row 10 against 11
    let zde = |i: usize| r(i).get("Z_de").map(|s| s.rms).unwrap_or(f64::NAN);
    let holds2 = w(10).0 < w(11).0 && zde(10) < zde(11);
    out.push(Conclusion {
        id: 2,
        holds: holds2,
        required: false,
        evidence: format!(
            "{}; {}; Z_de RMS row 10 {:.2} % vs row 11 {:.2} %",
            fmt(10),
            fmt(11),
            zde(10),
            zde(11)
        ),
    });
    // (3) larger amplitude better: row 2 (20 deg) against row 9 (5 deg)
    out.push(Conclusion {
        id: 3,
        holds: w(2).0 < w(9).0,
        required: true,
        evidence: format!("{}; {}", fmt(2), fmt(9)),
    });
    // (4) a sweep shorter than ~3 s worse: row 5 (1 s) against row 6 (3 s)
    out.push(Conclusion {
        id: 4,
        holds: w(6).0 < w(5).0,
        required: true,
        evidence: format!("{}; {}", fmt(6), fmt(5)),
    });
    // (5) a record shorter than the phugoid period worse: row 8 (6 s) against row 7 (11 s)
    out.push(Conclusion {
        id: 5,
        holds: w(7).0 < w(8).0,
        required: true,
        evidence: format!("{}; {}", fmt(7), fmt(8)),
    });
    out
}

const STATEMENTS: [&str; 5] = [
    "inside the designed band the result is accurate, outside it degrades (rows 1 and 12 against row 2)",
    "high-to-low sweeps are more accurate than low-to-high, Z_de above all (row 10 against row 11)",
    "in the linear range a larger amplitude is better (row 2 against row 9)",
    "a sweep shorter than about 3 s is worse (row 5 against row 6)",
    "a record shorter than the phugoid period is worse (row 8 against row 7)",
];

fn table1(seeds: u64, json: bool, method: Option<String>, no_write: bool) -> anyhow::Result<bool> {
    let root = workspace_root();
    let campaign = root.join("configs/campaigns/table1.toml");
    let plan = load_campaign(&campaign)?;
    let paper: Paper = load_paper(&root.join("configs/paper/tables.toml"))?;
    if plan.cases.len() != paper.table1.row.len() {
        bail!(
            "the campaign has {} cases, the paper's Table 1 {} rows",
            plan.cases.len(),
            paper.table1.row.len()
        );
    }
    let opts = RunOptions {
        out: None,
        seeds,
        quiet: true,
        method: method.clone(),
        validate: false,
    };
    let (report, _) = run_plan(&plan, &opts)?;
    let groups = group(&report);
    let mut rows = Vec::new();
    for (i, (name, cs)) in groups.iter().enumerate() {
        let pr = &paper.table1.row[i];
        let paper_pct = TABLE1_PARAMS
            .iter()
            .zip(&pr.relative_error_pct)
            .map(|(p, v)| (p.to_string(), *v))
            .collect();
        let mut ours = BTreeMap::new();
        for p in TABLE1_PARAMS {
            if let Some(s) = param_stats(cs, p) {
                ours.insert(p.to_string(), s);
            }
        }
        rows.push(RowJson {
            name: name.to_string(),
            paper_pct,
            ours_pct: ours,
        });
    }
    let concl = conclusions(&rows);
    let method_name = method.unwrap_or_else(|| plan.method.clone());
    let failures: Vec<String> = report
        .cases
        .iter()
        .filter_map(|c| {
            c.error
                .as_ref()
                .map(|e| format!("{} seed {}: {e}", c.name, c.seed))
        })
        .collect();
    let out = Table1Json {
        campaign: plan.name.clone(),
        method: method_name.clone(),
        seeds,
        rows,
        conclusions: concl,
    };
    let md = markdown(&out, &report.reference, &failures);
    if !no_write {
        let name = if method_name == plan.method {
            "table1.md".to_string()
        } else {
            format!("table1-{method_name}.md")
        };
        std::fs::write(root.join("docs").join(&name), &md)
            .with_context(|| format!("writing docs/{name}"))?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", text(&out));
        for f in &failures {
            println!("  failed: {f}");
        }
    }
    Ok(out.conclusions.iter().all(|c| c.holds || !c.required))
}

fn text(t: &Table1Json) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Table 1 (method {}, {} seeds): relative error %, ours mean±std [RMS] | paper",
        t.method, t.seeds
    );
    let mut head = format!("{:<42}", "row");
    for p in TABLE1_PARAMS {
        let _ = write!(head, " {:>20} {:>6}", p, "paper");
    }
    let _ = writeln!(s, "{head}");
    for r in &t.rows {
        let mut line = format!("{:<42}", r.name);
        for p in TABLE1_PARAMS {
            let o = r
                .ours_pct
                .get(p)
                .map(|v| format!("{:+.1}±{:.1} [{:.1}]", v.mean, v.std, v.rms))
                .unwrap_or_else(|| "-".into());
            let _ = write!(line, " {:>20} {:>+6.1}", o, r.paper_pct[p]);
        }
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(s, "\nconclusions of the paper, evaluated on our numbers (RMS over seeds, worst of the five parameters):");
    for c in &t.conclusions {
        let _ = writeln!(
            s,
            "  ({}) {}: {}\n      {}",
            c.id,
            STATEMENTS[c.id as usize - 1],
            if c.holds { "HOLDS" } else { "DOES NOT HOLD" },
            c.evidence
        );
    }
    s
}

fn markdown(t: &Table1Json, reference: &BTreeMap<String, f64>, failures: &[String]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Table 1 reproduced\n");
    let _ = writeln!(
        s,
        "Generated by `cargo xtask table1 --seeds {}` (method `{}`); do not edit by hand.\n",
        t.seeds, t.method
    );
    let _ = writeln!(s, "Relative error of the identified derivatives against the linearisation of the research airliner at trim ({}), in %: ours as mean ± standard deviation [RMS] over {} noise seeds, the paper's (Zhao et al. 2013, Table 1) beside.\n",
        TABLE1_PARAMS.iter().map(|p| format!("{p} = {:.4}", reference.get(*p).copied().unwrap_or(f64::NAN))).collect::<Vec<_>>().join(", "), t.seeds);
    let _ = write!(s, "| row |");
    for p in TABLE1_PARAMS {
        let _ = write!(s, " {p} ours | paper |");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|{}", "---:|---:|".repeat(TABLE1_PARAMS.len()));
    for r in &t.rows {
        let _ = write!(s, "| {} |", r.name);
        for p in TABLE1_PARAMS {
            let o = r
                .ours_pct
                .get(p)
                .map(|v| format!("{:+.1} ± {:.1} [{:.1}]", v.mean, v.std, v.rms))
                .unwrap_or_else(|| "-".into());
            let _ = write!(s, " {} | {:+.1} |", o, r.paper_pct[p]);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "\n## The paper's conclusions on our numbers\n");
    let _ = writeln!(
        s,
        "The discussion of these verdicts is in [table1-discussion.md](table1-discussion.md).\n"
    );
    let _ = writeln!(s, "Rows are compared by the root-mean-square relative error over the seeds, the worst of the five parameters unless the conclusion names one.\n");
    for c in &t.conclusions {
        let _ = writeln!(
            s,
            "{}. {}: **{}**. {}",
            c.id,
            STATEMENTS[c.id as usize - 1],
            if c.holds { "holds" } else { "does not hold" },
            c.evidence
        );
    }
    if !failures.is_empty() {
        let _ = writeln!(
            s,
            "\nCases whose identification or model assembly failed:\n"
        );
        for f in failures {
            let _ = writeln!(s, "- {f}");
        }
    }
    s
}

/// Rows of Table 1 inside the designed band (omega_high in omega_sp..3 omega_sp, down to
/// omega_p, a record of at least one phugoid period): 1.50-0.15 rad/s, 50 s records.
const IN_BAND_ROWS: [usize; 3] = [2, 3, 9];

/// Fraction of (seed, parameter) pairs whose 95 % interval `estimate +- 1.96 se` holds the
/// reference, with the ordinary and the coloured standard errors.
fn coverage(cases: &[&aeroid::runcmd::CaseSummary]) -> (f64, f64, usize) {
    let (mut n, mut ord, mut col) = (0usize, 0usize, 0usize);
    for c in cases {
        for p in TABLE1_PARAMS {
            if let Some(v) = c.parameters.get(p) {
                if let Some(r) = v.reference {
                    n += 1;
                    if (v.estimate - r).abs() <= 1.96 * v.std_error {
                        ord += 1;
                    }
                    if (v.estimate - r).abs() <= 1.96 * v.std_error_colored {
                        col += 1;
                    }
                }
            }
        }
    }
    let f = |k: usize| if n > 0 { k as f64 / n as f64 } else { f64::NAN };
    (f(ord), f(col), n)
}

fn methods_all(seeds: u64, no_write: bool) -> anyhow::Result<()> {
    let root = workspace_root();
    let plan = load_campaign(&root.join("configs/campaigns/table1.toml"))?;
    let paper: Paper = load_paper(&root.join("configs/paper/tables.toml"))?;
    let mut md = String::new();
    let _ = writeln!(md, "# Table 1 by every identification method\n");
    let _ = writeln!(md, "Generated by `cargo xtask table1 --methods all --seeds {seeds}`; do not edit by hand. Relative error of the identified derivatives against the linearisation, in %: mean ± standard deviation over {seeds} noise seeds; the paper's figure (equation-error least squares) beside. Coverage: the fraction of (seed, parameter) pairs of a row set whose 95 % interval (estimate ± 1.96 standard errors) holds the reference value. How to read these numbers: [table1-discussion.md](table1-discussion.md).\n");
    let mut per_method = Vec::new();
    for m in aeroid::methods::METHODS {
        let opts = RunOptions {
            out: None,
            seeds,
            quiet: true,
            method: Some(m.to_string()),
            validate: false,
        };
        let (report, _) = run_plan(&plan, &opts)?;
        per_method.push((m, report));
    }
    let _ = writeln!(md, "| row | method | {} |", TABLE1_PARAMS.join(" | "));
    let _ = writeln!(md, "|---|---|{}", "---:|".repeat(TABLE1_PARAMS.len()));
    let mut text = String::new();
    for (i, prow) in paper.table1.row.iter().enumerate() {
        let name = &plan.cases[i].name;
        let _ = writeln!(text, "{name}");
        let cells: Vec<String> = prow
            .relative_error_pct
            .iter()
            .map(|v| format!("{v:+.1}"))
            .collect();
        let _ = writeln!(md, "| {name} | paper (ls) | {} |", cells.join(" | "));
        let _ = writeln!(
            text,
            "  {:<13} {}",
            "paper (ls)",
            cells.iter().map(|c| format!("{c:>14}")).collect::<String>()
        );
        for (m, report) in &per_method {
            let groups = group(report);
            let cs = &groups[i].1;
            let cells: Vec<String> = TABLE1_PARAMS
                .iter()
                .map(|p| {
                    param_stats(cs, p)
                        .map(|s| format!("{:+.1}±{:.1}", s.mean, s.std))
                        .unwrap_or_else(|| "-".into())
                })
                .collect();
            let _ = writeln!(md, "| | {m} | {} |", cells.join(" | "));
            let _ = writeln!(
                text,
                "  {m:<13} {}",
                cells.iter().map(|c| format!("{c:>14}")).collect::<String>()
            );
            let failed = cs.iter().filter(|c| c.error.is_some()).count();
            if failed > 0 {
                let _ = writeln!(
                    text,
                    "    {failed} seed(s) failed: {}",
                    cs.iter().find_map(|c| c.error.clone()).unwrap_or_default()
                );
            }
        }
    }
    let _ = writeln!(md, "\n## Coverage of the 95 % intervals\n");
    let _ = writeln!(md, "| method | in-band rows {IN_BAND_ROWS:?}: ordinary | coloured | all rows: ordinary | coloured |");
    let _ = writeln!(md, "|---|---:|---:|---:|---:|");
    let _ = writeln!(
        text,
        "\ncoverage of the 95 % intervals (ordinary / coloured standard errors)"
    );
    for (m, report) in &per_method {
        let groups = group(report);
        let in_band: Vec<&aeroid::runcmd::CaseSummary> = IN_BAND_ROWS
            .iter()
            .flat_map(|&r| groups[r - 1].1.iter().copied())
            .collect();
        let all: Vec<&aeroid::runcmd::CaseSummary> = report.cases.iter().collect();
        let (bo, bc, _) = coverage(&in_band);
        let (ao, ac, _) = coverage(&all);
        let _ = writeln!(
            md,
            "| {m} | {:.2} | {:.2} | {:.2} | {:.2} |",
            bo, bc, ao, ac
        );
        let _ = writeln!(
            text,
            "  {m:<13} in band {bo:.2} / {bc:.2}   all rows {ao:.2} / {ac:.2}"
        );
    }
    // The criteria of the methods issue, on the in-band rows.
    let _ = writeln!(md, "\n## In-band rows against the paper\n");
    let _ = writeln!(text, "\nin-band rows {IN_BAND_ROWS:?}: cells where a method's |mean error| is not below the paper's");
    for (m, report) in &per_method {
        let groups = group(report);
        let mut worse = Vec::new();
        for &r in &IN_BAND_ROWS {
            for (k, p) in TABLE1_PARAMS.iter().enumerate() {
                let paper_v = paper.table1.row[r - 1].relative_error_pct[k];
                match param_stats(&groups[r - 1].1, p) {
                    Some(s) if s.mean.abs() < paper_v.abs() => {}
                    Some(s) => worse.push(format!("row {r} {p} {:+.1} vs {:+.1}", s.mean, paper_v)),
                    None => worse.push(format!("row {r} {p}: no estimate")),
                }
            }
        }
        let line = if worse.is_empty() {
            "every cell below the paper's".to_string()
        } else {
            worse.join("; ")
        };
        let _ = writeln!(md, "- `{m}`: {line}");
        let _ = writeln!(text, "  {m:<13} {line}");
    }
    if let Some((_, oe)) = per_method.iter().find(|(m, _)| *m == "output-error") {
        let groups = group(oe);
        let mut over = Vec::new();
        for &r in &IN_BAND_ROWS {
            for p in ["Z_alpha", "M_alpha", "M_q", "M_de"] {
                if let Some(s) = param_stats(&groups[r - 1].1, p) {
                    if s.mean.abs() >= 2.0 {
                        over.push(format!("row {r} {p} {:+.2}", s.mean));
                    }
                }
            }
        }
        let line = if over.is_empty() {
            "output error below 2 % for Z_alpha, M_alpha, M_q, M_de in every in-band row"
                .to_string()
        } else {
            format!("output error at or above 2 %: {}", over.join("; "))
        };
        let _ = writeln!(md, "\n{line}.");
        let _ = writeln!(text, "\n{line}");
    }
    print!("{text}");
    if !no_write {
        std::fs::write(root.join("docs/table1-methods.md"), md)
            .context("writing docs/table1-methods.md")?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Table1 {
            seeds,
            no_write,
            methods: Some(m),
            ..
        } => {
            if m != "all" {
                eprintln!("xtask: --methods takes `all`");
                return ExitCode::from(2);
            }
            match methods_all(seeds, no_write) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("xtask: error: {e:#}");
                    ExitCode::from(2)
                }
            }
        }
        Cmd::Table1 {
            seeds,
            json,
            method,
            no_write,
            methods: None,
        } => match table1(seeds, json, method, no_write) {
            Ok(true) => ExitCode::SUCCESS,
            Ok(false) => {
                eprintln!("xtask: a required conclusion (1, 3, 4 or 5) does not hold in our model (see above)");
                ExitCode::from(1)
            }
            Err(e) => {
                eprintln!("xtask: error: {e:#}");
                ExitCode::from(2)
            }
        },
    }
}
