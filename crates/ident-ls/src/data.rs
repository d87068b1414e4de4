//! Manoeuvres (time histories of canonical signals, SI) and reading them from CSV.

use crate::error::IdentError;
use crate::units::{Signal, Unit};
use std::collections::BTreeMap;
use std::path::Path;

/// Largest magnitude a CSV value may have (in the file's own units): squares of larger
/// values overflow the least-squares sums, and no flight-test quantity comes near it.
pub const MAX_ABS_VALUE: f64 = 1e12;

/// Fewest samples a manoeuvre (or a window of one) may have.
pub const MIN_SAMPLES: usize = 10;

/// Largest accepted deviation of any time step from the nominal (median) step, relative to
/// the nominal step. Equation-error
/// estimation and the differentiator assume uniform sampling.
pub const TIME_STEP_TOLERANCE: f64 = 0.02;

/// One manoeuvre: a uniformly sampled record of canonical signals, SI units and radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Manoeuvre {
    /// Name used in messages (the file name for records read from CSV).
    pub name: String,
    /// Time, s (strictly increasing, uniform).
    pub t_s: Vec<f64>,
    /// Signals, SI, one value per time sample.
    pub signals: BTreeMap<Signal, Vec<f64>>,
}

/// A time-axis problem: index of the offending sample and the message.
fn check_time(t: &[f64]) -> Result<(), (usize, String)> {
    for (i, v) in t.iter().enumerate() {
        if !v.is_finite() {
            return Err((i, format!("time {v} is not a finite number")));
        }
    }
    for i in 1..t.len() {
        if t[i] <= t[i - 1] {
            return Err((
                i,
                format!(
                    "time {} s is not greater than the previous sample's {} s (time must increase strictly)",
                    t[i],
                    t[i - 1]
                ),
            ));
        }
    }
    if t.len() >= 2 {
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let dt = steps[steps.len() / 2];
        for i in 1..t.len() {
            let step = t[i] - t[i - 1];
            if (step - dt).abs() > TIME_STEP_TOLERANCE * dt {
                return Err((
                    i,
                    format!(
                        "irregular sampling: step {:.6} s differs from the nominal {:.6} s by more than {:.0} %",
                        step,
                        dt,
                        100.0 * TIME_STEP_TOLERANCE
                    ),
                ));
            }
        }
    }
    Ok(())
}

impl Manoeuvre {
    /// Creates a manoeuvre after checking it: every signal as long as `t_s`, all values
    /// finite, time strictly increasing and uniform (within [`TIME_STEP_TOLERANCE`]),
    /// at least [`MIN_SAMPLES`] samples. Errors name the manoeuvre, the signal and the
    /// 1-based sample.
    pub fn new(
        name: impl Into<String>,
        t_s: Vec<f64>,
        signals: BTreeMap<Signal, Vec<f64>>,
    ) -> Result<Self, IdentError> {
        let name = name.into();
        if t_s.len() < MIN_SAMPLES {
            return Err(IdentError::data(
                &name,
                None,
                None,
                None,
                format!("{} samples; at least {MIN_SAMPLES} are needed", t_s.len()),
            ));
        }
        check_time(&t_s)
            .map_err(|(i, m)| IdentError::data(&name, Some("time"), Some(i + 1), None, m))?;
        for (sig, v) in &signals {
            if v.len() != t_s.len() {
                return Err(IdentError::data(
                    &name,
                    Some(sig.name()),
                    None,
                    None,
                    format!("{} values but {} time samples", v.len(), t_s.len()),
                ));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(IdentError::data(
                    &name,
                    Some(sig.name()),
                    Some(i + 1),
                    None,
                    format!("value {} is not a finite number", v[i]),
                ));
            }
        }
        Ok(Manoeuvre { name, t_s, signals })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True when there are no samples (never for a checked manoeuvre).
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// The nominal sample interval `(t_last - t_first) / (n - 1)`, s.
    pub fn dt_s(&self) -> f64 {
        let n = self.t_s.len();
        if n < 2 {
            return f64::NAN;
        }
        (self.t_s[n - 1] - self.t_s[0]) / (n - 1) as f64
    }

    /// A signal, if present.
    pub fn signal(&self, s: Signal) -> Option<&[f64]> {
        self.signals.get(&s).map(Vec::as_slice)
    }

    /// The samples with `t0_s <= t <= t1_s` (a tolerance of 1e-6 of a step on both ends).
    /// Errors (naming the manoeuvre and the window) when fewer than [`MIN_SAMPLES`] remain.
    pub fn window(&self, t0_s: f64, t1_s: f64) -> Result<Manoeuvre, IdentError> {
        let tol = 1e-6 * self.dt_s().abs().max(1e-12);
        let i0 = self.t_s.iter().position(|&t| t >= t0_s - tol);
        let i1 = self.t_s.iter().rposition(|&t| t <= t1_s + tol);
        let (i0, i1) = match (i0, i1) {
            (Some(a), Some(b)) if b + 1 >= a + MIN_SAMPLES => (a, b),
            (Some(a), Some(b)) if b >= a => {
                return Err(self.window_error(t0_s, t1_s, b + 1 - a));
            }
            _ => return Err(self.window_error(t0_s, t1_s, 0)),
        };
        let signals = self
            .signals
            .iter()
            .map(|(k, v)| (*k, v[i0..=i1].to_vec()))
            .collect();
        Ok(Manoeuvre {
            name: self.name.clone(),
            t_s: self.t_s[i0..=i1].to_vec(),
            signals,
        })
    }

    fn window_error(&self, t0: f64, t1: f64, n: usize) -> IdentError {
        IdentError::data(
            &self.name,
            Some("time"),
            None,
            None,
            format!(
                "the window {t0} s to {t1} s holds {n} samples (the record spans {} s to {} s); at least {MIN_SAMPLES} are needed",
                self.t_s.first().copied().unwrap_or(f64::NAN),
                self.t_s.last().copied().unwrap_or(f64::NAN)
            ),
        )
    }
}

/// Which CSV column holds a canonical signal, and in which unit.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnSpec {
    /// The canonical signal.
    pub signal: Signal,
    /// The CSV column header.
    pub column: String,
    /// The unit of the column's values.
    pub unit: Unit,
}

