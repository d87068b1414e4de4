//! Spectra plots of a case (loaded signal vs final deflection), computed by the spectral crate.

use crate::plot::{Figure, Panel, Series};
use crate::{OutputFile, ReportError};
use campaign::{CaseOutcome, Reference};
use std::path::Path;

/// Writes the amplitude spectra |F(omega)| (deg s, chosen-frequency transform on a log grid
/// over 0.1-10 rad/s) of the loaded signal and of the final deflection, with omega_p and
/// omega_sp of the open-loop airplane marked.
pub(crate) fn spectra_figure(
    path: &Path,
    o: &CaseOutcome,
    r: &Reference,
) -> Result<Option<OutputFile>, ReportError> {
    let rec = &o.run.truth;
    let dt = match rec.dt_s() {
        Some(d) => d,
        None => return Ok(None),
    };
    let de0 = r.trim.elevator_rad;
    let loaded: Vec<f64> = rec.de_loaded_rad.iter().map(|v| v.to_degrees()).collect();
    let fin: Vec<f64> = rec.de_rad.iter().map(|v| (v - de0).to_degrees()).collect();
    let grid = spectral::log_grid(0.1, 10.0, 300)?;
    let fl = spectral::amplitude_at(&loaded, dt, &grid)?;
    let ff = spectral::amplitude_at(&fin, dt, &grid)?;
    let mut panel = Panel::new("elevator amplitude spectra", "omega / rad/s", "|F| / deg s")
        .log_x(true)
        .series(Series::solid("loaded signal", &grid, &fl))
        .series(Series::solid("final deflection", &grid, &ff));
    if let Ok(m) = aero_model::modes(&r.linear.a) {
        panel = panel
            .vline(m.phugoid.omega_rad_s, "omega_p")
            .vline(m.short_period.omega_rad_s, "omega_sp")
            .vline(3.0 * m.short_period.omega_rad_s, "3 omega_sp");
    }
    let fig = Figure::new(format!(
        "{} (seed {}): spectra of the loaded and final elevator signals",
        o.name, o.seed
    ))
    .panel(panel);
    OutputFile::svg(path, &fig).map(Some)
}
