//! `cargo xtask`: reproductions of the paper's results, a thin caller of the `campaign`
//! (computation) and `report` (rendering) libraries.
//!
//! `cargo xtask table1 [--seeds N] [--json] [--method M] [--write] [--aircraft rss]` runs
//! `configs/campaigns/table1.toml` (or `table1-rss.toml`, the statically unstable variant), prints our Table 1 beside the paper's and evaluates the
//! paper's five conclusions on our numbers (root-mean-square relative error over the seeds).
//!
//! `cargo xtask structure [--seeds N] [--json] [--write]` runs
//! `configs/campaigns/large-amplitude.toml` with and without its structure search
//! (`campaign::structure_study`) and writes docs/large-amplitude.md with `--write`.

use anyhow::Context;
use campaign::paper::load as load_paper;
use campaign::table1::{failures, reproduce};
use campaign::{load_campaign, Method};
use clap::{Parser, Subcommand};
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
        /// Rewrite docs/table1.md (or the page of `--aircraft` / `--method` / `--methods`);
        /// without it nothing under docs/ is touched.
        #[arg(long)]
        write: bool,
        /// `all`: every identification method side by side per row, with the coverage of
        /// their 95 % intervals (writes docs/table1-methods.md).
        #[arg(long)]
        methods: Option<String>,
        /// `research-airliner` (default, `configs/campaigns/table1.toml`) or `rss` (the
        /// statically unstable variant, `configs/campaigns/table1-rss.toml`, written to
        /// docs/table1-rss.md).
        #[arg(long, default_value = DEFAULT_AIRCRAFT)]
        aircraft: String,
        /// Keep the campaign's sensor noise on this channel only (`airspeed`, `alpha`, `q`,
        /// `theta`, `altitude`, `ax`, `az`, `axk`, `nz`, `elevator`), the others noise-free:
        /// which sensor's noise makes which error (docs/table1-discussion.md). Not with
        /// `--write`.
        #[arg(long)]
        noise_only: Option<String>,
    },
    /// The paper's Figs. 7-10 and Table 2 regenerated from the bundled campaign, with a page
    /// that puts each beside the paper's caption (docs/figures/README.md).
    Figures {
        /// Write docs/figures/ (without it the page is printed and nothing is written).
        #[arg(long)]
        write: bool,
        /// The case whose identified model Fig. 10 and Table 2 validate.
        #[arg(long, default_value = "row02")]
        case: String,
    },
    /// Structure determination at large amplitude: the selected terms and the linear model
    /// beside the selected one (configs/campaigns/large-amplitude.toml).
    Structure {
        /// Noise seeds per case.
        #[arg(long, default_value_t = 10)]
        seeds: u64,
        /// Print JSON instead of Markdown.
        #[arg(long)]
        json: bool,
        /// Rewrite docs/large-amplitude.md (only for the default campaign, with noise);
        /// without it nothing under docs/ is touched.
        #[arg(long)]
        write: bool,
        /// Another campaign with candidates (a path from the workspace root).
        #[arg(long, default_value = "configs/campaigns/large-amplitude.toml")]
        campaign: String,
        /// Fly without sensor noise (what the structure does, separated from the noise).
        #[arg(long)]
        noise_free: bool,
    },
}

const STRUCTURE_CAMPAIGN: &str = "configs/campaigns/large-amplitude.toml";

fn structure(
    seeds: u64,
    json: bool,
    write: bool,
    file: &str,
    noise_free: bool,
) -> anyhow::Result<()> {
    if write && (file != STRUCTURE_CAMPAIGN || noise_free) {
        anyhow::bail!(
            "--write writes docs/large-amplitude.md from the default campaign with its noise only"
        );
    }
    let root = workspace_root();
    let mut plan = load_campaign(&root.join(file))?;
    if noise_free {
        plan.noise.std.iter_mut().for_each(|s| *s = 0.0);
        plan.noise_columns.clear();
    }
    let study = campaign::structure_study::structure_study(&plan, seeds)?;
    let mut command = "cargo xtask structure".to_string();
    if seeds != 10 {
        command.push_str(&format!(" --seeds {seeds}"));
    }
    if file != STRUCTURE_CAMPAIGN {
        command.push_str(&format!(" --campaign {file}"));
    }
    if noise_free {
        command.push_str(" --noise-free");
    }
    if write {
        command.push_str(" --write");
    }
    let md = report::structure_study::markdown(&study, &command);
    if write {
        write_atomic(&root.join("docs/large-amplitude.md"), md.as_bytes())
            .context("writing docs/large-amplitude.md")?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&study)?);
    } else {
        print!("{md}");
    }
    Ok(())
}

/// The `--aircraft` of `configs/campaigns/table1.toml`.
const DEFAULT_AIRCRAFT: &str = "research-airliner";

