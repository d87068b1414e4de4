//! `aeroid simulate CAMPAIGN --case ID --out FILE.csv [--truth] [--seed N]`: the virtual
//! flight-test record of one case as CSV (measured: at sensor precision, 6 significant
//! digits; `--truth`: every digit).

use super::{campaign_inputs, canonical};
use crate::error::input_error;
use crate::fsio::{resolve_out, write_atomic};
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
    let (id, name) = {
        let c = plan.case(case)?;
        (c.id.clone(), c.name.clone())
    };
    // A symbolic link is written through (its target replaced, the link kept).
    let target = resolve_out(out)?;
    if let Ok(m) = std::fs::metadata(&target) {
        if m.is_dir() {
            return Err(input_error(format!(
                "{}: is a directory; give a CSV file name",
                out.display()
            )));
        }
        if !m.is_file() {
            return Err(input_error(format!(
                "{}: is not a regular file (a device, a pipe or a socket); give a CSV file name",
                out.display()
            )));
        }
    }
    let canon = canonical(&target);
    if let Some(input) = campaign_inputs(&plan)
        .into_iter()
        .find(|i| canonical(i) == canon)
    {
        return Err(input_error(format!(
            "{}: is the input file {}; give another CSV file name",
            out.display(),
            input.display()
        )));
    }
    let rec = campaign::pipeline::simulate_case(&plan, case, seed, truth)?;
    let precision = if truth {
        report::csv::Precision::Full
    } else {
        report::csv::Precision::Sensor
    };
    write_atomic(
        &target,
        report::csv::to_csv(&rec, truth, precision).as_bytes(),
    )?;
    Ok(format!(
        "wrote {} ({} samples, case {id} `{name}`{})\n",
        out.display(),
        rec.len(),
        if truth { ", truth" } else { "" }
    ))
}
