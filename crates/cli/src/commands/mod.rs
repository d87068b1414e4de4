//! One file per subcommand. Each loads the user's files through `campaign`, runs the library
//! calls, renders through `report` and returns the text to print; files are written here,
//! atomically ([`crate::fsio::write_atomic`]).

pub mod compat;
pub mod design;
pub mod identify;
pub mod run;
pub mod simulate;
pub mod trim;
pub mod validate;

use crate::error::input_error;
use crate::fsio::write_atomic;
use report::OutputFile;
use std::path::{Path, PathBuf};

/// Creates the output directory `dir` (and its parents); failing is an input error naming it.
pub(crate) fn create_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| input_error(format!("{}: cannot create: {e}", dir.display())))
}

/// Writes `files` under `dir` in order, each atomically, creating their subdirectories;
/// returns the paths written.
pub(crate) fn write_files(dir: &Path, files: &[OutputFile]) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::with_capacity(files.len());
    for f in files {
        let path = dir.join(&f.path);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        write_atomic(&path, &f.bytes)?;
        written.push(path);
    }
    Ok(written)
}
