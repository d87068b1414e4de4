//! Data and result quality checks that every method runs, so that a result that may be wrong
//! is never silent: spikes and dropouts in the records, a time column in the wrong unit, and
//! estimates that are not determined by the data or fit poorly.
//!
//! * **Spikes and dropouts** (a Hampel-type test, Pearson 2002): per channel, the residual
//!   `r_i = x_i - median(x_{i-2..=i+2})` against the record's robust scale
//!   `s = 1.4826 median|r|`; a sample is an outlier when `|r_i| > max(`[`SPIKE_SIGMAS`]` s,
//!   `[`SPIKE_RANGE_FRACTION`]` (p99 - p1))`, the second term keeping smooth noise-free signals
//!   (whose `s` is near zero) from false alarms at their peaks; and only when such samples are
//!   few ([`MAX_OUTLIER_FRACTION`] of the record, at least [`MAX_OUTLIER_FRACTION_COUNT`]),
//!   since many are the channel's own character (a coarsely quantised density). A dropout
//!   (`-99999`) or a spike of a tenth of the channel's range is found; sensor noise is not.
//! * **Time units**: a sample interval above [`MAX_PLAUSIBLE_DT_S`] (a time column in ms?) or
//!   below [`MIN_PLAUSIBLE_DT_S`] is warned of.
//! * **Estimates**: a free parameter whose coloured-residual standard error is more than
//!   [`MAX_RELATIVE_STD_ERROR`] of its magnitude (a t-ratio below 2: not significantly
//!   different from zero, SIDPAC's rule) and an equation with R^2 below [`MIN_R_SQUARED`] get
//!   a warning; bias parameters (`*_0`, trim offsets) are not judged by their relative error.

use crate::data::Manoeuvre;
use crate::model::Estimates;

/// Robust standard deviations of the local-median residual beyond which a sample is an
/// outlier.
pub const SPIKE_SIGMAS: f64 = 10.0;
/// Fraction of the channel's 1-99 % range a local-median residual must also exceed.
pub const SPIKE_RANGE_FRACTION: f64 = 0.1;
/// Most samples (as a fraction of the record) that count as isolated spikes or dropouts; more
/// are the channel's own character (coarse quantisation, noise near its range) and are not
/// reported.
pub const MAX_OUTLIER_FRACTION: f64 = 0.005;
/// The count allowed for any record length (with [`MAX_OUTLIER_FRACTION`]).
pub const MAX_OUTLIER_FRACTION_COUNT: usize = 3;
/// Largest plausible sample interval of a flight-test record, s (above: time in ms?).
pub const MAX_PLAUSIBLE_DT_S: f64 = 1.0;
/// Smallest plausible sample interval, s (below: a time column in another unit?).
pub const MIN_PLAUSIBLE_DT_S: f64 = 1e-4;
/// Largest relative coloured-residual standard error before a parameter is warned of.
pub const MAX_RELATIVE_STD_ERROR: f64 = 0.5;
/// Smallest R^2 of an equation before its fit is warned of.
pub const MIN_R_SQUARED: f64 = 0.5;

/// The key of `x` whose integer order is `f64::total_cmp`'s order (the transform `total_cmp`
/// itself applies); its own inverse.
fn order_key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ ((((b >> 63) as u64) >> 1) as i64)
}

fn from_order_key(k: i64) -> f64 {
    f64::from_bits((k ^ ((((k >> 63) as u64) >> 1) as i64)) as u64)
}

/// A selection network for the middle one of five (Paeth's, as in Devillard, "Fast median
/// search: an ANSI C implementation", 1998): seven compare-exchanges, after which position 2
/// holds the median. (Of the exchanges' outputs only those that reach position 2 are used,
/// so the compiler keeps ten of the fourteen minima and maxima; the full sorting network of
/// five (Knuth, TAOCP 5.3.4) that it replaces has nine exchanges.) The median is one of the
/// inputs, whichever correct network selects it, so no result depends on the choice; the
/// test `median_networks_select_the_middle_of_every_five` checks every 0-1-2 input (the 0-1
/// principle).
const MEDIAN5: [(usize, usize); 7] = [(0, 1), (3, 4), (0, 3), (1, 4), (1, 2), (2, 3), (1, 2)];

/// The middle one of five keys, by [`MEDIAN5`] (no branches).
fn median5(mut w: [i64; 5]) -> i64 {
    for (i, j) in MEDIAN5 {
        let (lo, hi) = (w[i].min(w[j]), w[i].max(w[j]));
        w[i] = lo;
        w[j] = hi;
    }
    w[2]
}

