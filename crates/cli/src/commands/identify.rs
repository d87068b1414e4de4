//! `aeroid identify IDENT.toml [--json] [--method M]`: derivatives from flight-test records.

use campaign::Method;
use std::path::Path;

/// Loads the identification file ([`campaign::ident::load`]), runs `method` (the file's own
/// when `None`) and renders the JSON ([`report::identify::json_report`]) or the tables
/// ([`report::identify::text_report`]). Nothing is written.
pub fn run(path: &Path, json: bool, method: Option<Method>) -> anyhow::Result<String> {
    let loaded = campaign::ident::load(path)?;
    let method = method.unwrap_or(loaded.method);
    let est = loaded.estimate(Some(method))?;
    if json {
        Ok(report::identify::json_report(method, &est)?)
    } else {
        Ok(report::identify::text_report(&loaded, method, &est))
    }
}
