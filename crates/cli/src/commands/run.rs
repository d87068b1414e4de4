//! `aeroid run CAMPAIGN [--out DIR [--records none|csv] [--plots none|svg]] [--json]
//! [--seeds N] [--quiet] [--method M]`: every case (and seed) through the whole method, in
//! parallel; with `--out DIR` each case's files (in a directory named by the case's id,
//! [`campaign::run::case_dir`]), then `report.md` and `report.json`, into a staging
//! directory beside DIR that replaces DIR when the run is complete
//! ([`crate::fsio::Staging`]): DIR holds the whole previous run or the whole new one.

use super::{campaign_inputs, canonical, write_files};
use crate::error::input_error;
use crate::fsio::{resolve_out, write_atomic, Staging};
use campaign::run::case_dir;
use campaign::{
    run_plan, CampaignError, CaseOutcome, CaseSummary, Method, Plan, Reference, RunObserver,
    RunOptions,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Options of `aeroid run`.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output directory (report, per-case records and plots).
    pub out: Option<PathBuf>,
    /// Print the report as JSON.
    pub json: bool,
    /// Noise seeds per case.
    pub seeds: u64,
    /// No progress bar.
    pub quiet: bool,
    /// Identification method (overrides the campaign's).
    pub method: Option<Method>,
    /// The records and plots written per case under `out`.
    pub files: report::run::CaseFileOptions,
}

/// Writes each finished case's files under `--out` and moves the progress bar.
struct CaseWriter<'a> {
    plan: &'a Plan,
    out: Option<&'a Path>,
    seeds: u64,
    quiet: bool,
    files: report::run::CaseFileOptions,
    bar: OnceLock<ProgressBar>,
}

impl CaseWriter<'_> {
    fn bar(&self) -> Option<&ProgressBar> {
        self.bar.get()
    }
}

/// A failure of the binary's own work (a directory, a file) inside a run, as the run's error.
fn as_campaign_error(e: anyhow::Error) -> CampaignError {
    if crate::error::is_input_error(&e) {
        CampaignError::Input(crate::error::one_line(&e))
    } else {
        CampaignError::Failed(format!("{e:#}"))
    }
}

impl RunObserver for CaseWriter<'_> {
    fn started(&self, jobs: usize) -> campaign::Result<()> {
        let bar = if self.quiet || jobs < 2 {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::with_draw_target(Some(jobs as u64), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {elapsed_precise}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        };
        let _ = self.bar.set(bar);
        Ok(())
    }

    fn case_done(
        &self,
        index: usize,
        outcome: &CaseOutcome,
        summary: &CaseSummary,
        reference: &Reference,
    ) -> campaign::Result<()> {
        if let Some(dir) = self.out {
            let case = &self.plan.cases[index];
            let name = case_dir(&case.id, outcome.seed, self.seeds);
            let files = report::run::case_files(&name, outcome, summary, reference, &self.files)
                .map_err(|e| CampaignError::Failed(e.to_string()))?;
            crate::fsio::create_dir_all(&dir.join(&name)).map_err(as_campaign_error)?;
            write_files(dir, &files).map_err(as_campaign_error)?;
        }
        if let Some(b) = self.bar() {
            b.inc(1);
        }
        Ok(())
    }
}

/// Runs the campaign ([`campaign::run_plan`]), writes the case files and the reports under
/// `--out`, and returns the text (or JSON) to print.
pub fn run(path: &Path, opts: &Options) -> anyhow::Result<String> {
    let plan = campaign::load_campaign(path)?;
    campaign::run::check_seeds(&plan, opts.seeds)?;
    let staging = match &opts.out {
        Some(out) => Some(Staging::begin(&checked_out_dir(out, &plan)?)?),
        None => None,
    };
    let writer = CaseWriter {
        plan: &plan,
        out: staging.as_ref().map(Staging::path),
        seeds: opts.seeds,
        quiet: opts.quiet,
        files: opts.files,
        bar: OnceLock::new(),
    };
    let run_opts = RunOptions {
        seeds: opts.seeds,
        method: opts.method,
        validate: true,
        // The validation overlays are kept only for the plots.
        keep_traces: opts.out.is_some() && opts.files.plots == report::run::PlotFormat::Svg,
    };
    let result = run_plan(&plan, &run_opts, &writer);
    if let Some(b) = writer.bar() {
        b.finish_and_clear();
    }
    drop(writer);
    let (summary, _) = result?;
    // Each rendering only when it is printed or written (the JSON of Table 1 is 40 % of the
    // main thread's serial work after the cases); the paper's tables only for text and files.
    let paper = if !opts.json || staging.is_some() {
        campaign::paper::load_for(path)
    } else {
        None
    };
    let json_text = if opts.json || staging.is_some() {
        report::run::json(&summary)?
    } else {
        String::new()
    };
    if let Some(staging) = staging {
        let dir = staging.path();
        write_atomic(
            &dir.join("report.md"),
            report::run::render_markdown(&summary, paper.as_ref()).as_bytes(),
        )?;
        write_atomic(&dir.join("report.json"), json_text.as_bytes())?;
        write_atomic(
            &dir.join("report.html"),
            html_page(
                &plan,
                &summary,
                &report::run::summary_markdown(&summary, paper.as_ref()),
                dir,
                opts.seeds,
            )?
            .as_bytes(),
        )?;
        staging.commit()?;
    }
    let mut s = if opts.json {
        json_text
    } else {
        report::run::render_text(&summary, paper.as_ref())
    };
    if let (Some(dir), false) = (&opts.out, opts.json) {
        let _ = writeln!(s, "\nreport written to {}", dir.display());
    }
    Ok(s)
}

