//! Helpers for reading user TOML files with errors that name the file, the key and the line.

use crate::error::input_error;
use serde::de::DeserializeOwned;
use std::path::Path;

/// Parses `text` (the contents of `path`) into `T`; a syntax error, an unknown or missing key
/// or a wrong type becomes one input-error line naming the file, the line and the key.
pub fn parse<T: DeserializeOwned>(path: &Path, text: &str) -> anyhow::Result<T> {
    if text.trim().is_empty() {
        return Err(input_error(format!(
            "{}: the file is empty",
            path.display()
        )));
    }
    toml::from_str::<T>(text).map_err(|e| {
        let line = e.span().map(|s| line_of_offset(text, s.start));
        let msg = e
            .message()
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        match line {
            Some(l) => input_error(format!("{}:{l}: {msg}", path.display())),
            None => input_error(format!("{}: {msg}", path.display())),
        }
    })
}

/// 1-based line number of byte `offset` in `text`.
pub fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

/// The 1-based line where `key` is set inside table `section` (`""` for the top level,
/// `"aero"`, `"trim"`, `"case"` for the first `[[case]]`...). A best-effort locator for
/// errors on values that parsed but make no physical sense.
pub fn line_of_key(text: &str, section: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            current = line
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            continue;
        }
        let Some((k, _)) = line.split_once('=') else {
            continue;
        };
        if current == section && k.trim() == key {
            return Some(i + 1);
        }
        // inline tables: `excitation = { kind = ..., amplitude_deg = ... }`
        if current == section && line.contains('{') && line.contains(&format!("{key} ")) {
            return Some(i + 1);
        }
    }
    None
}

/// "FILE:LINE: key `section.key` ..." with the line when it can be found.
pub fn key_error(
    path: &Path,
    text: &str,
    section: &str,
    key: &str,
    msg: impl std::fmt::Display,
) -> anyhow::Error {
    let full = if section.is_empty() {
        key.to_string()
    } else {
        format!("{section}.{key}")
    };
    match line_of_key(text, section, key) {
        Some(l) => input_error(format!("{}:{l}: `{full}`: {msg}", path.display())),
        None => input_error(format!("{}: `{full}`: {msg}", path.display())),
    }
}
