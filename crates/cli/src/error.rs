//! Error classification for the command line: bad input exits with status 2, a run-time
//! failure with 1. Bad input is an [`InputError`] of the binary's own (a flag, an output
//! path) or a [`campaign::CampaignError`] whose `is_input()` says so.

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

/// A verdict that failed (a validation): the report is printed as usual, then one line on
/// stderr, and the binary exits with status 1 (`--no-fail` makes it exit 0).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FailedVerdict {
    /// The report, printed to stdout.
    pub report: String,
    /// What failed, one line.
    pub summary: String,
}

impl fmt::Display for FailedVerdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.summary)
    }
}

impl std::error::Error for FailedVerdict {}

/// Builds an `anyhow::Error` carrying an [`InputError`].
pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

/// True when `err` (or any error in its chain) is bad input: an [`InputError`], or a
/// [`campaign::CampaignError`] that is one.
pub fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<InputError>().is_some()
            || e.downcast_ref::<campaign::CampaignError>()
                .is_some_and(|c| c.is_input())
    })
}

/// The error message on one line, with the input error's own text preferred.
pub fn one_line(err: &anyhow::Error) -> String {
    let input = err.chain().find_map(|e| {
        if let Some(ie) = e.downcast_ref::<InputError>() {
            return Some(ie.0.clone());
        }
        e.downcast_ref::<campaign::CampaignError>()
            .filter(|c| c.is_input())
            .map(|c| c.one_line())
    });
    let s = match input {
        Some(text) => text,
        None => format!("{err:#}"),
    };
    campaign::error::single_line(&s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_words_are_abbreviated_and_the_rest_kept() {
        let long = "x".repeat(1_000_000);
        let e = input_error(format!(
            "f.toml:1: unknown field `{long}`, expected `a`\nsecond"
        ));
        let l = one_line(&e);
        assert!(l.starts_with("f.toml:1: unknown field `xxx"), "{l}");
        assert!(
            l.contains(" characters)") && l.ends_with("expected `a` second"),
            "{l}"
        );
        assert!(l.len() < 200, "{}", l.len());
        assert_eq!(one_line(&input_error("a\n b ")), "a b");
    }

    #[test]
    fn a_long_message_of_short_words_is_cut_to_one_short_line() {
        // A CSV parser quoting a long record: many short words, none abbreviated.
        let e = input_error(format!(
            "rec.csv: row 2: unterminated quote in {}",
            "ab, ".repeat(2000)
        ));
        let l = one_line(&e);
        assert!(l.starts_with("rec.csv: row 2: unterminated quote"), "{l}");
        assert!(l.ends_with("characters)"), "{l}");
        assert!(l.chars().count() < 1100, "{}", l.len());
    }
}
