//! The logarithmic frequency axis and tick-label formatting.

use super::*;

// ---------------------------------------------------------------------------------------------
// Log axis (own key points: plotters' log axis repeats the end decade when the range is one
// decade, and can drop the first decade to rounding).

/// A base-10 logarithmic axis over `lo..hi` (both > 0, whole decades).
pub(crate) struct LogAxis {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

impl LogAxis {
    /// Decade exponents inside the range.
    fn decades(&self) -> std::ops::RangeInclusive<i32> {
        // Clamped: the data are limited to 1e-150..1e150, this only guards the loop.
        let k0 = (self.lo.log10() - 1e-9).ceil().clamp(-300.0, 300.0) as i32;
        let k1 = (self.hi.log10() + 1e-9).floor().clamp(-300.0, 300.0) as i32;
        k0..=k1
    }

    /// Multiples `m * 10^k` (m in `mults`) inside the range, every `every`-th decade.
    fn points(&self, mults: &[f64], every: i32) -> Vec<f64> {
        let (lo, hi) = (self.lo * (1.0 - 1e-9), self.hi * (1.0 + 1e-9));
        let mut out = Vec::new();
        for k in self.decades().filter(|k| k.rem_euclid(every) == 0) {
            // Decades are exact powers of ten written as text and parsed: no drift.
            let d: f64 = format!("1e{k}").parse().unwrap_or(f64::NAN);
            for &m in mults {
                let v = m * d;
                if v >= lo && v <= hi {
                    out.push(v);
                }
            }
        }
        out
    }
}

impl Ranged for LogAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln());
        let px = f64::from(limit.0) + f * f64::from(limit.1 - limit.0);
        if px.is_finite() {
            px.round().clamp(-1e9, 1e9) as i32
        } else {
            limit.0
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        let n_dec = self.decades().count().max(1);
        let max = hint.max_num_points().max(1);
        const ALL: [f64; 9] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        if hint.weight().allow_light_points() && n_dec * 9 <= max {
            self.points(&ALL, 1)
        } else if n_dec * 3 <= max && n_dec <= 2 {
            self.points(&[1.0, 2.0, 5.0], 1)
        } else {
            let every = n_dec.div_ceil(max).max(1) as i32;
            self.points(&[1.0], every)
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

// ---------------------------------------------------------------------------------------------
// Tick labels.

/// Formats a linear-axis tick with as many decimals as the tick spacing needs.
pub(crate) fn fmt_linear(v: f64, lo: f64, hi: f64) -> String {
    let step = ((hi - lo) / 10.0).abs();
    let big = lo.abs().max(hi.abs());
    if v == 0.0 || v.abs() < 1e-6 * step {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&big) {
        let sig = ((big / step).log10().ceil() as i64 + 1).clamp(1, 15) as usize;
        return trim_exp(&format!("{:.*e}", sig - 1, v));
    }
    let decimals = (1 - step.log10().floor() as i64).clamp(0, 15) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Removes trailing zeros from the mantissa of `1.500e3`-style text.
pub(crate) fn trim_exp(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            format!("{m}e{e}")
        }
        None => s.to_string(),
    }
}

/// Formats a log-axis tick (decades and their multiples): short decimal or `1e-4` form.
pub(crate) fn fmt_log(v: f64) -> String {
    let r: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if (1e-3..1e5).contains(&r.abs()) {
        format!("{r}")
    } else {
        trim_exp(&format!("{r:e}"))
    }
}
