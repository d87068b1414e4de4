//! `aeroid trim CAMPAIGN [--json]`: trim, derivatives, modes (open loop and closed loop).

use std::path::Path;

/// Trims the campaign's airplane ([`campaign::pipeline::trim_summary`]) and renders the
/// report ([`report::trim::render`]).
pub fn run(path: &Path, json: bool) -> anyhow::Result<String> {
    let plan = campaign::load_campaign(path)?;
    let summary = campaign::pipeline::trim_summary(&plan)?;
    Ok(report::trim::render(&plan, &summary, json)?)
}
