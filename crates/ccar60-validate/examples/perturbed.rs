//! Table 2 of a perturbed linearisation of the research airliner against the nonlinear
//! airframe: `cargo run -p ccar60-validate --example perturbed -- ROW COL FACTOR` multiplies
//! `A[ROW][COL]` by FACTOR (e.g. `2 1 2` doubles M_alpha).
use aero_model::{linearise, research_airliner, trim};
use ccar60_validate::{validate_against_airframe, TestPlan, ToleranceSet};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let row: usize = args.first().map_or(Ok(2), |a| a.parse())?;
    let col: usize = args.get(1).map_or(Ok(1), |a| a.parse())?;
    let factor: f64 = args.get(2).map_or(Ok(2.0), |a| a.parse())?;
    let cond = aero_model::RESEARCH_CONDITION;
    let t = trim(&research_airliner(), cond)?;
    let mut model = linearise(&t)?;
    if row >= 4 || col >= 4 {
        return Err("ROW and COL must be 0..3".into());
    }
    model.a[row][col] *= factor;
    let v = validate_against_airframe(&model, &t, &ToleranceSet::ccar60(), &TestPlan::default())?;
    println!("A[{row}][{col}] x {factor}:\n{}", v.render_text());
    Ok(())
}
