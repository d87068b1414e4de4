//! Signals (SIGINT, SIGTERM, SIGHUP; SIGXFSZ): stop without leaving partial output.
//!
//! Every output file of aeroid is written by [`crate::fsio::write_atomic`] (a temporary
//! sibling, then a rename), and `run --out DIR` writes into a staging directory beside DIR
//! that replaces DIR only when complete ([`crate::fsio::Staging`]). On a signal the handler
//! stops further writes, deletes the temporaries in flight (files, the staging directory,
//! the `--out` lock), prints one line on stderr and exits with 128 + the signal's number:
//! 130 (SIGINT), 143 (SIGTERM), 129 (SIGHUP).
//!
//! On unix, [`install`] blocks these signals in the calling thread before any other thread
//! exists (so every thread inherits the mask) and waits for them in a thread of its own
//! (`sigwait`): no code runs in a signal context. SIGXFSZ (a write past `ulimit -f`) is
//! blocked too, so such a write fails with EFBIG: an I/O error, exit 1, temporaries removed
//! by the normal error path. Elsewhere `ctrlc` handles Ctrl-C (exit 130).
//!
//! The binary calls [`install`] first thing in `main`; calling it twice is harmless.

use std::sync::OnceLock;

/// Exit status of a run ended by SIGINT (128 + 2).
pub const INTERRUPTED_EXIT_CODE: i32 = 130;

static INSTALLED: OnceLock<bool> = OnceLock::new();

/// Removes the temporaries, prints one line naming the signal and exits with `code`.
fn stop(what: &str, code: i32) -> ! {
    let removed = crate::fsio::remove_temporaries_and_block(true);
    eprintln!(
        "aeroid: {what}{}",
        if removed > 0 {
            format!(" ({removed} unfinished file(s) removed)")
        } else {
            String::new()
        }
    );
    std::process::exit(code);
}

/// Installs the handler (once per process; later calls do nothing). Must be called before
/// any thread is started. If the platform refuses, aeroid runs without one (a signal then
/// ends the process the default way; temporaries are hidden `.NAME.tmp-PID-N` files and
/// `.NAME.staging-PID-N` directories, never taken for results).
pub fn install() {
    INSTALLED.get_or_init(imp::install);
}

#[cfg(unix)]
mod imp {
    use nix::sys::signal::{SigSet, Signal};

    pub fn install() -> bool {
        let mut set = SigSet::empty();
        for s in [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP] {
            set.add(s);
        }
        let mut blocked = set;
        blocked.add(Signal::SIGXFSZ);
        if blocked.thread_block().is_err() {
            return false;
        }
        let waiter = std::thread::Builder::new()
            .name("aeroid-signals".into())
            .spawn(move || loop {
                match set.wait() {
                    Ok(Signal::SIGINT) => super::stop("interrupted", super::INTERRUPTED_EXIT_CODE),
                    Ok(Signal::SIGTERM) => super::stop("terminated (SIGTERM)", 143),
                    Ok(Signal::SIGHUP) => super::stop("hangup (SIGHUP)", 129),
                    _ => {}
                }
            });
        if waiter.is_err() {
            // No thread to take them: let the signals end the process the default way.
            let _ = set.thread_unblock();
            return false;
        }
        true
    }
}

#[cfg(not(unix))]
mod imp {
    pub fn install() -> bool {
        ctrlc::set_handler(|| super::stop("interrupted", super::INTERRUPTED_EXIT_CODE)).is_ok()
    }
}
