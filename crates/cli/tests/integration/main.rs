//! The integration tests of the `aeroid` binary and of the libraries it runs, in one test
//! binary (ripgrep's pattern): one link instead of one per file.

mod bad_input;
mod case_ids;
mod compat_cmd;
mod completions_man;
mod configs;
mod determinism;
mod file_kinds_and_hints;
mod fuzz_readers;
mod guards;
mod html_report;
mod identification_files;
mod init_cmd;
mod interrupt;
mod json_schema;
mod limits;
mod mat_files;
mod methods;
mod model_files;
mod multisine;
mod outputs;
mod paper_figures;
mod pipeline;
mod rendered;
mod scale;
mod structure_study;
mod support;
mod table1_extra;
mod validate_cmd;
