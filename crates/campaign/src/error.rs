//! The one error type of the crate, [`CampaignError`], and its split into bad input (the
//! user's files, keys, rows and options: exit status 2 in the binary) and run-time failures.

use std::fmt;

/// What went wrong in a campaign, an identification or a validation.
///
/// [`CampaignError::is_input`] tells bad input (a file, a key, a row or an option the user
/// gave: the message names it) from a failure at run time (a simulation that diverged, an
/// estimator that could not converge). The binary maps the first to exit status 2, the
/// second to 1; the message is always one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// Bad input: the message names the file and the key, row or option.
    #[error("{0}")]
    Input(String),
    /// A run-time failure described by its message (with the file or case it concerns).
    #[error("{0}")]
    Failed(String),
    /// The airframe model failed (trim, linearisation, simulation).
    #[error(transparent)]
    Model(#[from] aero_model::AeroError),
    /// The closed-loop simulation failed.
    #[error(transparent)]
    ControlLaw(#[from] fcs_law::FcsError),
    /// An excitation could not be built.
    #[error(transparent)]
    Excitation(#[from] excitation::ExcitationError),
    /// Identification failed.
    #[error(transparent)]
    Ident(#[from] ident_ls::IdentError),
    /// A spectrum, a frequency response or the excitation design failed.
    #[error(transparent)]
    Spectral(#[from] spectral::SpectralError),
    /// The objective tests failed to run.
    #[error(transparent)]
    Validation(#[from] ccar60_validate::ValidationError),
}

impl CampaignError {
    /// True for bad input (exit status 2 in the binary), false for a run-time failure.
    ///
    /// An identification error keeps its own kind ([`ident_ls::IdentError::is_input`]).
    pub fn is_input(&self) -> bool {
        match self {
            CampaignError::Input(_) => true,
            CampaignError::Ident(e) => e.is_input(),
            _ => false,
        }
    }

    /// The same error with `place: ` (a file name, a case) before its message; the kind
    /// ([`CampaignError::is_input`]) is kept.
    pub fn at(self, place: impl fmt::Display) -> CampaignError {
        let msg = format!("{place}: {}", self.one_line());
        if self.is_input() {
            CampaignError::Input(msg)
        } else {
            CampaignError::Failed(msg)
        }
    }

    /// The message with the chain of its sources, `outer: inner: ...`, on one line
    /// ([`single_line`]).
    pub fn one_line(&self) -> String {
        let mut s = self.to_string();
        let mut src = std::error::Error::source(self);
        while let Some(e) = src {
            // A wrapper that prints its source (`airframe: {0}` with `#[from]`) already holds
            // it: do not say it twice.
            let t = e.to_string();
            if !s.ends_with(&t) {
                s.push_str(": ");
                s.push_str(&t);
            }
            src = e.source();
        }
        single_line(&s)
    }
}

/// Shorthand for a [`CampaignError::Input`].
pub(crate) fn input(msg: impl fmt::Display) -> CampaignError {
    CampaignError::Input(msg.to_string())
}

/// Shorthand for a [`CampaignError::Failed`].
pub(crate) fn failed(msg: impl fmt::Display) -> CampaignError {
    CampaignError::Failed(msg.to_string())
}

/// The result type of the crate.
pub type Result<T, E = CampaignError> = std::result::Result<T, E>;

/// Longest word (run of non-blank characters) that [`single_line`] prints in full.
pub const MAX_WORD_CHARS: usize = 256;

/// Longest message (in characters) that [`single_line`] prints in full.
pub const MAX_LINE_CHARS: usize = 1000;

/// A message as one line: its lines trimmed and joined by spaces; every word longer than
/// [`MAX_WORD_CHARS`] characters (a 1 MB key or value echoed by a parser) replaced by its
/// first 64 characters, `...` and its length; and a line still longer than
/// [`MAX_LINE_CHARS`] (a parser quoting a long record) cut there, with `...` and its length.
pub fn single_line(msg: &str) -> String {
    let line = msg
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    if line.len() <= MAX_WORD_CHARS {
        return line;
    }
    let line = abbreviate_words(&line);
    let n = line.chars().count();
    if n <= MAX_LINE_CHARS {
        return line;
    }
    let mut cut: String = line.chars().take(MAX_LINE_CHARS).collect();
    cut.push_str(&format!("...({n} characters)"));
    cut
}

fn abbreviate_words(line: &str) -> String {
    let mut out = String::with_capacity(line.len().min(4096));
    for (i, word) in line.split(' ').enumerate() {
        if i > 0 {
            out.push(' ');
        }
        let n = word.chars().count();
        if n > MAX_WORD_CHARS {
            out.extend(word.chars().take(64));
            out.push_str(&format!("...({n} characters)"));
        } else {
            out.push_str(word);
        }
    }
    out
}
