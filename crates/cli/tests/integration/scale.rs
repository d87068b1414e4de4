//! A campaign of 1 000 cases runs in bounded memory: the flight records are dropped once a
//! case is summarised, so the peak resident memory does not grow with the number of cases.

use crate::support;

#[cfg(target_os = "linux")]
fn peak_rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_thousand_case_campaign_runs_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let n_cases = 1000;
    let mut campaign = support::Campaign::bundled("scale").validation_disabled();
    for i in 0..n_cases {
        // 20 s records: retained, 1000 of them would hold about 230 MB of flight records
        let w0 = 1.0 + (i % 10) as f64 * 0.1;
        campaign = campaign.case(
            &format!("c{i:04}"),
            20.0,
            support::sweep(20.0, w0, 0.15, 20.0),
        );
    }
    let path = dir.path().join("scale.toml");
    std::fs::write(&path, campaign.text()).unwrap();
    let plan = campaign::load_campaign(&path).unwrap();
    let before = peak_rss_kb();
    let opts = campaign::RunOptions {
        validate: false,
        ..Default::default()
    };
    let (report, _) = campaign::run_plan(&plan, &opts, &campaign::Silent).unwrap();
    assert_eq!(report.cases.len(), n_cases);
    assert!(report
        .cases
        .iter()
        .all(|c| c.error.is_none() && c.parameters.contains_key("M_alpha")));
    let grown_mb = (peak_rss_kb() - before) as f64 / 1024.0;
    eprintln!("peak memory grew by {grown_mb:.1} MB over {n_cases} cases");
    assert!(
        grown_mb < 120.0,
        "peak memory grew by {grown_mb:.0} MB over {n_cases} cases"
    );
}
