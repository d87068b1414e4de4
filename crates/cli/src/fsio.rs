//! Whole-file writes: a temporary file in the same directory, then a rename, so that an
//! interrupted run never leaves a half-written output.
//!
//! Temporary files are named `.NAME.tmp-PID-N` (hidden, never a name aeroid reads or writes
//! as a result) and are registered while in flight: [`remove_temporaries_and_block`] (called
//! by the interrupt handler of [`crate::interrupt`]) deletes every registered one and stops
//! further writes, so that an interrupted run leaves only complete files behind.

use anyhow::Context;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// Temporary files in flight, and whether writing has been stopped (an interrupt).
struct InFlight {
    stopped: bool,
    paths: Vec<PathBuf>,
}

static IN_FLIGHT: Mutex<InFlight> = Mutex::new(InFlight {
    stopped: false,
    paths: Vec::new(),
});
static COUNTER: AtomicU64 = AtomicU64::new(0);

fn in_flight() -> MutexGuard<'static, InFlight> {
    // A panic while holding the lock leaves the list usable: recover it.
    IN_FLIGHT.lock().unwrap_or_else(|p| p.into_inner())
}

/// The marker in every temporary file name (`.report.json.tmp-1234-7`).
pub const TEMP_MARKER: &str = ".tmp-";

/// True when `name` is the name of one of aeroid's temporary files (what the tests look for).
#[cfg(test)]
pub fn is_temporary_name(name: &str) -> bool {
    name.starts_with('.') && name.contains(TEMP_MARKER)
}

/// Writes `bytes` to `path` atomically (temporary sibling file, fsync, rename). The file
/// either appears complete or not at all; an interrupt removes the temporary file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}{TEMP_MARKER}{}-{n}", std::process::id()));
    // Create and register under the lock: the interrupt handler either sees the file
    // registered (and removes it) or stops us before it exists.
    let file = {
        let mut g = in_flight();
        if g.stopped {
            anyhow::bail!("interrupted: {} not written", path.display());
        }
        let f = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        g.paths.push(tmp.clone());
        f
    };
    let written = (|| -> anyhow::Result<()> {
        let mut f = file;
        f.write_all(bytes)
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().ok();
        Ok(())
    })();
    let mut g = in_flight();
    g.paths.retain(|p| p != &tmp);
    let result = match written {
        Ok(()) if g.stopped => Err(anyhow::anyhow!(
            "interrupted: {} not written",
            path.display()
        )),
        Ok(()) => std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move {} to {}", tmp.display(), path.display())),
        Err(e) => Err(e),
    };
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    drop(g);
    result
}

/// Stops every further [`write_atomic`] and removes the temporary files in flight; returns
/// how many were removed. The lock is held until the process exits when `hold` is true (the
/// interrupt handler calls this just before `std::process::exit`), so that no write can
/// complete or start afterwards.
pub fn remove_temporaries_and_block(hold: bool) -> usize {
    let mut g = in_flight();
    g.stopped = true;
    let n = g.paths.len();
    for p in g.paths.drain(..) {
        let _ = std::fs::remove_file(&p);
    }
    if hold {
        std::mem::forget(g);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_files_and_leaves_no_temporaries() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("report.json");
        write_atomic(&p, b"{}\n").unwrap();
        write_atomic(&p, b"{\"a\": 1}\n").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"{\"a\": 1}\n");
        let names: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["report.json".to_string()]);
        assert!(is_temporary_name(".report.json.tmp-12-3"));
        assert!(!is_temporary_name("report.json"));
        // A failing write (missing directory) leaves nothing behind and says where.
        let e = write_atomic(&d.path().join("no/such/dir/x.csv"), b"x").unwrap_err();
        assert!(format!("{e:#}").contains("cannot create"), "{e:#}");
    }
}
