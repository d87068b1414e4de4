//! # report: aeroid's reports and figures
//!
//! Everything aeroid shows a person, rendered from the results of the `campaign` crate and
//! the library crates: text, Markdown and JSON reports, SVG figures (the paper's Figs. 7-9,
//! time histories, spectra, the validation overlays) and CSV records. Rendering only: every
//! number comes from a library crate, and nothing here writes a file. A renderer returns a
//! `String` or [`OutputFile`]s (a relative path and its bytes) for the caller to write.
//!
//! * [`plot`]: a small generic plotting layer (plotters, SVG, no system fonts).
//! * [`run`]: a campaign run (text and Markdown tables, the per-case files).
//! * [`identify`]: an identification (parameter and equation tables, the JSON of every
//!   method).
//! * [`design`]: the excitation design (text, JSON, Figs. 7-9).
//! * [`trim`], [`compat`], [`validate`]: the other commands' reports.
//! * [`table1`]: the reproduced Table 1 (text, Markdown; the every-method table).
//! * [`csv`]: flight records as CSV.
//! * [`html`]: the self-contained HTML pages of `run --out` and `validate --plots`, their
//!   Markdown rendered by [`markdown`] (the subset the reports are written in).
//! * [`number`]: the one number format of every parameter table (significant figures
//!   from the standard error).
//!
//! Equal inputs give equal bytes: no timestamps, no timings, no thread-dependent order.
//!
//! ```
//! use report::plot::{Figure, Panel, Series};
//! use report::OutputFile;
//! let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
//! let fig = Figure::new("alpha").panel(
//!     Panel::new("Angle of attack", "t / s", "alpha / deg").series(Series::solid("measured", &t, &t)),
//! );
//! let file = OutputFile::svg("alpha.svg", &fig)?;
//! assert!(String::from_utf8(file.bytes).unwrap().starts_with("<svg"));
//! # Ok::<(), report::ReportError>(())
//! ```
#![deny(missing_docs)]

pub mod compat;
pub mod csv;
pub mod design;
mod error;
pub mod html;
pub mod identify;
pub mod markdown;
pub mod number;
pub mod paper_figures;
pub mod plot;
pub mod run;
mod spectra;
pub mod structure_study;
pub mod table1;
pub mod trim;
pub mod validate;

pub use error::ReportError;

use std::path::PathBuf;

/// A file a report consists of: its path relative to the output directory, and its bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputFile {
    /// Path relative to the output directory.
    pub path: PathBuf,
    /// Contents.
    pub bytes: Vec<u8>,
}

impl OutputFile {
    /// A file with the given contents.
    pub fn new(path: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) -> Self {
        OutputFile {
            path: path.into(),
            bytes: bytes.into(),
        }
    }

    /// The SVG document of `fig` ([`plot::render_svg`]); a drawing error names the file.
    pub fn svg(path: impl Into<PathBuf>, fig: &plot::Figure) -> Result<Self, ReportError> {
        let path = path.into();
        let svg = plot::render_svg(fig).map_err(|source| ReportError::Plot {
            file: path.display().to_string(),
            source,
        })?;
        Ok(OutputFile::new(path, svg))
    }
}

/// A JSON document with its `schema` and the `tool_version` that wrote it before its own keys.
#[derive(serde::Serialize)]
pub(crate) struct Versioned<'a, T: serde::Serialize> {
    /// The document's schema (`aeroid.trim/1`, ...; docs/json.md).
    pub(crate) schema: &'static str,
    /// The version of aeroid that wrote the document.
    pub(crate) tool_version: &'static str,
    /// The document's own keys.
    #[serde(flatten)]
    pub(crate) body: &'a T,
}

/// [`json_text`] of `body` with `schema` and `tool_version` keys ([`Versioned`]).
pub(crate) fn versioned_json<T: serde::Serialize>(
    schema: &'static str,
    body: &T,
) -> Result<String, ReportError> {
    json_text(&Versioned {
        schema,
        tool_version: env!("CARGO_PKG_VERSION"),
        body,
    })
}

/// `v` followed by a newline: the form every JSON document is printed and written in.
pub(crate) fn json_text<T: serde::Serialize>(v: &T) -> Result<String, ReportError> {
    Ok(serde_json::to_string_pretty(v)? + "\n")
}
