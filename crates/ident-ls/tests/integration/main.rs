//! The integration tests of `ident-ls`, one test binary (one link of the faer-heavy crate):
//! each module is one former test file; `support` holds the shared ATTAS fixtures.

mod attas;
mod compat;
mod coverage;
mod expr;
mod filter_error;
mod io;
mod lagsum;
mod mat;
mod methods_attas;
mod methods_ftr;
mod methods_iv;
mod methods_output_error;
mod nonlinear;
mod open_model;
mod output_error_colored;
mod quality;
mod scatter;
mod structure;
mod support;
mod synthetic;
mod unstable;
