//! Prints Table 2 for the research airliner's own linearisation against the nonlinear
//! airframe (virtual flight test, default 100 Hz test plan), as text and Markdown.
//!
//! `cargo run -p ccar60-validate --example table2 [-- AIRSPEED_MPS ALTITUDE_M]`
use aero_model::{linearise, research_airliner, trim, TrimCondition};
use ccar60_validate::{validate_against_airframe, TestPlan, ToleranceSet};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let cond = TrimCondition {
        airspeed_mps: args.first().copied().unwrap_or(68.0),
        altitude_m: args.get(1).copied().unwrap_or(1000.0),
        flight_path_rad: 0.0,
    };
    let t = trim(&research_airliner(), cond)?;
    let model = linearise(&t)?;
    let plan = TestPlan::default();
    let v = validate_against_airframe(&model, &t, &ToleranceSet::ccar60(), &plan)?;
    println!(
        "research airliner at {} m/s, {} m: its linearisation against the nonlinear airframe\n",
        cond.airspeed_mps, cond.altitude_m
    );
    println!("{}", v.render_text());
    println!("{}", v.render_markdown());
    Ok(())
}