/// `report.html`: the Markdown summary `text` and, per case in campaign order, the Markdown reports and
/// SVG figures just written to its directory under `dir` (read back, so the page shows what
/// the run wrote, whatever `--records` and `--plots` chose).
fn html_page(
    plan: &Plan,
    summary: &campaign::Report,
    text: &str,
    dir: &Path,
    seeds: u64,
) -> anyhow::Result<String> {
    let mut cases = Vec::new();
    // With several seeds only each case's first seed has its figures inline (the page
    // would otherwise grow with the seeds: about 1 MB of SVG per case); the others say where
    // theirs are.
    let mut inlined = std::collections::BTreeSet::new();
    for c in &summary.cases {
        let anchor = case_dir(&c.id, c.seed, seeds);
        let inline_figures = inlined.insert(c.id.clone());
        let mut case = report::html::HtmlCase {
            title: format!("{}: {} (seed {})", c.id, c.name, c.seed),
            anchor: anchor.clone(),
            ..Default::default()
        };
        let mut files: Vec<PathBuf> = match std::fs::read_dir(dir.join(&anchor)) {
            Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
            Err(_) => Vec::new(),
        };
        files.sort();
        let mut figures_elsewhere = false;
        for f in files {
            let name = f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            match f.extension().and_then(|e| e.to_str()) {
                Some("md") => case.texts.push((name, std::fs::read_to_string(&f)?)),
                Some("svg") if inline_figures => {
                    case.svgs.push((name, std::fs::read_to_string(&f)?))
                }
                Some("svg") => figures_elsewhere = true,
                _ => {}
            }
        }
        if figures_elsewhere {
            case.texts.push((
                "figures".into(),
                format!("The figures of this seed are in `{anchor}/`; the page shows those of the case's first seed."),
            ));
        }
        cases.push(case);
    }
    Ok(report::html::run_page(&plan.name, text, &cases))
}

/// The directory `run --out OUT` replaces: OUT, or the directory a symbolic link OUT points
/// to (written through, the link kept). Refused (input errors naming OUT): an OUT that exists
/// and is not a directory, that is or contains the current directory (`--out .`, `--out ..`),
/// or that contains one of the campaign's input files (they would be replaced).
fn checked_out_dir(out: &Path, plan: &Plan) -> anyhow::Result<PathBuf> {
    let target = resolve_out(out)?;
    if let Ok(m) = std::fs::metadata(&target) {
        if !m.is_dir() {
            return Err(input_error(format!(
                "{}: exists and is not a directory; --out names the run's directory",
                out.display()
            )));
        }
    }
    let canon = canonical(&target);
    if let Ok(cwd) = std::env::current_dir() {
        if canonical(&cwd).starts_with(&canon) {
            return Err(input_error(format!(
                "{}: --out is the current directory or contains it; the run replaces its \
                 --out directory as a whole: name a new directory",
                out.display()
            )));
        }
    }
    for input in campaign_inputs(plan) {
        if canonical(&input).starts_with(&canon) {
            return Err(input_error(format!(
                "{}: --out contains the input file {}; the run replaces its --out directory \
                 as a whole: name another directory",
                out.display(),
                input.display()
            )));
        }
    }
    if target.is_dir() {
        // The run replaces the directory as a whole: only an earlier run's (it has
        // report.json) or an empty one.
        let empty = std::fs::read_dir(&target).is_ok_and(|mut d| d.next().is_none());
        if !empty && !target.join("report.json").is_file() {
            return Err(input_error(format!(
                "{}: exists and is not the output of an aeroid run (no report.json); the run \
                 replaces its --out directory as a whole: name a new or empty directory",
                out.display()
            )));
        }
    }
    Ok(canon)
}
