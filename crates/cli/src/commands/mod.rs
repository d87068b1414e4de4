//! One file per subcommand. Each loads the user's files through `campaign`, runs the library
//! calls, renders through `report` and returns the text to print; files are written here,
//! atomically ([`crate::fsio::write_atomic`]).

pub mod compat;
pub mod completions;
pub mod design;
pub mod identify;
pub mod init;
pub mod man;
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

/// The input files of a campaign: the campaign file, its aircraft file and its tolerance set.
pub(crate) fn campaign_inputs(plan: &campaign::Plan) -> Vec<PathBuf> {
    let mut v = vec![plan.path.clone(), plan.aircraft_path.clone()];
    if let Some(t) = plan
        .validation
        .as_ref()
        .and_then(|v| v.tolerances_path.clone())
    {
        v.push(t);
    }
    v
}

/// `path` made absolute with its symbolic links resolved; for a path that does not exist
/// (yet), its parent's canonical form joined with its name.
pub(crate) fn canonical(path: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(path) {
        return c;
    }
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) => {
            let parent = if parent.as_os_str().is_empty() {
                Path::new(".")
            } else {
                parent
            };
            canonical(parent).join(name)
        }
        _ => path.to_path_buf(),
    }
}

/// Writes `files` under `dir` in order, each atomically, creating their subdirectories;
/// returns the paths written.
pub(crate) fn write_files(dir: &Path, files: &[OutputFile]) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::with_capacity(files.len());
    for f in files {
        let path = dir.join(&f.path);
        if let Some(parent) = path.parent() {
            crate::fsio::create_dir_all(parent)?;
        }
        write_atomic(&path, &f.bytes)?;
        written.push(path);
    }
    Ok(written)
}
