//! Whole-file writes: a temporary file in the same directory, then a rename, so that an
//! interrupted run never leaves a half-written output.
//!
//! Temporary files are named `.NAME.tmp-PID-N` (hidden, never a name aeroid reads or writes
//! as a result) and are registered while in flight: [`remove_temporaries_and_block`] (called
//! by the interrupt handler of [`crate::interrupt`]) deletes every registered one and stops
//! further writes, so that an interrupted run leaves only complete files behind.
//!
//! `run --out DIR` writes into a [`Staging`] directory beside DIR (`.DIR.staging-PID-N`,
//! registered the same way) under a lock file `DIR.lock`; [`Staging::commit`] moves the old
//! DIR aside, renames the staging directory into place and removes the old one, so DIR holds
//! either the whole previous run or the whole new one. [`resolve_out`] follows a symlinked
//! `--out` to its target: aeroid writes through links, it never replaces one.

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

/// Registers `path` (a temporary file or directory) for removal on a signal; fails once
/// writing has been stopped.
fn register(path: &Path) -> anyhow::Result<()> {
    let mut g = in_flight();
    if g.stopped {
        anyhow::bail!("interrupted: {} not created", path.display());
    }
    g.paths.push(path.to_path_buf());
    Ok(())
}

fn deregister(path: &Path) {
    in_flight().paths.retain(|p| p != path);
}

/// Removes a file, or a directory with its contents.
fn remove_any(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => {
            let _ = std::fs::remove_dir_all(path);
        }
        Ok(_) => {
            let _ = std::fs::remove_file(path);
        }
        Err(_) => {}
    }
}

/// `std::fs::create_dir_all`, refused once writing has been stopped (so that a directory
/// removed by the interrupt handler is not created again).
pub fn create_dir_all(dir: &Path) -> anyhow::Result<()> {
    let g = in_flight();
    if g.stopped {
        anyhow::bail!("interrupted: {} not created", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    drop(g);
    Ok(())
}

/// The path an output named `path` is written to: `path` itself, or, when it is a symbolic
/// link, the file or directory it points to (followed through further links). aeroid writes
/// through a link and keeps it; it never replaces the link by a file.
pub fn resolve_out(path: &Path) -> anyhow::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = std::fs::read_link(&p)
                    .with_context(|| format!("cannot read the link {}", p.display()))?;
                p = if t.is_absolute() {
                    t
                } else {
                    p.parent().unwrap_or(Path::new("")).join(t)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(crate::error::input_error(format!(
        "{}: too many levels of symbolic links",
        path.display()
    )))
}

/// The staging directory of `run --out DIR` and the lock that keeps a second run out.
/// Dropped without [`Staging::commit`], it removes the staging directory (DIR is untouched)
/// and the lock.
pub struct Staging {
    out: PathBuf,
    staging: PathBuf,
    lock: PathBuf,
    committed: bool,
}

impl Staging {
    /// Takes the lock `DIR.lock` (created with `create_new`: a second run into DIR is refused,
    /// an input error) and creates the empty staging directory `.DIR.staging-PID-N` beside
    /// `out`. `out` must name a directory entry (not `.`, `..` or `/`).
    pub fn begin(out: &Path) -> anyhow::Result<Staging> {
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| {
                crate::error::input_error(format!(
                    "{}: --out needs a directory name",
                    out.display()
                ))
            })?;
        let parent = out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(|e| {
            crate::error::input_error(format!("{}: cannot create: {e}", parent.display()))
        })?;
        let lock = parent.join(format!("{name}.lock"));
        register(&lock)?;
        let created = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock);
        let mut f = match created {
            Ok(f) => f,
            Err(e) => {
                deregister(&lock);
                return Err(if e.kind() == std::io::ErrorKind::AlreadyExists {
                    crate::error::input_error(format!(
                        "{}: another aeroid run is writing to {} (lock file {}; remove it if no run is going on)",
                        out.display(),
                        out.display(),
                        lock.display()
                    ))
                } else {
                    crate::error::input_error(format!("{}: cannot create: {e}", lock.display()))
                });
            }
        };
        let _ = writeln!(f, "{}", std::process::id());
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let staging = parent.join(format!(".{name}.staging-{}-{n}", std::process::id()));
        let st = Staging {
            out: out.to_path_buf(),
            staging: staging.clone(),
            lock,
            committed: false,
        };
        register(&staging)?;
        if let Err(e) = std::fs::create_dir(&staging) {
            deregister(&staging);
            return Err(anyhow::anyhow!("cannot create {}: {e}", staging.display()));
        }
        Ok(st)
    }

    /// The directory to write the run into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Puts the staging directory in place of `out`: the old `out` (if any) is renamed aside,
    /// the staging directory renamed to `out`, then the old one removed. Under the registry
    /// lock, so a signal sees either the old state or the new one.
    pub fn commit(mut self) -> anyhow::Result<()> {
        let parent = self
            .staging
            .parent()
            .unwrap_or(Path::new("."))
            .to_path_buf();
        let name = self
            .out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let old = parent.join(format!(
            ".{name}.old-{}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let mut g = in_flight();
        if g.stopped {
            anyhow::bail!("interrupted: {} not written", self.out.display());
        }
        let had_old = std::fs::symlink_metadata(&self.out).is_ok();
        if had_old {
            std::fs::rename(&self.out, &old).with_context(|| {
                format!("cannot move {} to {}", self.out.display(), old.display())
            })?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.out) {
            if had_old {
                let _ = std::fs::rename(&old, &self.out);
            }
            return Err(anyhow::anyhow!(
                "cannot move {} to {}: {e}",
                self.staging.display(),
                self.out.display()
            ));
        }
        g.paths.retain(|p| p != &self.staging);
        if had_old {
            g.paths.push(old.clone());
        }
        drop(g);
        self.committed = true;
        if had_old {
            remove_any(&old);
            deregister(&old);
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            remove_any(&self.staging);
            deregister(&self.staging);
        }
        let _ = std::fs::remove_file(&self.lock);
        deregister(&self.lock);
    }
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
        remove_any(&p);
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
