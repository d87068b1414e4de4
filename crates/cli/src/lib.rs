//! # aeroid (library half of the command-line tool)
//!
//! Campaign files, orchestration, reports and plots. This crate holds no physics: it reads
//! the user's TOML and CSV files into validated plans, calls the library crates
//! (`aero-model`, `fcs-law`, `excitation`, `ident-ls`, `spectral`, `ccar60-validate`) and
//! writes what they return. The `aeroid` binary is a thin `clap` front end over it, and
//! `cargo xtask` calls it directly.
//!
//! ```
//! use aeroid::campaign::load_campaign;
//! let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/campaigns/table1.toml");
//! let plan = load_campaign(&dir).unwrap();
//! assert_eq!(plan.cases.len(), 12);
//! ```
#![deny(missing_docs)]

pub mod campaign;
pub mod commands;
pub mod compatcmd;
pub mod designcmd;
pub mod error;
pub mod fsio;
pub mod identfile;
pub mod interrupt;
pub mod methods;
pub mod paper;
pub mod pipeline;
pub mod plot;
pub mod recordcsv;
pub mod report;
pub mod runcmd;
pub mod spectra;
pub mod tomlutil;
pub mod validatecmd;

pub use error::InputError;
