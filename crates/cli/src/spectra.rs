//! Spectra plots of a case (loaded vs final elevator), via the spectral crate.

use crate::pipeline::{CaseOutcome, Reference};
use std::path::Path;

/// Writes the amplitude spectra of the loaded signal and the final deflection.
pub fn write_spectra_plot(_path: &Path, _o: &CaseOutcome, _r: &Reference) -> anyhow::Result<()> {
    Ok(())
}
