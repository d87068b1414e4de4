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
    let line = s
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    abbreviate_long_words(&line)
}

/// Longest word (run of non-blank characters) that [`one_line`] prints in full.
pub const MAX_WORD_CHARS: usize = 256;

/// Replaces every word longer than [`MAX_WORD_CHARS`] characters (a 1 MB key or value
/// echoed by a parser) by its first 64 characters, `...` and its length, so that an error
/// stays one readable line.
pub fn abbreviate_long_words(line: &str) -> String {
    if line.len() <= MAX_WORD_CHARS {
        return line.to_string();
    }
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
}