/// The campaign file and the doc stem of `--aircraft`.
fn campaign_of(aircraft: &str) -> anyhow::Result<(&'static str, &'static str)> {
    match aircraft {
        "research-airliner" => Ok(("configs/campaigns/table1.toml", "table1")),
        "rss" => Ok(("configs/campaigns/table1-rss.toml", "table1-rss")),
        other => anyhow::bail!("--aircraft `{other}`: expected `research-airliner` or `rss`"),
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn table1(
    seeds: u64,
    json: bool,
    method: Option<Method>,
    write: bool,
    aircraft: &str,
    noise_only: Option<&str>,
) -> anyhow::Result<bool> {
    let root = workspace_root();
    let (file, stem) = campaign_of(aircraft)?;
    let mut plan = load_campaign(&root.join(file))?;
    if let Some(name) = noise_only {
        anyhow::ensure!(
            !write,
            "--noise-only changes the campaign: it does not write docs (drop --write)"
        );
        plan = plan.with_noise_only(name)?;
    }
    let paper = load_paper(&root.join("configs/paper/tables.toml"))?;
    let (out, report) = reproduce(&plan, &paper, seeds, method)?;
    let failures = failures(&report);
    // The command that regenerates the page names the flags it was given.
    let command = report::table1::generated_by(
        seeds,
        method.map(|m| m.name()),
        (aircraft != DEFAULT_AIRCRAFT).then_some(aircraft),
    );
    let md = report::table1::markdown(&out, &report.reference, &failures, &command);
    if write {
        let name = if out.method == plan.method {
            format!("{stem}.md")
        } else {
            format!("{stem}-{}.md", out.method)
        };
        write_atomic(&root.join("docs").join(&name), md.as_bytes())
            .with_context(|| format!("writing docs/{name}"))?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", report::table1::text(&out));
        for f in &failures {
            println!("  failed: {f}");
        }
    }
    Ok(out.required_hold())
}

fn figures(write: bool, case: &str) -> anyhow::Result<()> {
    let root = workspace_root();
    let plan = load_campaign(&root.join("configs/campaigns/table1.toml"))?;
    let paper = load_paper(&root.join("configs/paper/tables.toml"))?;
    let design = campaign::pipeline::design(&plan)?;
    let v = campaign::validate::validate_campaign_case(&plan, case)?;
    let command = if case == "row02" {
        "cargo xtask figures --write".to_string()
    } else {
        format!("cargo xtask figures --case {case} --write")
    };
    let files = report::paper_figures::render(&design, &v, &paper, &command)?;
    let dir = root.join("docs/figures");
    for f in &files {
        if write {
            std::fs::create_dir_all(&dir).context("creating docs/figures")?;
            let path = dir.join(&f.path);
            write_atomic(&path, &f.bytes).with_context(|| format!("writing {}", path.display()))?;
            println!("wrote docs/figures/{}", f.path.display());
        } else if f.path == Path::new("README.md") {
            print!("{}", String::from_utf8_lossy(&f.bytes));
        }
    }
    Ok(())
}

fn methods_all(seeds: u64, write: bool) -> anyhow::Result<()> {
    let root = workspace_root();
    let plan = load_campaign(&root.join("configs/campaigns/table1.toml"))?;
    let paper = load_paper(&root.join("configs/paper/tables.toml"))?;
    let per_method = campaign::table1::every_method(&plan, seeds)?;
    let (md, text) = report::table1::every_method(&plan, &paper, seeds, &per_method);
    print!("{text}");
    if write {
        write_atomic(&root.join("docs/table1-methods.md"), md.as_bytes())
            .context("writing docs/table1-methods.md")?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Figures { write, case } => match figures(write, &case) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("xtask: error: {e:#}");
                ExitCode::from(2)
            }
        },
        Cmd::Structure {
            seeds,
            json,
            write,
            campaign,
            noise_free,
        } => match structure(seeds, json, write, &campaign, noise_free) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("xtask: error: {e:#}");
                ExitCode::from(2)
            }
        },
        Cmd::Table1 {
            seeds,
            write,
            methods: Some(m),
            ..
        } => {
            if m != "all" {
                eprintln!("xtask: --methods takes `all`");
                return ExitCode::from(2);
            }
            match methods_all(seeds, write) {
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
            write,
            methods: None,
            aircraft,
            noise_only,
        } => match method
            .as_deref()
            .map(Method::parse)
            .transpose()
            .map_err(anyhow::Error::msg)
            .and_then(|m| table1(seeds, json, m, write, &aircraft, noise_only.as_deref()))
        {
            Ok(true) => ExitCode::SUCCESS,
            Ok(false) => {
                eprintln!("xtask: a required conclusion (1-fbw, 2, 3, 4 or 5) does not hold in our model (see above)");
                ExitCode::from(1)
            }
            Err(e) => {
                eprintln!("xtask: error: {e:#}");
                ExitCode::from(2)
            }
        },
    }
}

/// Writes `bytes` to `path` through a temporary file beside it and a rename, so an
/// interrupted run leaves the old file or the new one, never a truncated one.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".xtask-tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
