//! Error classification for the command line: bad input exits with status 2.

use std::fmt;

/// A problem with what the user gave us (a file, a key, a row, a flag). The binary prints
/// it on one line and exits with status 2. Everything else is an internal error (status 1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Builds an `anyhow::Error` carrying an [`InputError`].
pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

/// True when `err` (or any error in its chain) is an [`InputError`].
pub fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain()
        .any(|e| e.downcast_ref::<InputError>().is_some())
}

/// The first line of an error message, with its `InputError` text preferred.
pub fn one_line(err: &anyhow::Error) -> String {
    let s = match err.chain().find_map(|e| e.downcast_ref::<InputError>()) {
        Some(ie) => ie.0.clone(),
        None => format!("{err:#}"),
    };
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}
