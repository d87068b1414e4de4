//! # aeroid (library half of the command-line tool)
//!
//! Campaign files, orchestration, reports and plots. This crate holds no physics: it reads
//! the user's TOML and CSV files into validated plans, calls the library crates
//! (`aero-model`, `fcs-law`, `excitation`, `ident-ls`, `spectral`, `ccar60-validate`) and
//! writes what they return. The `aeroid` binary is a thin `clap` front end over it, and
//! `cargo xtask` calls it directly.
#![deny(missing_docs)]

pub mod error;
pub mod fsio;
pub mod identfile;
pub mod plot;

pub use error::InputError;