/// [`median5`]'s network on floats without NaN, by plain comparisons (one `minsd`/`maxsd`
/// each: `f64::min`'s NaN rules cost four instructions per exchange and are not needed here).
fn median5_f64(mut w: [f64; 5]) -> f64 {
    for (i, j) in MEDIAN5 {
        let (a, b) = (w[i], w[j]);
        let (lo, hi) = (if b < a { b } else { a }, if b < a { a } else { b });
        w[i] = lo;
        w[j] = hi;
    }
    w[2]
}

/// The `k`-th smallest (0-based) of `v` by selection (O(n) on average; `v` is reordered).
fn kth<T: Ord + Copy>(v: &mut [T], k: usize) -> T {
    *v.select_nth_unstable(k).1
}

/// The 0-based sorted positions of the 1 % and 99 % points of `n` samples (nearest rank).
fn percentile_indices(n: usize) -> (usize, usize) {
    let index = |q: f64| ((q * (n - 1) as f64).round() as usize).min(n - 1);
    (index(0.01), index(0.99))
}

/// A lower bound of `p99 - p1` ([`outliers`]' percentiles) of a channel without NaN, in two
/// passes and no selection; 0 when none is found (and for a channel with an infinity).
///
/// With `a = max - (max - min) / 4` and `b = min + (max - min) / 4`: when fewer than `k_hi + 1`
/// samples are below `a`, the `k_hi`-th smallest (p99) is not among them, so `p99 >= a`; when
/// at least `k_lo + 1` samples are at most `b`, `p1 <= b`. (Sorted in `total_cmp` order the
/// values are non-decreasing as floats too, so "below `a`" is a prefix. A NaN would break
/// this: it sorts first or last by its sign and is never below `a`; the caller passes none.)
/// Then `p99 - p1 >= a - b`, and rounding, being monotone, keeps that order between the
/// computed differences and their products with [`SPIKE_RANGE_FRACTION`]. A channel passes
/// the counts when a hundredth of it lies in each outer quarter of its span (any swinging
/// signal); one that does not gets 0, and the selections. Both passes run in four lanes
/// (a minimum, a maximum and a count do not depend on the order).
fn range_bound(x: &[f64]) -> f64 {
    let n = x.len();
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    // plain comparisons: without NaN, `f64::min`'s rules are not needed
    let (lo, hi) = chunks.clone().fold(
        ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]),
        |(mut lo, mut hi), c| {
            for l in 0..4 {
                lo[l] = if c[l] < lo[l] { c[l] } else { lo[l] };
                hi[l] = if c[l] > hi[l] { c[l] } else { hi[l] };
            }
            (lo, hi)
        },
    );
    let min = lo.iter().chain(rest).fold(f64::INFINITY, |m, &v| m.min(v));
    let max = hi
        .iter()
        .chain(rest)
        .fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    let quarter = 0.25 * (max - min);
    let (a, b) = (max - quarter, min + quarter);
    let bound = a - b;
    if !(bound.is_finite() && bound > 0.0) {
        return 0.0;
    }
    let (k_lo, k_hi) = percentile_indices(n);
    let (below_a, upto_b) = chunks.fold(([0u64; 4], [0u64; 4]), |(mut ba, mut ub), c| {
        for l in 0..4 {
            ba[l] += u64::from(c[l] < a);
            ub[l] += u64::from(c[l] <= b);
        }
        (ba, ub)
    });
    let below_a = below_a.iter().sum::<u64>() + rest.iter().filter(|&&v| v < a).count() as u64;
    let upto_b = upto_b.iter().sum::<u64>() + rest.iter().filter(|&&v| v <= b).count() as u64;
    if below_a <= k_hi as u64 && upto_b > k_lo as u64 {
        bound
    } else {
        0.0
    }
}

