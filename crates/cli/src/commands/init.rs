//! `aeroid init identify|campaign [--out FILE]`: writes a commented template of an
//! identification or a campaign file (`templates/` beside this folder), which parses and runs
//! as written once the data or aircraft file it names is beside it. Never overwrites a file.

use crate::error::input_error;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The identification-file template.
pub const IDENTIFY: &str = include_str!("../templates/identify.toml");
/// The campaign-file template.
pub const CAMPAIGN: &str = include_str!("../templates/campaign.toml");

/// The kind of file to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// An identification file (`aeroid identify`).
    Identify,
    /// A campaign file (`aeroid run`).
    Campaign,
}

/// Writes the template of `kind` to `out` (default `identify.toml` or `campaign.toml` in
/// the current directory) and returns what to do next. An existing file (or a symbolic
/// link) at `out` is an input error (exit status 2) and is left as it is; so is a folder
/// that cannot be written. No partial file is left behind.
pub fn run(kind: Kind, out: Option<&Path>) -> anyhow::Result<String> {
    let (text, default, next) = match kind {
        Kind::Identify => (
            IDENTIFY,
            "identify.toml",
            "copy tests/data/attas/attas_elv1.csv beside it to try it, then edit `files` and `[data.signals]`; run `aeroid identify",
        ),
        Kind::Campaign => (
            CAMPAIGN,
            "campaign.toml",
            "copy configs/aircraft/research-airliner.toml beside it (or edit `aircraft`); run `aeroid run",
        ),
    };
    let out: PathBuf = out.map_or_else(|| PathBuf::from(default), Path::to_path_buf);
    if out.symlink_metadata().is_ok() {
        return Err(input_error(format!(
            "{}: the file exists; aeroid init never overwrites a file (give another --out)",
            out.display()
        )));
    }
    let cannot = |e: std::io::Error| input_error(format!("{}: cannot write: {e}", out.display()));
    // create_new: the check above and the creation cannot race into an overwrite.
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&out)
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                input_error(format!(
                    "{}: the file exists; aeroid init never overwrites a file (give another --out)",
                    out.display()
                ))
            } else {
                cannot(e)
            }
        })?;
    if let Err(e) = f.write_all(text.as_bytes()).and_then(|_| f.sync_all()) {
        drop(f);
        let _ = std::fs::remove_file(&out);
        return Err(cannot(e));
    }
    Ok(format!(
        "wrote {}: {next} {}`\n",
        out.display(),
        out.display()
    ))
}
