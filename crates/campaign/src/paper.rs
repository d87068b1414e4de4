//! The paper's published figures (configs/paper/tables.toml), for side-by-side reports.

use crate::error::Result;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The five parameters of Table 1, in the paper's column order.
pub const TABLE1_PARAMS: [&str; 5] = ["Z_alpha", "M_alpha", "M_q", "Z_de", "M_de"];

/// One row of Table 1.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct Table1Row {
    /// Sweep start frequency, rad/s.
    pub start_rad_s: f64,
    /// Sweep end frequency, rad/s.
    pub end_rad_s: f64,
    /// Loaded amplitude, deg.
    pub amplitude_deg: f64,
    /// Sweep duration, s.
    pub sweep_s: f64,
    /// Record length, s.
    pub record_s: f64,
    /// Relative errors, % (Z_alpha, M_alpha, M_q, Z_de, M_de).
    pub relative_error_pct: Vec<f64>,
}

/// Table 1 section.
#[derive(Debug, Clone, Deserialize)]
pub struct Table1 {
    /// Reference values.
    pub reference: std::collections::BTreeMap<String, f64>,
    /// Rows.
    pub row: Vec<Table1Row>,
}

/// One row of Table 2.
#[derive(Debug, Clone, Deserialize)]
pub struct Table2Check {
    /// Subject.
    pub subject: String,
    /// Quantity.
    pub quantity: String,
    /// Tolerance as printed.
    pub tolerance: String,
    /// Actual error as printed.
    pub actual: String,
}

/// Table 2 section.
#[derive(Debug, Clone, Deserialize)]
pub struct Table2 {
    /// Checks.
    pub check: Vec<Table2Check>,
}

/// The paper's tables.
#[derive(Debug, Clone, Deserialize)]
pub struct Paper {
    /// Table 1.
    pub table1: Table1,
    /// Table 2.
    pub table2: Table2,
}

impl Paper {
    /// The Table 1 row whose sweep matches (start, end, amplitude, duration, record).
    pub fn row_for(
        &self,
        start: f64,
        end: f64,
        amp_deg: f64,
        dur: f64,
        rec: f64,
    ) -> Option<(usize, &Table1Row)> {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6 * (1.0 + b.abs());
        self.table1.row.iter().enumerate().find(|(_, r)| {
            close(r.start_rad_s, start)
                && close(r.end_rad_s, end)
                && close(r.amplitude_deg, amp_deg)
                && close(r.sweep_s, dur)
                && close(r.record_s, rec)
        })
    }
}

/// The bundled tables file: `configs/paper/tables.toml` of the workspace.
pub fn bundled_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper/tables.toml")
}

/// Reads a tables file.
pub fn load(path: &Path) -> Result<Paper> {
    let text = crate::tomlutil::read_text(path)?;
    crate::tomlutil::parse(path, &text)
}

/// The paper's tables next to a campaign (`../paper/tables.toml` from its folder), else the
/// bundled ones; None when neither can be read.
pub fn load_for(campaign: &Path) -> Option<Paper> {
    let near = campaign.parent().map(|d| d.join("../paper/tables.toml"));
    near.filter(|p| p.is_file())
        .and_then(|p| load(&p).ok())
        .or_else(|| load(&bundled_path()).ok())
}

/// The paper's design figures (`[design]` of the tables file).
#[derive(Debug, Clone, Deserialize)]
pub struct PaperDesign {
    /// `[design.omega_high_rad_s]`.
    pub omega_high_rad_s: PaperOmegaHigh,
}

/// `[design.omega_high_rad_s]`; as the file is written, the eq. 15 keys that follow the
/// omega_high values belong to this same table.
#[derive(Debug, Clone, Deserialize)]
#[allow(non_snake_case)]
pub struct PaperOmegaHigh {
    /// omega_high from the M_V term (eqs. 10-14), rad/s.
    pub M_V: f64,
    /// omega_high from the M_alpha term (eqs. 10-14), rad/s.
    pub M_alpha: f64,
    /// omega_high from the M_q term (eqs. 10-14), rad/s.
    pub M_q: f64,
    /// omega_high from the M term (eqs. 10-14), rad/s.
    pub M: f64,
    /// omega_high from the X term (eqs. 10-14), rad/s.
    pub X: f64,
    /// omega_high from the Z term (eqs. 10-14), rad/s.
    pub Z: f64,
    /// The upper limit, rad/s.
    pub upper: f64,
    /// Eq. 15: the recommended omega_low, rad/s.
    pub recommended_low: Option<f64>,
    /// Eq. 15: the recommended omega_high range, rad/s.
    pub recommended_high: Option<[f64; 2]>,
    /// The recommended amplitude, deg.
    pub amplitude_deg: Option<f64>,
    /// The alpha excursion it gives, deg.
    pub alpha_excursion_deg: Option<f64>,
}

/// The paper's modes (`[modes]`).
#[derive(Debug, Clone, Deserialize)]
pub struct PaperModes {
    /// Short-period frequency, rad/s.
    pub short_period_rad_s: f64,
    /// Phugoid frequency, rad/s.
    pub phugoid_rad_s: f64,
}

/// The paper's design figures and modes.
#[derive(Debug, Clone, Deserialize)]
pub struct PaperTables {
    /// `[design]`.
    pub design: PaperDesign,
    /// `[modes]`.
    pub modes: PaperModes,
}

/// The paper's design figures from the bundled tables file, if it can be read.
pub fn design_figures() -> Option<PaperTables> {
    let text = std::fs::read_to_string(bundled_path()).ok()?;
    toml::from_str(&text).ok()
}
