//! Tolerance sets: the numbers of the objective tests, as data.
//!
//! The shipped sets are `configs/tolerances/ccar60.toml` and `configs/tolerances/faa-part60.toml`
//! (identical numbers: CCAR-60 is harmonised with FAA 14 CFR Part 60, Appendix A, Table A2A,
//! tests 2.c.9 "Phugoid Dynamics" and 2.c.10 "Short Period Dynamics"). [`ToleranceSet::ccar60`]
//! and [`ToleranceSet::faa_part60`] return the same values without a file.

use crate::error::ValidationError;

/// Phugoid tolerances (Part 60 App. A Table A2A test 2.c.9).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PhugoidTolerances {
    /// Period, +- percent of the reference (10).
    pub period_pct: f64,
    /// Time to half or double amplitude, +- percent of the reference (10).
    pub time_to_half_or_double_pct: f64,
    /// Damping ratio, +- absolute (0.02); the alternative to the amplitude-time tolerance.
    pub damping_ratio_abs: f64,
}

/// Short-period tolerances (Part 60 App. A Table A2A test 2.c.10).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ShortPeriodTolerances {
    /// Pitch angle, +- deg (1.5).
    pub pitch_angle_deg: f64,
    /// Pitch rate, +- deg/s (2.0; the alternative to the pitch-angle tolerance).
    pub pitch_rate_deg_s: f64,
    /// Normal acceleration, +- g (0.10).
    pub normal_acceleration_g: f64,
    /// Length of the short-period comparison window after the onset of the input, s
    /// (not set by the rule; an engineering choice recorded with the tolerances).
    pub window_s: f64,
}

/// Bands for the channels of a measured-data validation that Table A2A's tests 2.c.9 and
/// 2.c.10 do not cover (optional in the file; the defaults are shown).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct RecordBands {
    /// Airspeed band, +- kt (3; the airspeed tolerance of Table A2A tests 2.c.1-2.c.4).
    pub airspeed_kt: f64,
    /// Angle-of-attack band, +- deg (1.5; Table A2A gives none for these tests: aeroid uses
    /// the pitch-angle tolerance).
    pub angle_of_attack_deg: f64,
}

impl Default for RecordBands {
    fn default() -> Self {
        RecordBands {
            airspeed_kt: 3.0,
            angle_of_attack_deg: 1.5,
        }
    }
}

/// A named set of objective-test tolerances with its source.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ToleranceSet {
    /// Short name shown in reports (`"CCAR-60"`).
    pub name: String,
    /// Citation of the rule the numbers come from.
    pub source: String,
    /// Phugoid test.
    pub phugoid: PhugoidTolerances,
    /// Short-period test.
    pub short_period: ShortPeriodTolerances,
    /// Extra bands of a measured-data validation (`[record]`, optional).
    #[cfg_attr(feature = "serde", serde(default))]
    pub record: RecordBands,
}

const CCAR60_SOURCE: &str = "CCAR-60 (CAAC rules for the qualification and use of flight simulation training devices), harmonised with FAA 14 CFR Part 60 Appendix A Table A2A: test 2.c.9 phugoid dynamics, test 2.c.10 short period dynamics";
const PART60_SOURCE: &str = "FAA 14 CFR Part 60 Appendix A (Qualification Performance Standards for Airplane Full Flight Simulators), Table A2A: test 2.c.9 phugoid dynamics, test 2.c.10 short period dynamics";

impl ToleranceSet {
    fn standard(name: &str, source: &str) -> Self {
        ToleranceSet {
            name: name.into(),
            source: source.into(),
            phugoid: PhugoidTolerances {
                period_pct: 10.0,
                time_to_half_or_double_pct: 10.0,
                damping_ratio_abs: 0.02,
            },
            short_period: ShortPeriodTolerances {
                pitch_angle_deg: 1.5,
                pitch_rate_deg_s: 2.0,
                normal_acceleration_g: 0.10,
                window_s: 20.0,
            },
            record: RecordBands::default(),
        }
    }

    /// The CCAR-60 set (same numbers as `configs/tolerances/ccar60.toml`).
    pub fn ccar60() -> Self {
        Self::standard("CCAR-60", CCAR60_SOURCE)
    }

    /// The FAA Part 60 set (same numbers as `configs/tolerances/faa-part60.toml`).
    pub fn faa_part60() -> Self {
        Self::standard("FAA 14 CFR Part 60", PART60_SOURCE)
    }

    /// Checks that every tolerance is finite and positive; the error names the key.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let entries: [(&'static str, f64); 9] = [
            ("phugoid.period_pct", self.phugoid.period_pct),
            (
                "phugoid.time_to_half_or_double_pct",
                self.phugoid.time_to_half_or_double_pct,
            ),
            ("phugoid.damping_ratio_abs", self.phugoid.damping_ratio_abs),
            (
                "short_period.pitch_angle_deg",
                self.short_period.pitch_angle_deg,
            ),
            (
                "short_period.pitch_rate_deg_s",
                self.short_period.pitch_rate_deg_s,
            ),
            (
                "short_period.normal_acceleration_g",
                self.short_period.normal_acceleration_g,
            ),
            ("short_period.window_s", self.short_period.window_s),
            ("record.airspeed_kt", self.record.airspeed_kt),
            (
                "record.angle_of_attack_deg",
                self.record.angle_of_attack_deg,
            ),
        ];
        for (key, value) in entries {
            if !value.is_finite() {
                return Err(ValidationError::InvalidTolerance {
                    key,
                    value,
                    reason: "must be finite",
                });
            }
            if value <= 0.0 {
                return Err(ValidationError::InvalidTolerance {
                    key,
                    value,
                    reason: "must be positive",
                });
            }
        }
        for (key, value) in [
            ("phugoid.period_pct", self.phugoid.period_pct),
            (
                "phugoid.time_to_half_or_double_pct",
                self.phugoid.time_to_half_or_double_pct,
            ),
        ] {
            if value >= 100.0 {
                return Err(ValidationError::InvalidTolerance {
                    key,
                    value,
                    reason: "a percentage tolerance must be below 100",
                });
            }
        }
        if self.phugoid.damping_ratio_abs >= 2.0 {
            return Err(ValidationError::InvalidTolerance {
                key: "phugoid.damping_ratio_abs",
                value: self.phugoid.damping_ratio_abs,
                reason: "a damping-ratio tolerance of 2 or more accepts anything",
            });
        }
        Ok(())
    }
}
