//! Ctrl-C (SIGINT, and SIGTERM where `ctrlc` handles it): stop without leaving partial output.
//!
//! Every output file of aeroid is written by [`crate::fsio::write_atomic`] (a temporary
//! sibling, then a rename), so a file is either complete or absent. On an interrupt the
//! handler installed by [`install`] stops further writes, deletes the temporary files in
//! flight, prints one line on stderr and exits with status 130 (128 + SIGINT, the shell
//! convention). Files already renamed into place are complete; `report.json` and `report.md`
//! are written last, so their presence means the run finished.
//!
//! The binary calls [`install`] first thing in `main`; calling it twice is harmless.

use std::sync::OnceLock;

/// Exit status of an interrupted run (128 + SIGINT).
pub const INTERRUPTED_EXIT_CODE: i32 = 130;

static INSTALLED: OnceLock<bool> = OnceLock::new();

/// Installs the handler (once per process; later calls do nothing). If the platform refuses
/// a handler, aeroid runs without one (an interrupt then ends the process the default way;
/// temporary files, hidden `.NAME.tmp-PID-N`, may be left but are never taken for results).
pub fn install() {
    INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            let removed = crate::fsio::remove_temporaries_and_block(true);
            eprintln!(
                "aeroid: interrupted{}",
                if removed > 0 {
                    format!(" ({removed} unfinished file(s) removed)")
                } else {
                    String::new()
                }
            );
            std::process::exit(INTERRUPTED_EXIT_CODE);
        })
        .is_ok()
    });
}
