//! The shipped tolerance files and the rejection of bad values.

use ccar60_validate::{ToleranceSet, ValidationError};

const CCAR60: &str = include_str!("../../../../configs/tolerances/ccar60.toml");
const PART60: &str = include_str!("../../../../configs/tolerances/faa-part60.toml");

#[test]
fn shipped_files_parse_and_match_the_builtins() {
    let c: ToleranceSet = toml::from_str(CCAR60).unwrap();
    let f: ToleranceSet = toml::from_str(PART60).unwrap();
    c.validate().unwrap();
    f.validate().unwrap();
    assert_eq!(c, ToleranceSet::ccar60());
    assert_eq!(f, ToleranceSet::faa_part60());
    // Part 60 App. A Table A2A tests 2.c.9 and 2.c.10, copied from the rule.
    for t in [&c, &f] {
        assert_eq!(t.phugoid.period_pct, 10.0);
        assert_eq!(t.phugoid.time_to_half_or_double_pct, 10.0);
        assert_eq!(t.phugoid.damping_ratio_abs, 0.02);
        assert_eq!(t.short_period.pitch_angle_deg, 1.5);
        assert_eq!(t.short_period.pitch_rate_deg_s, 2.0);
        assert_eq!(t.short_period.normal_acceleration_g, 0.10);
        assert!(t.source.contains("Table A2A") && t.source.contains("2.c.9"));
    }
    assert!(CCAR60.contains("1.2/s") && PART60.contains("1.2/s"));
}

#[test]
fn record_bands_are_optional() {
    let cut: String = CCAR60
        .lines()
        .take_while(|l| !l.starts_with("[record]"))
        .collect::<Vec<_>>()
        .join("\n");
    let t: ToleranceSet = toml::from_str(&cut).unwrap();
    assert_eq!(t.record, ToleranceSet::ccar60().record);
}

fn with(key: &str, value: &str) -> String {
    CCAR60
        .lines()
        .map(|l| {
            if l.split('=').next().map(str::trim) == Some(key) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn bad_values_are_rejected_naming_the_key() {
    let cases = [
        ("period_pct", "-10.0", "phugoid.period_pct"),
        ("period_pct", "150.0", "phugoid.period_pct"),
        (
            "time_to_half_or_double_pct",
            "0.0",
            "phugoid.time_to_half_or_double_pct",
        ),
        ("damping_ratio_abs", "nan", "phugoid.damping_ratio_abs"),
        ("pitch_angle_deg", "inf", "short_period.pitch_angle_deg"),
        ("pitch_rate_deg_s", "-2.0", "short_period.pitch_rate_deg_s"),
        (
            "normal_acceleration_g",
            "0",
            "short_period.normal_acceleration_g",
        ),
        ("window_s", "-1", "short_period.window_s"),
        ("airspeed_kt", "0", "record.airspeed_kt"),
        ("angle_of_attack_deg", "-1.5", "record.angle_of_attack_deg"),
    ];
    for (key, value, full) in cases {
        let t: ToleranceSet = toml::from_str(&with(key, value)).unwrap();
        let e = t.validate().unwrap_err();
        match &e {
            ValidationError::InvalidTolerance { key: k, .. } => assert_eq!(*k, full),
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains(full), "{e}");
    }
}

#[test]
fn unknown_and_missing_keys_are_parse_errors() {
    let typo = CCAR60.replace("period_pct = 10.0", "period_percent = 10.0");
    let e = toml::from_str::<ToleranceSet>(&typo).unwrap_err();
    assert!(e.to_string().contains("period_percent"), "{e}");
    let missing = CCAR60.replace("damping_ratio_abs = 0.02", "");
    let e = toml::from_str::<ToleranceSet>(&missing).unwrap_err();
    assert!(e.to_string().contains("damping_ratio_abs"), "{e}");
}
