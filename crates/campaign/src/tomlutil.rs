//! Helpers for reading user TOML files with errors that name the file, the key and the line.

use crate::error::{input, CampaignError, Result};
use serde::de::DeserializeOwned;
use std::path::Path;

/// The kinds of TOML file aeroid reads, told apart by their keys ([`FileKind::of`]) so that a
/// file given to the wrong command gets an error that says what it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A campaign file (`aeroid run`): `aircraft = "..."`, `[trim]`, `[fcs]`, `[[case]]`.
    Campaign,
    /// An identification file (`aeroid identify`): `[data]` with `files`, `[[equation]]`.
    Identification,
    /// An aircraft file (named by a campaign): `[mass]`, `[geometry]`, `[aero]`.
    Aircraft,
}

impl FileKind {
    /// The kind of file `text` looks like, when it parses as TOML and has the marks of one.
    pub fn of(text: &str) -> Option<FileKind> {
        let t: toml::Table = toml::from_str(text).ok()?;
        let table = |k: &str| t.get(k).is_some_and(toml::Value::is_table);
        if t.get("aircraft").is_some_and(toml::Value::is_str)
            || table("trim")
            || table("fcs")
            || t.get("case").is_some_and(toml::Value::is_array)
        {
            return Some(FileKind::Campaign);
        }
        if t.get("data")
            .and_then(toml::Value::as_table)
            .is_some_and(|d| d.contains_key("files"))
            || t.get("equation").is_some_and(toml::Value::is_array)
        {
            return Some(FileKind::Identification);
        }
        if table("aero") || table("geometry") || table("mass") {
            return Some(FileKind::Aircraft);
        }
        None
    }

    fn noun(self) -> &'static str {
        match self {
            FileKind::Campaign => "a campaign file",
            FileKind::Identification => "an identification file",
            FileKind::Aircraft => "an aircraft file",
        }
    }

    /// What to do with a file of this kind.
    fn advice(self, file: &str) -> String {
        match self {
            FileKind::Campaign => format!("use `aeroid run {file}`"),
            FileKind::Identification => format!("use `aeroid identify {file}`"),
            FileKind::Aircraft => {
                "a campaign file names it (`aircraft = \"...\"`); use `aeroid run CAMPAIGN`".into()
            }
        }
    }
}

/// As [`parse`] for a file that should be of kind `want`: when it does not parse and looks
/// like a file of another kind, the error says so ("FILE is a campaign file; use `aeroid run
/// FILE`") instead of quoting the first key that did not fit.
pub fn parse_kind<T: DeserializeOwned>(path: &Path, text: &str, want: FileKind) -> Result<T> {
    parse(path, text).map_err(|e| match FileKind::of(text) {
        Some(kind) if kind != want => {
            let file = path.display().to_string();
            input(format!(
                "{file} is {}, not {}; {}",
                kind.noun(),
                want.noun(),
                kind.advice(&file)
            ))
        }
        _ => e,
    })
}

/// The candidate closest to `word` when it is close enough to be a likely typo (an edit
/// distance, a transposition counting as one edit, of at most a third of the word's length
/// rounded up, and at most 3), for "did you mean" hints.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    if word.is_empty() || word.len() > 64 {
        return None;
    }
    let limit = (word.chars().count().div_ceil(3)).clamp(1, 3);
    candidates
        .into_iter()
        .filter(|c| *c != word)
        .map(|c| {
            (
                strsim::osa_distance(&word.to_lowercase(), &c.to_lowercase()),
                c,
            )
        })
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// ` (did you mean `X`?)` when [`did_you_mean`] finds one, else nothing.
pub fn hint<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    match did_you_mean(word, candidates) {
        Some(c) => format!(" (did you mean `{c}`?)"),
        None => String::new(),
    }
}

/// The words in backticks of a message (serde's lists of expected keys and variants).
fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// The header of the table (`[data.signals]`, `[[equation]]`) that holds byte `offset`.
fn table_at(text: &str, offset: usize) -> Option<&str> {
    text[..offset.min(text.len())]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.split('#').next().unwrap_or(l).trim())
}

