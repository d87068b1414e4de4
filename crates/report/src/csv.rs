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

/// Significant digits of a sensor's value in a record written at [`Precision::Sensor`]
/// (C's `%.6g`): a relative resolution of 5e-6 at worst, finer than any flight-test sensor
/// (a 16-bit converter resolves 1.5e-5 of its range).
pub const SENSOR_DIGITS: usize = 6;

/// How many digits a record's values are written with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// [`SENSOR_DIGITS`] significant digits in the shortest form (`%.6g`-style), time with
    /// the digits that resolve a ten-thousandth of the sample interval ([`time_digits`]):
    /// measured records (`run --out`, `simulate`).
    #[default]
    Sensor,
    /// The shortest decimal form that reads back as the same `f64` (up to 17 digits): the
    /// noise-free truth (`simulate --truth`).
    Full,
}

/// Writes `v` with `digits` (1 to 17) significant digits in the shortest form: C's
/// `%.{digits}g` without its padded exponent (trailing zeros dropped, the exponent form
/// below 1e-4 and from 10^digits on); with 6 digits `0.0123457`, `68.1235`, `100`, `1e-7`,
/// `1.23457e6`. Non-finite values are written as Rust writes them (`NaN`, `inf`). Rust's
/// `f64` parser (the CSV reader's) reads every form back.
///
/// ```
/// let mut s = String::new();
/// report::csv::write_g(&mut s, 68.123456789, 6);
/// s.push(',');
/// report::csv::write_g(&mut s, -1.234567e-7, 6);
/// assert_eq!(s, "68.1235,-1.23457e-7");
/// ```
pub fn write_g(out: &mut String, v: f64, digits: usize) {
    let digits = digits.clamp(1, 17);
    if !v.is_finite() {
        let _ = write!(out, "{v}");
        return;
    }
    if v == 0.0 {
        out.push('0');
        return;
    }
    // The exponent after rounding to `digits` (999999.5 is 1e6 at 6 digits).
    let sci = format!("{:.*e}", digits - 1, v);
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if exp < -4 || exp >= digits as i32 {
        out.push_str(trim_zeros(mantissa));
        let _ = write!(out, "e{exp}");
    } else {
        let decimals = (digits as i32 - 1 - exp) as usize;
        out.push_str(trim_zeros(&format!("{v:.decimals$}")));
    }
}

/// `s` without the trailing zeros of its fraction (and without a bare `.`).
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// The significant digits the time column of a record at [`Precision::Sensor`] is written
/// with: enough to resolve a ten-thousandth of the mean sample interval at the record's
/// largest time (the readers accept steps within 2 % of the nominal one), at least
/// [`SENSOR_DIGITS`]: 8 for 50 s at 100 Hz, 12 for 3600 s at 10 kHz. A record of fewer than
/// two samples, or whose time does not increase, gets 17.
pub fn time_digits(t_s: &[f64]) -> usize {
    let (Some(first), Some(last)) = (t_s.first(), t_s.last()) else {
        return 17;
    };
    let dt = (last - first) / (t_s.len().max(2) - 1) as f64;
    let tmax = first.abs().max(last.abs());
    if !(dt > 0.0 && dt.is_finite() && tmax.is_finite()) {
        return 17;
    }
    if tmax == 0.0 {
        return SENSOR_DIGITS;
    }
    let d = (tmax / (dt * 1e-4)).log10().ceil();
    (d.max(SENSOR_DIGITS as f64) as usize).min(17)
}

/// Renders `rec` as CSV at `precision` (identical inputs, identical bytes). With `truth`,
/// the true `qdot` and `alphadot` are appended.
pub fn to_csv(rec: &FlightRecord, truth: bool, precision: Precision) -> String {
    let mut s = String::with_capacity(
        rec.len()
            * match precision {
                Precision::Sensor => 110,
                Precision::Full => 220,
            },
    );
    let (t_digits, digits) = match precision {
        Precision::Sensor => (time_digits(&rec.t_s), SENSOR_DIGITS),
        Precision::Full => (0, 0),
    };
    // Writes one value: `{}` (shortest round trip) at full precision, else `digits`.
    let put = |s: &mut String, v: f64, digits: usize| {
        if digits == 0 {
            let _ = write!(s, "{v}");
        } else {
            write_g(s, v, digits);
        }
    };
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
            put(&mut s, *v, if i == 0 { t_digits } else { digits });
        }
        if truth {
            for v in [d(rec.qdot_rad_s2[k]), d(rec.alphadot_rad_s[k])] {
                s.push(',');
                put(&mut s, v, digits);
            }
        }
        s.push('\n');
    }
    s
}
