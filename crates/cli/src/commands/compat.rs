//! `aeroid compat IDENT.toml [--json]`: the kinematic consistency of the records an
//! identification file names, before any derivative is estimated from them.

use std::path::Path;

/// Loads the identification file, checks its records
/// ([`campaign::LoadedIdent::check_kinematics`]) and renders the findings
/// ([`report::compat::render`]).
pub fn run(path: &Path, json: bool) -> anyhow::Result<String> {
    let loaded = campaign::ident::load(path)?;
    let check = loaded.check_kinematics()?;
    Ok(report::compat::render(&loaded, &check, json)?)
}