/// serde's `unknown field `x`, expected one of `a`, `b`` (or `unknown variant`) rewritten as
/// `unknown key `x` in [table] (did you mean `a`?)`; other messages unchanged.
fn rewrite_unknown(msg: &str, text: &str, offset: Option<usize>) -> String {
    let (what, rest) = if let Some(r) = msg.strip_prefix("unknown field ") {
        ("key", r)
    } else if let Some(r) = msg.strip_prefix("unknown variant ") {
        ("value", r)
    } else {
        return msg.to_string();
    };
    let words = backticked(rest);
    let Some((word, expected)) = words.split_first() else {
        return msg.to_string();
    };
    let place = match offset.and_then(|o| table_at(text, o)) {
        Some(t) if what == "key" => format!(" in {t}"),
        _ => String::new(),
    };
    match did_you_mean(word, expected.iter().copied()) {
        Some(c) => format!("unknown {what} `{word}`{place} (did you mean `{c}`?)"),
        None if expected.is_empty() => format!("unknown {what} `{word}`{place}"),
        None => format!(
            "unknown {what} `{word}`{place}; expected one of {}",
            expected
                .iter()
                .map(|e| format!("`{e}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Parses `text` (the contents of `path`) into `T`; a syntax error, an unknown or missing key
/// or a wrong type becomes one input-error line naming the file, the line and the key. An
/// unknown key is named with its table and the closest valid key ("unknown key `regresors`
/// in [[equation]] (did you mean `regressors`?)").
pub fn parse<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    if text.trim().is_empty() {
        return Err(input(format!("{}: the file is empty", path.display())));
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
        let msg = rewrite_unknown(&msg, text, e.span().map(|s| s.start));
        // Serde's messages do not name the key of a wrong type: quote the line.
        let quoted = e
            .span()
            .and_then(|s| text.get(..s.start.min(text.len())))
            .map(|before| {
                let start = before.rfind('\n').map_or(0, |i| i + 1);
                let src = text[start..].lines().next().unwrap_or("").trim();
                if src.chars().count() > 80 {
                    format!("{}...", src.chars().take(60).collect::<String>())
                } else {
                    src.to_string()
                }
            })
            .filter(|src| !src.is_empty() && msg.starts_with("invalid"));
        let msg = match quoted {
            Some(src) => format!("{msg} (in `{src}`)"),
            None => msg,
        };
        match line {
            Some(l) => input(format!("{}:{l}: {msg}", path.display())),
            None => input(format!("{}: {msg}", path.display())),
        }
    })
}

/// The largest TOML file aeroid reads (16 MiB; the bundled files are a few kB). A larger
/// file, or an endless one such as `/dev/zero`, is an input error naming it: the file is read
/// with this cap, never to its end.
pub const MAX_TOML_BYTES: u64 = 16 << 20;

/// Reads a text file of at most [`MAX_TOML_BYTES`], naming it in the error (an input error:
/// status 2).
pub fn read_text(path: &Path) -> Result<String> {
    use std::io::Read;
    let cannot = |e: std::io::Error| input(format!("{}: cannot read: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(MAX_TOML_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_TOML_BYTES {
        return Err(input(format!(
            "{}: the file is larger than {} MiB (the limit for a TOML file)",
            path.display(),
            MAX_TOML_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|_| {
        cannot(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ))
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

/// As [`line_of_key`], inside the `nth` (0-based) table headed `[section]` or
/// `[[section]]`: the line of a key of the third `[[case]]`, not the first.
pub fn line_of_key_nth(text: &str, section: &str, nth: usize, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut seen: Option<usize> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            current = line
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            if current == section {
                seen = Some(seen.map_or(0, |n| n + 1));
            }
            continue;
        }
        if current != section || seen != Some(nth) {
            continue;
        }
        let Some((k, _)) = line.split_once('=') else {
            continue;
        };
        if k.trim() == key || (line.contains('{') && line.contains(&format!("{key} "))) {
            return Some(i + 1);
        }
    }
    None
}

/// As [`key_error`] for a key of the `nth` (0-based) `[[section]]` table.
pub fn key_error_nth(
    path: &Path,
    text: &str,
    section: &str,
    nth: usize,
    key: &str,
    msg: impl std::fmt::Display,
) -> CampaignError {
    match line_of_key_nth(text, section, nth, key) {
        Some(l) => input(format!("{}:{l}: `{section}.{key}`: {msg}", path.display())),
        None => input(format!("{}: `{section}.{key}`: {msg}", path.display())),
    }
}

/// A number for an error message: the shortest round-trip form, in exponent notation when
/// it is huge or tiny (`1e308`, not 309 digits).
pub fn fmt_value(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// "FILE:LINE: key `section.key` ..." with the line when it can be found.
pub fn key_error(
    path: &Path,
    text: &str,
    section: &str,
    key: &str,
    msg: impl std::fmt::Display,
) -> CampaignError {
    let full = if section.is_empty() {
        key.to_string()
    } else {
        format!("{section}.{key}")
    };
    match line_of_key(text, section, key) {
        Some(l) => input(format!("{}:{l}: `{full}`: {msg}", path.display())),
        None => input(format!("{}: `{full}`: {msg}", path.display())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_found_in_the_right_array_table() {
        let t = "[[case]]\nname = \"a\"\nrecord_s = 1\n[[case]]\nname = \"b\"\nrecord_s = 2\n";
        assert_eq!(line_of_key_nth(t, "case", 0, "record_s"), Some(3));
        assert_eq!(line_of_key_nth(t, "case", 1, "record_s"), Some(6));
        assert_eq!(line_of_key_nth(t, "case", 2, "record_s"), None);
        assert_eq!(fmt_value(1e308), "1e308");
        assert_eq!(fmt_value(-0.5), "-0.5");
        assert_eq!(fmt_value(f64::NAN), "NaN");
    }

    #[test]
    fn unknown_keys_are_named_with_their_table_and_the_closest_valid_key() {
        let t = "[[equation]]\nname = \"Z\"\nregresors = []\n";
        let m = rewrite_unknown(
            "unknown field `regresors`, expected one of `name`, `output`, `regressors`",
            t,
            t.find("regresors"),
        );
        assert_eq!(
            m,
            "unknown key `regresors` in [[equation]] (did you mean `regressors`?)"
        );
        assert_eq!(did_you_mean("alfa", ["alpha", "q"]), Some("alpha"));
        assert_eq!(did_you_mean("xyz", ["alpha", "q"]), None);
        assert_eq!(did_you_mean("alpha", ["alpha"]), None);
    }

    #[test]
    fn file_kinds_are_told_apart_by_their_keys() {
        let campaign = "name = \"c\"\naircraft = \"a.toml\"\n[trim]\nairspeed_mps = 1.0\n";
        let ident = "[data]\nfiles = [\"a.csv\"]\ntime = \"t\"\n";
        let aircraft = "name = \"a\"\n[mass]\nmass_kg = 1.0\n";
        assert_eq!(FileKind::of(campaign), Some(FileKind::Campaign));
        assert_eq!(FileKind::of(ident), Some(FileKind::Identification));
        assert_eq!(FileKind::of(aircraft), Some(FileKind::Aircraft));
        assert_eq!(FileKind::of("x = 1"), None);
        assert_eq!(FileKind::of("not toml ["), None);
    }
}