/// The outlier samples of one channel (0-based), see the module documentation.
///
/// O(n), with the results of full sorts in `f64::total_cmp` order: the median of each
/// five-sample window once (the first and last two samples share the end windows), by a
/// selection network on the floats (on their integer order keys when the channel has a NaN);
/// the robust scale and the 1 % and 99 % points by selections on integer keys. Most channels
/// need no selection: a noisy one is settled by a lower bound of the robust scale (one
/// counting pass), a smooth one by a lower bound of the 1-99 % range (two passes).
pub fn outliers(x: &[f64]) -> Vec<usize> {
    let n = x.len();
    if n < 5 {
        return Vec::new();
    }
    let order_keys = || -> Vec<i64> { x.iter().map(|&v| order_key(v)).collect() };
    // |r_i| of every sample, window k = i - 2 clamped to the record.
    let abs_r = |med: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (x[i] - med[i.saturating_sub(2).min(n - 5)]).abs())
            .collect()
    };
    // (`fold` rather than `any`: no early exit, so the pass is vectorised)
    let has_nan = x.iter().fold(false, |a, v| a | v.is_nan());
    let r_abs: Vec<f64> = if has_nan {
        let keys = order_keys();
        abs_r(
            &(0..n - 4)
                .map(|k| from_order_key(median5(keys[k..k + 5].try_into().unwrap())))
                .collect::<Vec<_>>(),
        )
    } else {
        // Without NaN, f64 order is total_cmp's but for the sign of zero: the median is the
        // same number (a zero of either sign gives the same |x - m|), so the window medians
        // run as a float network the compiler vectorises.
        // |r_i| in one pass: sample i >= 2 against the window centred on it, the first and
        // last two against the end windows (what `abs_r` computes from the medians, without
        // storing them).
        let first = median5_f64(x[..5].try_into().expect("n >= 5"));
        let last = median5_f64(x[n - 5..].try_into().expect("n >= 5"));
        let windows = x.iter().zip(&x[1..]).zip(&x[2..]).zip(&x[3..]).zip(&x[4..]);
        let mut r = Vec::with_capacity(n);
        r.extend(x[..2].iter().map(|v| (v - first).abs()));
        r.extend(
            windows
                .zip(&x[2..n - 2])
                .map(|(((((&a, &b), &c), &d), &e), &xi)| (xi - median5_f64([a, b, c, d, e])).abs()),
        );
        r.extend(x[n - 2..].iter().map(|v| (v - last).abs()));
        r
    };
    // The limit is at least SPIKE_SIGMAS s (`f64::max` of a number and NaN is the number), so
    // when no |r| exceeds that no sample is an outlier, whatever the range. The common case
    // (noise alone) is settled here without a selection: `s >= t * 1.4826` once more than
    // half the |r| are at least `t` (both middle elements are then at least `t`; a NaN counts
    // as below, which can only send a record on to the full computation).
    // The largest in four lanes (a maximum does not depend on the order; `f64::max` skips NaN
    // in any order and every |r| is +0 or above).
    let mut lanes = [0.0f64; 4];
    let mut chunks = r_abs.chunks_exact(4);
    for c in &mut chunks {
        for (l, &v) in lanes.iter_mut().zip(c) {
            *l = l.max(v);
        }
    }
    let largest = chunks
        .remainder()
        .iter()
        .fold(lanes.iter().fold(0.0f64, |a, &v| a.max(v)), |a, &v| {
            a.max(v)
        });
    if largest == 0.0 {
        return Vec::new();
    }
    let mut t = largest / (SPIKE_SIGMAS * 1.4826);
    while SPIKE_SIGMAS * (1.4826 * t) < largest {
        t = t.next_up();
    }
    if r_abs.iter().filter(|&&v| v >= t).count() > n / 2 {
        return Vec::new();
    }
    // The limit is also at least SPIKE_RANGE_FRACTION (p99 - p1). A smooth channel (a
    // noise-free command, a sweep) has |r| far below that, and is settled here without the
    // three selections, by a bound of the range instead of the range (see `range_bound`).
    if !has_nan && largest <= SPIKE_RANGE_FRACTION * range_bound(x) {
        return Vec::new();
    }
    // |r| has no sign bit: its bits as integers are in total_cmp order (NaN last).
    let mut abs: Vec<u64> = r_abs.iter().map(|v| v.to_bits()).collect();
    let upper = f64::from_bits(kth(&mut abs, n / 2));
    let median_abs = if n % 2 == 1 {
        upper
    } else {
        // After the selection abs[..n / 2] holds the n / 2 smallest: the largest of them is
        // the lower middle element.
        let lower = f64::from_bits(*abs[..n / 2].iter().max().expect("n >= 5"));
        0.5 * (lower + upper)
    };
    let s = 1.4826 * median_abs;
    // The same test with the exact `s`, before the two selections of the 1 % and 99 % points.
    if largest <= SPIKE_SIGMAS * s {
        return Vec::new();
    }
    let mut keys = order_keys();
    let (k_lo, k_hi) = percentile_indices(n);
    let hi = kth(&mut keys, k_hi);
    // The k_hi smallest are now in keys[..k_hi]: the 1 % point is among them.
    let lo = if k_lo < k_hi {
        kth(&mut keys[..k_hi], k_lo)
    } else {
        hi
    };
    let range = from_order_key(hi) - from_order_key(lo);
    let limit = (SPIKE_SIGMAS * s).max(SPIKE_RANGE_FRACTION * range);
    if limit.is_nan() || limit <= 0.0 {
        return Vec::new();
    }
    let bad: Vec<usize> = (0..n).filter(|&i| r_abs[i] > limit).collect();
    // Many "outliers" are the signal's own character (a coarsely quantised channel, noise
    // comparable to its range), not isolated faults.
    if bad.len() > MAX_OUTLIER_FRACTION_COUNT.max((MAX_OUTLIER_FRACTION * n as f64) as usize) {
        return Vec::new();
    }
    bad
}

