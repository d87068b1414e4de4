//! The one error type of the crate.

/// What can go wrong while rendering a report or a figure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A figure could not be drawn (named by its file).
    #[error("{file}: {source}")]
    Plot {
        /// The figure's file name.
        file: String,
        /// What went wrong.
        source: crate::plot::PlotError,
    },
    /// A spectrum for a figure could not be computed.
    #[error(transparent)]
    Spectral(#[from] spectral::SpectralError),
    /// A report could not be serialised as JSON.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}
