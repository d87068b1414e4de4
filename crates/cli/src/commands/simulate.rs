//! `aeroid simulate CAMPAIGN --case NAME --out FILE.csv [--truth] [--seed N]`: the virtual
//! flight-test record of one case as CSV.

use crate::error::input_error;
use crate::fsio::write_atomic;
use std::path::Path;

/// Flies the case ([`campaign::pipeline::simulate_case`]) and writes its record
/// ([`report::csv::to_csv`]) to `out`.
pub fn run(
    path: &Path,
    case: &str,
    out: &Path,
    truth: bool,
    seed: Option<u64>,
) -> anyhow::Result<String> {
    let plan = campaign::load_campaign(path)?;
    let name = plan.case(case)?.name.clone();
    if out.is_dir() {
        return Err(input_error(format!(
            "{}: is a directory; give a CSV file name",
            out.display()
        )));
    }
    let rec = campaign::pipeline::simulate_case(&plan, case, seed, truth)?;
    write_atomic(out, report::csv::to_csv(&rec, truth).as_bytes())?;
    Ok(format!(
        "wrote {} ({} samples, case `{name}`{})\n",
        out.display(),
        rec.len(),
        if truth { ", truth" } else { "" }
    ))
}
