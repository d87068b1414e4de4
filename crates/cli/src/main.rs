//! `aeroid`: identification of longitudinal aerodynamic derivatives of a fly-by-wire airliner.
//!
//! The binary only: the command line (clap), one file per subcommand under `commands/`,
//! file writing ([`fsio`]), signals ([`interrupt`]) and exit statuses ([`error`]: 0 done,
//! 1 a run-time failure, 2 bad input, 130/143/129 ended by SIGINT/SIGTERM/SIGHUP). The work
//! is the libraries':
//! `campaign` (files to plans, the pipeline, runs) and `report` (rendering).

mod alloc;
mod commands;
mod error;
mod fsio;
mod interrupt;

/// glibc's allocator, with each thread's heap advised for huge pages ([`alloc`]).
#[global_allocator]
static ALLOCATOR: alloc::HeapAdvising = alloc::HeapAdvising;

use campaign::Method;
use clap::{CommandFactory, Parser, Subcommand};
use error::{input_error, is_input_error, one_line};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "aeroid",
    version,
    about = "Longitudinal aerodynamic parameter identification for fly-by-wire airliners"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Trim the campaign's airplane; print derivatives and modes.
    Trim {
        /// Campaign TOML file.
        campaign: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write the virtual flight-test record of one case as CSV.
    Simulate {
        /// Campaign TOML file.
        campaign: PathBuf,
        /// Case id (`row01`, ... or the campaign's `id = "..."`), or its full name.
        #[arg(long)]
        case: String,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
        /// Write the noise-free truth, with qdot and alphadot.
        #[arg(long)]
        truth: bool,
        /// Noise seed (default: the campaign's).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Run every case of a campaign: virtual flight test, identification, validation.
    Run {
        /// Campaign TOML file.
        campaign: PathBuf,
        /// Output directory for report.json, report.md and one directory per case, named by
        /// its id (`row01`, ...; `row01_seed2` with several seeds): its tables, record and plots.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Noise seeds per case (seed, seed+1, ...).
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Identification method (default: the campaign's, `ls` unless it says otherwise).
        #[arg(long, value_enum)]
        method: Option<MethodArg>,
        /// Flight record per case under --out: `csv` (default, record.csv at sensor
        /// precision, 6 significant digits) or `none`.
        #[arg(long, value_enum, value_name = "FORMAT")]
        records: Option<RecordsArg>,
        /// Plots per case under --out: `svg` (default) or `none`.
        #[arg(long, value_enum, value_name = "FORMAT")]
        plots: Option<PlotsArg>,
    },
    /// Design the excitation (Section 4 of the paper): signal type, sweep band, amplitude, duration.
    Design {
        /// Campaign TOML file.
        campaign: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write the SVG figures (Fig. 7, 8, 9 of the paper) into this directory.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// Validate an identified model against CCAR-60 objective tests.
    Validate {
        /// Campaign TOML file (with --case), or an identification TOML file (with --against).
        file: PathBuf,
        /// Case of the campaign to identify and validate: its id (`row01`, ...) or full name.
        #[arg(long)]
        case: Option<String>,
        /// Measured flight record (CSV) to validate the identified model against.
        #[arg(long)]
        against: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write the overlay plots (SVG) and a self-contained `report.html` (the validation
        /// tables and the plots inline) into this directory.
        #[arg(long)]
        plots: Option<PathBuf>,
        /// Tolerance set (TOML) for --against (default: configs/tolerances/ccar60.toml's values);
        /// a campaign names its own in its `[validation]` table.
        #[arg(long)]
        tolerances: Option<PathBuf>,
        /// Exit 0 even when the validation fails (default: exit status 1).
        #[arg(long)]
        no_fail: bool,
    },
    /// Check the kinematic consistency of the records of an identification file (alpha-vane
    /// lever arm, rate and specific-force biases) before identifying from them.
    Compat {
        /// Identification file (TOML); its `[data]` table names the records and their columns.
        ident: PathBuf,
        /// JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Identify derivatives from flight-test records (IDENT.toml next to the CSV files).
    Identify {
        /// Identification TOML file.
        ident: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Method (default: the file's `method`, `ls` unless it says otherwise).
        #[arg(long, value_enum)]
        method: Option<MethodArg>,
        /// Write the fit plots into this directory: per equation (output error: per matched
        /// output) measured vs model and the residual (`fit-EQ.svg`), the residual
        /// autocorrelation with its ±1.96/sqrt(N) band (`residual-acf-EQ.svg`), and the
        /// estimates with ±2 std error bars (`estimates.svg`); each SVG with its data as CSV.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// Write a commented template of an identification or campaign file (never overwrites).
    Init {
        /// Which file: `identify` or `campaign`.
        kind: commands::init::Kind,
        /// Output file (default: identify.toml or campaign.toml here).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the shell completion script (e.g. `aeroid completions bash > ~/.local/share/bash-completion/completions/aeroid`).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff), or write one page per subcommand into a folder.
    Man {
        /// Write aeroid.1 and aeroid-SUBCOMMAND.1 into this folder.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// The identification methods as `--method` values (`--help` lists them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum MethodArg {
    /// Equation-error least squares.
    Ls,
    /// Output-error maximum likelihood.
    OutputError,
    /// Fourier-transform regression.
    Ftr,
    /// Instrumental variables (the loaded excitation of a campaign, or `[iv] instruments`).
    Iv,
    /// Filter error: output error with process noise (turbulence), linear model.
    FilterError,
}

/// `run --records` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum RecordsArg {
    /// No flight record.
    None,
    /// record.csv per case.
    Csv,
}

/// `run --plots` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum PlotsArg {
    /// No plot.
    None,
    /// validation-TEST.svg per test, time_histories.svg and spectra.svg per case.
    Svg,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Ls => Method::Ls,
            MethodArg::OutputError => Method::OutputError,
            MethodArg::Ftr => Method::Ftr,
            MethodArg::Iv => Method::Iv,
            MethodArg::FilterError => Method::FilterError,
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<String> {
    match cli.command {
        Command::Trim { campaign, json } => commands::trim::run(&campaign, json),
        Command::Simulate {
            campaign,
            case,
            out,
            truth,
            seed,
        } => commands::simulate::run(&campaign, &case, &out, truth, seed),
        Command::Run {
            campaign,
            out,
            json,
            seeds,
            quiet,
            method,
            records,
            plots,
        } => {
            use std::io::IsTerminal;
            if out.is_none() && (records.is_some() || plots.is_some()) {
                return Err(input_error(
                    "--records and --plots choose what run writes under --out DIR: give --out",
                ));
            }
            let opts = commands::run::Options {
                out,
                json,
                seeds,
                quiet: quiet || !std::io::stderr().is_terminal(),
                method: method.map(Method::from),
                files: report::run::CaseFileOptions {
                    records: match records {
                        Some(RecordsArg::None) => report::run::RecordFormat::None,
                        Some(RecordsArg::Csv) | None => report::run::RecordFormat::Csv,
                    },
                    plots: match plots {
                        Some(PlotsArg::None) => report::run::PlotFormat::None,
                        Some(PlotsArg::Svg) | None => report::run::PlotFormat::Svg,
                    },
                },
            };
            commands::run::run(&campaign, &opts)
        }
        Command::Design {
            campaign,
            json,
            plots,
        } => commands::design::run(&campaign, json, plots.as_deref()),
        Command::Validate {
            file,
            case,
            against,
            json,
            plots,
            tolerances,
            no_fail,
        } => match (case, against) {
            (Some(_), None) if tolerances.is_some() => Err(input_error(
                "--tolerances applies to --against; a campaign names its tolerance set in [validation]",
            )),
            (Some(c), None) => {
                commands::validate::case(&file, &c, json, plots.as_deref(), no_fail)
            }
            (None, Some(csv)) => commands::validate::against(
                &file,
                &csv,
                json,
                plots.as_deref(),
                tolerances.as_deref(),
                no_fail,
            ),
            _ => Err(input_error(
                "validate needs either --case ID (campaign) or --against FLIGHT.csv (identification file)",
            )),
        },
        Command::Compat { ident, json } => commands::compat::run(&ident, json),
        Command::Identify {
            ident,
            json,
            method,
            plots,
        } => commands::identify::run(&ident, json, method.map(Method::from), plots.as_deref()),
        Command::Init { kind, out } => commands::init::run(kind, out.as_deref()),
        Command::Completions { shell } => commands::completions::run(shell, Cli::command()),
        Command::Man { out } => commands::man::run(Cli::command(), out.as_deref()),
    }
}

fn main() -> ExitCode {
    alloc::tune();
    alloc::advise_main_heap();
    interrupt::install();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(text) => {
            let mut out = std::io::stdout().lock();
            if out
                .write_all(text.as_bytes())
                .and_then(|_| out.flush())
                .is_err()
            {
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(e) if e.downcast_ref::<error::FailedVerdict>().is_some() => {
            let v = e.downcast_ref::<error::FailedVerdict>().expect("checked");
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(v.report.as_bytes()).and_then(|_| out.flush());
            eprintln!("aeroid: {}", v.summary);
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("aeroid: error: {}", one_line(&e));
            if is_input_error(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
