//! # campaign: aeroid's campaigns and identification files, as a library
//!
//! The user's files become validated plans here (checked once, then trusted, as linfa's
//! parameters are), and the method of Zhao et al. (2013, Fig. 4) runs on them: trim and
//! linearise the airplane, fly each case's excitation through the fly-by-wire law
//! (`fcs-law`), identify the derivatives (`ident-ls`, any [`Method`]), and validate the
//! identified model with the CCAR-60 objective tests (`ccar60-validate`).
//!
//! * [`load_campaign`] / [`Plan`]: a campaign file (aircraft, trim, law, sensors, cases,
//!   identification, validation) -> a validated plan; [`load_aircraft`], [`load_tolerances`].
//! * [`ident::load`] / [`LoadedIdent`]: an identification file and its CSV records.
//! * [`Method`]: the identification methods, one dispatch ([`method::estimate`]).
//! * [`pipeline`]: one case ([`pipeline::fly_and_identify`], [`pipeline::validate_case`]),
//!   the flights of several at once ([`pipeline::fly_batch`], then
//!   [`pipeline::identify_flight`] each), the trim summary, the simulation of one case, the
//!   excitation design.
//! * [`run_plan`]: every case and seed in parallel (flown four at a time), progress and
//!   per-case output through a [`RunObserver`]; the [`Report`] of summaries.
//! * [`validate`]: one case's validation; an identified model against a measured flight.
//! * [`table1`]: the reproduction of the paper's Table 1 and its five conclusions.
//! * [`paper`]: the paper's published figures (`configs/paper/tables.toml`).
//!
//! Nothing here prints or writes a file: rendering is the `report` crate's, file writing and
//! exit codes the binary's. Errors are one [`CampaignError`], whose
//! [`CampaignError::is_input`] tells bad input (exit status 2) from a run-time failure.
//!
//! ```
//! use campaign::{load_campaign, run_plan, RunOptions, Silent};
//! let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
//!     .join("../../configs/campaigns/table1.toml");
//! let plan = load_campaign(&path)?;
//! assert_eq!(plan.cases.len(), 12);
//! let mut one = plan.clone();
//! one.cases.truncate(1);
//! let (report, _) = run_plan(&one, &RunOptions::default(), &Silent)?;
//! let m_alpha = &report.cases[0].parameters["M_alpha"];
//! assert!(m_alpha.relative_error_pct.unwrap().abs() < 20.0);
//! # Ok::<(), campaign::CampaignError>(())
//! ```
#![deny(missing_docs)]

mod aircraft;
pub mod error;
pub mod ident;
pub mod method;
mod modelfile;
pub mod paper;
pub mod pipeline;
mod plan;
pub mod run;
pub mod structure_study;
pub mod table1;
mod tomlutil;
pub mod validate;

pub use aircraft::{load_aircraft, MAX_NAME_CHARS};
pub use error::{CampaignError, Result};
pub use ident::LoadedIdent;
pub use method::Method;
pub use pipeline::{CaseOutcome, ExcitationReport, ParameterReport, Reference, TrimSummary};
pub use plan::{
    check_case_id, default_case_id, default_equations, load_campaign, load_tolerances, CasePlan,
    Plan, ValidationPlan, BYTES_PER_SAMPLE, MAX_CASE_ID_CHARS, MAX_CASE_MEMORY_BYTES,
    MAX_SAMPLES_PER_CASE, MIN_SHORT_PERIOD_WINDOW_S, NOISE_COLUMNS,
};
pub use run::{run_plan, CaseSummary, EquationSummary, Report, RunObserver, RunOptions, Silent};
pub use tomlutil::{fmt_value, MAX_TOML_BYTES};
