//! Data preparation: plottable runs, deterministic decimation, axis ranges.

use super::*;

// ---------------------------------------------------------------------------------------------
// Data preparation.

pub(crate) fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS
}

pub(crate) fn usable_x(v: f64, log_x: bool) -> bool {
    usable(v) && (!log_x || v >= 1.0 / MAX_ABS)
}

/// Splits a series into runs of consecutive plottable points.
pub(crate) fn line_runs(x: &[f64], y: &[f64], log_x: bool) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for (&xi, &yi) in x.iter().zip(y) {
        if usable_x(xi, log_x) && usable(yi) {
            cur.push((xi, yi));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Splits a band into runs of consecutive plottable (x, lower, upper) triples.
pub(crate) fn band_runs(b: &Band, log_x: bool) -> Vec<Vec<(f64, f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for ((&xi, &lo), &hi) in b.x.iter().zip(b.lower).zip(b.upper) {
        if usable_x(xi, log_x) && usable(lo) && usable(hi) {
            cur.push((xi, lo, hi));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Bucket size for decimation: 1 (no decimation) up to [`MAX_POINTS_UNDECIMATED`] points,
/// else about one bucket per pixel column of the plot.
pub(crate) fn bucket_size(total: usize, plot_width_px: u32) -> usize {
    if total <= MAX_POINTS_UNDECIMATED {
        1
    } else {
        total.div_ceil(plot_width_px.max(100) as usize)
    }
}

/// Min/max per bucket of `chunk` consecutive points, in original order, first and last kept.
pub(crate) fn decimate_line(run: &[(f64, f64)], chunk: usize) -> Vec<(f64, f64)> {
    if chunk <= 1 || run.len() <= 2 {
        return run.to_vec();
    }
    let mut out = Vec::with_capacity(2 * run.len() / chunk + 4);
    let mut last: Option<usize> = None;
    let mut push = |i: usize, out: &mut Vec<(f64, f64)>| {
        if last != Some(i) {
            out.push(run[i]);
            last = Some(i);
        }
    };
    push(0, &mut out);
    for start in (0..run.len()).step_by(chunk) {
        let end = (start + chunk).min(run.len());
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if run[i].1 < run[imin].1 {
                imin = i;
            }
            if run[i].1 > run[imax].1 {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        push(a, &mut out);
        push(b, &mut out);
    }
    push(run.len() - 1, &mut out);
    out
}

/// Per bucket: first x, lowest lower, highest upper; the last triple kept exactly.
pub(crate) fn decimate_band(run: &[(f64, f64, f64)], chunk: usize) -> Vec<(f64, f64, f64)> {
    if chunk <= 1 || run.len() <= 2 {
        return run.to_vec();
    }
    let mut out: Vec<(f64, f64, f64)> = run
        .chunks(chunk)
        .map(|c| {
            let lo = c.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = c.iter().map(|p| p.2).fold(f64::NEG_INFINITY, f64::max);
            (c[0].0, lo, hi)
        })
        .collect();
    out.push(run[run.len() - 1]);
    out
}

/// Running minimum and maximum.
#[derive(Clone, Copy)]
pub(crate) struct Extent {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

impl Extent {
    fn new() -> Self {
        Extent {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
    fn add(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }
    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}

/// True when `lo..hi` is too narrow to draw ticks (constant data).
pub(crate) fn degenerate(lo: f64, hi: f64) -> bool {
    hi - lo <= 1e-9 * lo.abs().max(hi.abs()) || hi - lo < 1e-290
}

pub(crate) fn linear_x_range(e: Extent) -> (f64, f64) {
    if e.is_empty() {
        return (0.0, 1.0);
    }
    if degenerate(e.lo, e.hi) {
        let c = 0.5 * (e.lo + e.hi);
        let d = if c.abs() > 1e-290 { 0.1 * c.abs() } else { 1.0 };
        return (c - d, c + d);
    }
    (e.lo, e.hi)
}

pub(crate) fn y_range(e: Extent) -> (f64, f64) {
    if e.is_empty() {
        return (0.0, 1.0);
    }
    if degenerate(e.lo, e.hi) {
        let c = 0.5 * (e.lo + e.hi);
        let d = if c.abs() > 1e-290 { 0.1 * c.abs() } else { 1.0 };
        return (c - d, c + d);
    }
    let m = 0.05 * (e.hi - e.lo);
    (e.lo - m, e.hi + m)
}

/// Whole decades covering the data (at least one decade).
pub(crate) fn log_x_range(e: Extent) -> (f64, f64) {
    if e.is_empty() {
        return (1.0, 10.0);
    }
    let lo = 10f64.powf(e.lo.log10().floor());
    let mut hi = 10f64.powf(e.hi.log10().ceil());
    if hi <= lo * 1.000001 {
        hi = lo * 10.0;
    }
    (lo, hi)
}

/// Everything a panel draws, in data coordinates, already cleaned and decimated.
pub(crate) struct Prepared {
    pub(crate) lines: Vec<Vec<Vec<(f64, f64)>>>,
    pub(crate) bands: Vec<Vec<Vec<(f64, f64, f64)>>>,
    pub(crate) vlines: Vec<(f64, String)>,
    pub(crate) x: (f64, f64),
    pub(crate) y: (f64, f64),
    pub(crate) empty: bool,
}

pub(crate) fn prepare(p: &Panel, plot_width_px: u32) -> Prepared {
    let mut ex = Extent::new();
    let mut ey = Extent::new();
    let lines: Vec<_> = p
        .series
        .iter()
        .map(|s| {
            let runs = line_runs(s.x, s.y, p.log_x);
            let total: usize = runs.iter().map(Vec::len).sum();
            let chunk = bucket_size(total, plot_width_px);
            let runs: Vec<_> = runs.iter().map(|r| decimate_line(r, chunk)).collect();
            for &(x, y) in runs.iter().flatten() {
                ex.add(x);
                ey.add(y);
            }
            runs
        })
        .collect();
    let bands: Vec<_> = p
        .bands
        .iter()
        .map(|b| {
            let runs = band_runs(b, p.log_x);
            let total: usize = runs.iter().map(Vec::len).sum();
            let chunk = bucket_size(total, plot_width_px);
            let runs: Vec<_> = runs.iter().map(|r| decimate_band(r, chunk)).collect();
            for &(x, lo, hi) in runs.iter().flatten() {
                ex.add(x);
                ey.add(lo);
                ey.add(hi);
            }
            runs
        })
        .collect();
    let empty = ex.is_empty();
    let vlines: Vec<_> = p
        .vlines
        .iter()
        .filter(|(x, _)| usable_x(*x, p.log_x))
        .cloned()
        .collect();
    if !empty {
        for (x, _) in &vlines {
            ex.add(*x);
        }
    }
    let x = if p.log_x {
        log_x_range(ex)
    } else {
        linear_x_range(ex)
    };
    let vlines = vlines
        .into_iter()
        .filter(|(v, _)| *v >= x.0 && *v <= x.1)
        .collect();
    Prepared {
        lines,
        bands,
        vlines,
        x,
        y: y_range(ey),
        empty,
    }
}
