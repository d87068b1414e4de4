//! `aeroid design CAMPAIGN [--json] [--plots DIR]`: the excitation design of Section 4.

use super::{create_dir, write_files};
use std::path::Path;

/// Designs the excitation ([`campaign::pipeline::design`]), renders the report
/// ([`report::design::render`]) and with `plots` writes Figs. 7-9 into that directory.
pub fn run(path: &Path, json: bool, plots: Option<&Path>) -> anyhow::Result<String> {
    let plan = campaign::load_campaign(path)?;
    let d = campaign::pipeline::design(&plan)?;
    let mut s = report::design::render(&d, json);
    if let Some(dir) = plots {
        create_dir(dir)?;
        let written = write_files(dir, &report::design::figures(&d)?)?;
        if !json {
            for f in written {
                s.push_str(&format!("wrote {}\n", f.display()));
            }
        }
    }
    Ok(s)
}