/// Warnings on the records: spikes or dropouts per channel, implausible sample intervals.
pub fn record_warnings(manoeuvres: &[Manoeuvre]) -> Vec<String> {
    let mut out = Vec::new();
    for m in manoeuvres {
        let dt = m.dt_s();
        if dt > MAX_PLAUSIBLE_DT_S {
            out.push(format!(
                "record `{}`: the sample interval is {dt} s; is the time column in milliseconds (or another unit than seconds)?",
                m.name
            ));
        } else if dt < MIN_PLAUSIBLE_DT_S {
            out.push(format!(
                "record `{}`: the sample interval is {dt:e} s ({:.0} Hz); is the time column in seconds?",
                m.name,
                1.0 / dt
            ));
        }
        let channels = m
            .signals
            .iter()
            .map(|(s, v)| (s.name().to_string(), v))
            .chain(m.named.iter().map(|(k, v)| (k.clone(), v)));
        for (name, v) in channels {
            let bad = outliers(v);
            if let Some(&i) = bad.first() {
                out.push(format!(
                    "record `{}`: signal `{name}` has {} sample(s) that look like spikes or dropouts (first: sample {}, t = {} s, value {:.6e} in SI); check the data or cut them out with a window",
                    m.name,
                    bad.len(),
                    i + 1,
                    m.t_s[i],
                    v[i]
                ));
            }
        }
    }
    out
}

/// Warnings on estimates: parameters not determined by the data, poorly fitted equations.
pub fn estimate_warnings(est: &Estimates) -> Vec<String> {
    let mut out = Vec::new();
    for p in &est.parameters {
        if p.fixed || p.name.ends_with("_0") {
            continue;
        }
        let rel = p.std_error_colored / p.estimate.abs();
        if rel > MAX_RELATIVE_STD_ERROR {
            out.push(format!(
                "{}: relative standard error {:.0} % (above {:.0} %): not determined by the data (the excitation does not move it, or the term does not belong in the model)",
                p.name,
                100.0 * rel,
                100.0 * MAX_RELATIVE_STD_ERROR
            ));
        }
    }
    for e in &est.equations {
        if e.r_squared < MIN_R_SQUARED {
            out.push(format!(
                "equation `{}`: poor fit, R^2 = {:.3} (below {MIN_R_SQUARED}): the model or the data may be wrong",
                e.name, e.r_squared
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_networks_select_the_middle_of_every_five() {
        // Every input over {0, 1, 2} (a comparator network selects the median of every input
        // when it does of every 0-1 input; three values also cover ties), then signed zeros.
        for code in 0..3i64.pow(5) {
            let w: [i64; 5] = std::array::from_fn(|k| (code / 3i64.pow(k as u32)) % 3);
            let mut sorted = w;
            sorted.sort();
            assert_eq!(median5(w), sorted[2], "{w:?}");
            assert_eq!(median5_f64(w.map(|v| v as f64)), sorted[2] as f64, "{w:?}");
            let keys = w.map(|v| order_key(v as f64 - 1.0));
            assert_eq!(
                from_order_key(median5(keys)),
                sorted[2] as f64 - 1.0,
                "{w:?}"
            );
        }
        let m = median5_f64([-0.0, 0.0, 1.0, -1.0, 0.0]);
        assert_eq!(m, 0.0);
    }
}
