//! The flight-record CSV: one row per sample, degrees at the edge.

use aero_model::FlightRecord;
use std::fmt::Write;

/// The columns of a record, in order.
pub const COLUMNS: [&str; 12] = [
    "t_s",
    "airspeed_mps",
    "alpha_deg",
    "q_dps",
    "theta_deg",
    "altitude_m",
    "ax_mps2",
    "az_mps2",
    "axk_mps2",
    "nz_g",
    "de_deg",
    "de_loaded_deg",
];

/// The extra truth columns.
pub const TRUTH_COLUMNS: [&str; 2] = ["qdot_dps2", "alphadot_dps"];

/// Renders `rec` as CSV (shortest round-trip decimal form: identical inputs, identical bytes).
/// With `truth`, the true `qdot` and `alphadot` are appended.
pub fn to_csv(rec: &FlightRecord, truth: bool) -> String {
    let mut s = String::with_capacity(rec.len() * 200);
    s.push_str(&COLUMNS.join(","));
    if truth {
        s.push(',');
        s.push_str(&TRUTH_COLUMNS.join(","));
    }
    s.push('\n');
    let d = f64::to_degrees;
    for k in 0..rec.len() {
        let row = [
            rec.t_s[k],
            rec.airspeed_mps[k],
            d(rec.alpha_rad[k]),
            d(rec.q_rad_s[k]),
            d(rec.theta_rad[k]),
            rec.altitude_m[k],
            rec.ax_mps2[k],
            rec.az_mps2[k],
            rec.axk_mps2[k],
            rec.nz_g[k],
            d(rec.de_rad[k]),
            d(rec.de_loaded_rad[k]),
        ];
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            let _ = write!(s, "{v}");
        }
        if truth {
            let _ = write!(s, ",{},{}", d(rec.qdot_rad_s2[k]), d(rec.alphadot_rad_s[k]));
        }
        s.push('\n');
    }
    s
}