/// Reads one manoeuvre from a CSV file with a header row. `time_column` is in seconds.
/// Values are converted to SI. Errors name the file, the column and the row (1-based data
/// row and the file's line number): a missing column, a value that is not a number, NaN or
/// infinity, non-increasing or irregular time, an empty file, a header without data, a unit
/// that does not fit its signal, fewer than [`MIN_SAMPLES`] rows.
pub fn read_csv(
    path: &Path,
    time_column: &str,
    columns: &[ColumnSpec],
) -> Result<Manoeuvre, IdentError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| IdentError::data(&file, None, None, None, format!("cannot read: {e}")))?;
    read_csv_bytes(&file, &bytes, time_column, columns)
}

/// As [`read_csv`], from bytes already in memory; `source` names them in errors.
pub fn read_csv_bytes(
    source: &str,
    bytes: &[u8],
    time_column: &str,
    columns: &[ColumnSpec],
) -> Result<Manoeuvre, IdentError> {
    let file = source;
    for (i, c) in columns.iter().enumerate() {
        c.unit
            .check_for(c.signal)
            .map_err(|e| IdentError::data(file, Some(&c.column), None, None, e.to_string()))?;
        if columns[..i].iter().any(|o| o.signal == c.signal) {
            return Err(IdentError::data(
                file,
                Some(&c.column),
                None,
                None,
                format!("signal `{}` is mapped twice", c.signal),
            ));
        }
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(bytes);
    let headers = rdr
        .headers()
        .map_err(|e| IdentError::data(file, None, None, Some(1), format!("bad header: {e}")))?
        .clone();
    if headers.is_empty() || headers.iter().all(|h| h.is_empty()) {
        return Err(IdentError::data(
            file,
            None,
            None,
            None,
            "empty file (no header row)",
        ));
    }
    for (i, h) in headers.iter().enumerate() {
        if !h.is_empty() && headers.iter().skip(i + 1).any(|g| g == h) {
            return Err(IdentError::data(
                file,
                Some(h),
                None,
                Some(1),
                "the header names this column twice",
            ));
        }
    }
    let find = |name: &str| -> Result<usize, IdentError> {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            IdentError::data(
                file,
                Some(name),
                None,
                Some(1),
                format!(
                    "no such column in the header (columns: {})",
                    headers.iter().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    };
    let t_idx = find(time_column)?;
    let idx: Vec<usize> = columns
        .iter()
        .map(|c| find(&c.column))
        .collect::<Result<_, _>>()?;
    let factors: Vec<f64> = columns.iter().map(|c| c.unit.si_factor()).collect();
    let mut t = Vec::new();
    let mut vals: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
    let mut lines: Vec<u64> = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut row = 0usize;
    loop {
        let more = rdr.read_record(&mut record).map_err(|e| {
            let line = e.position().map(|p| p.line());
            IdentError::data(
                file,
                None,
                Some(row + 1),
                line,
                format!("malformed CSV: {e}"),
            )
        })?;
        if !more {
            break;
        }
        row += 1;
        let line = record
            .position()
            .map(|p| p.line())
            .unwrap_or(row as u64 + 1);
        let parse = |col: usize, name: &str| -> Result<f64, IdentError> {
            let s = record.get(col).unwrap_or("");
            let v: f64 = s.parse().map_err(|_| {
                IdentError::data(
                    file,
                    Some(name),
                    Some(row),
                    Some(line),
                    format!("`{s}` is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(IdentError::data(
                    file,
                    Some(name),
                    Some(row),
                    Some(line),
                    format!("value `{s}` is not finite"),
                ));
            }
            if v.abs() > MAX_ABS_VALUE {
                return Err(IdentError::data(
                    file,
                    Some(name),
                    Some(row),
                    Some(line),
                    format!("value `{s}` is beyond {MAX_ABS_VALUE:e}: no flight-test quantity is that large (a unit or export error?)"),
                ));
            }
            Ok(v)
        };
        t.push(parse(t_idx, time_column)?);
        for (k, c) in columns.iter().enumerate() {
            vals[k].push(parse(idx[k], &c.column)? * factors[k]);
        }
        lines.push(line);
    }
    if t.is_empty() {
        return Err(IdentError::data(
            file,
            None,
            None,
            None,
            "no data rows (only the header)",
        ));
    }
    check_time(&t).map_err(|(i, m)| {
        IdentError::data(file, Some(time_column), Some(i + 1), Some(lines[i]), m)
    })?;
    if t.len() < MIN_SAMPLES {
        return Err(IdentError::data(
            file,
            None,
            None,
            None,
            format!("{} data rows; at least {MIN_SAMPLES} are needed", t.len()),
        ));
    }
    let signals = columns
        .iter()
        .zip(vals)
        .map(|(c, v)| (c.signal, v))
        .collect();
    Manoeuvre::new(file, t, signals)
}
