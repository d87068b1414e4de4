//! `aeroid identify IDENT.toml [--json] [--method M] [--plots DIR]`: derivatives from
//! flight-test records.

use super::{create_dir, write_files};
use campaign::Method;
use std::path::Path;

/// Loads the identification file ([`campaign::ident::load`]), runs `method` (the file's own
/// when `None`) and renders the JSON ([`report::identify::json_report`]) or the tables
/// ([`report::identify::text_report`]); with `plots`, writes the fit plots, residual
/// autocorrelations and the estimates plot, each with its CSV
/// ([`report::identify::fit_figures`]), into that directory.
pub fn run(
    path: &Path,
    json: bool,
    method: Option<Method>,
    plots: Option<&Path>,
) -> anyhow::Result<String> {
    let loaded = campaign::ident::load(path)?;
    let method = method.unwrap_or(loaded.method);
    let est = loaded.estimate(Some(method))?;
    let mut s = if json {
        report::identify::json_report(method, &est)?
    } else {
        report::identify::text_report(&loaded, method, &est)
    };
    if let Some(dir) = plots {
        let figures = report::identify::fit_figures(&loaded, &est)?;
        create_dir(dir)?;
        let written = write_files(dir, &figures)?;
        if !json {
            if !figures
                .iter()
                .any(|f| f.path.to_string_lossy().starts_with("fit-"))
            {
                s.push_str(&format!(
                    "no fit plots: method {method} gives no measured-vs-model time histories (estimates only)\n"
                ));
            }
            for f in written {
                s.push_str(&format!("wrote {}\n", f.display()));
            }
        }
    }
    Ok(s)
}
