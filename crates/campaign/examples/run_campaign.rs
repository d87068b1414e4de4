//! Runs a campaign file through the library and prints each case's M_alpha error:
//! `cargo run -p campaign --example run_campaign -- configs/campaigns/table1.toml`.
use campaign::{load_campaign, run_plan, RunOptions, Silent};

fn main() -> Result<(), campaign::CampaignError> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("configs/campaigns/table1.toml".into());
    let plan = load_campaign(path.as_ref())?;
    let (report, _) = run_plan(&plan, &RunOptions::default(), &Silent)?;
    for case in &report.cases {
        let err = case
            .parameters
            .get("M_alpha")
            .and_then(|p| p.relative_error_pct);
        println!("{:<45} M_alpha error {:?} %", case.name, err);
    }
    Ok(())
}
