//! Manoeuvres (time histories of canonical signals, SI) and reading them from CSV (and,
//! through [`read_record`], from MATLAB MAT-files: [`crate::mat`]).

use crate::error::IdentError;
use crate::units::{Signal, Unit};
use std::collections::BTreeMap;
use std::path::Path;

/// Largest magnitude a CSV value may have (in the file's own units): squares of larger
/// values overflow the least-squares sums, and no flight-test quantity comes near it.
pub const MAX_ABS_VALUE: f64 = 1e12;

/// Fewest samples a manoeuvre (or a window of one) may have.
pub const MIN_SAMPLES: usize = 10;

/// Longest piece of a file's content (a cell, a column name) that an error message quotes
/// in full; longer ones are cut there with an ellipsis and their length, so a CSV error is
/// one short line whatever the file holds (an unterminated quote makes one cell of the rest
/// of the file).
pub const MAX_QUOTED_CHARS: usize = 80;

/// `s` as an error message quotes it: control characters (newlines of a quoted cell) escaped,
/// at most [`MAX_QUOTED_CHARS`] characters, then `...` and the length.
pub fn quoted(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars().take(MAX_QUOTED_CHARS) {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    let n = s.chars().count();
    if n > MAX_QUOTED_CHARS {
        out.push_str(&format!("...({n} characters)"));
    }
    out
}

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
    /// Canonical signals, SI, one value per time sample.
    pub signals: BTreeMap<Signal, Vec<f64>>,
    /// Signals under the user's own names (any column of a record: `w`, `thrust`, `CL`,
    /// ...), SI, one value per time sample. A name here is never a canonical signal's name
    /// ([`Signal::name`]): those live in `signals`.
    pub named: BTreeMap<String, Vec<f64>>,
}

/// A time-axis problem: index of the offending sample and the message.
pub(crate) fn check_time(t: &[f64]) -> Result<(), (usize, String)> {
    check_increasing(t)?;
    // When the steps span at most the tolerance of the smallest, no step can differ from their
    // median by more than the tolerance of it (the median lies between the smallest and the
    // largest), and the median rule passes: skip its selection. In floating point too: the
    // steps lie within a factor 2 of each other, so their differences are exact (Sterbenz),
    // and `TOL * lo <= TOL * median` stays so after rounding.
    let (lo, hi) = t.windows(2).fold((f64::INFINITY, 0.0f64), |(lo, hi), w| {
        let s = w[1] - w[0];
        (if s < lo { s } else { lo }, if s > hi { s } else { hi })
    });
    if hi - lo <= TIME_STEP_TOLERANCE * lo {
        return Ok(());
    }
    check_uniform_by_median(t)
}

/// Every time finite and greater than the one before.
fn check_increasing(t: &[f64]) -> Result<(), (usize, String)> {
    if let Some(i) = aero_model::fastmath::first_non_finite(t) {
        return Err((i, format!("time {} is not a finite number", t[i])));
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
    Ok(())
}

/// Every step of an increasing `t` within [`TIME_STEP_TOLERANCE`] of the median step.
fn check_uniform_by_median(t: &[f64]) -> Result<(), (usize, String)> {
    if t.len() < 2 {
        return Ok(());
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // the upper median by selection (a sort's element at `len / 2`: in `total_cmp`'s order,
    // elements that compare equal are the same bits)
    let mid = steps.len() / 2;
    let dt = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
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
        Self::check_parts(&name, &t_s, &signals)?;
        Ok(Manoeuvre {
            name,
            t_s,
            signals,
            named: BTreeMap::new(),
        })
    }

    /// The checks of [`Manoeuvre::new`] on borrowed parts (the same errors, in the same
    /// order), for a caller that builds the manoeuvre from columns it wants back on failure.
    pub fn check_parts(
        name: &str,
        t_s: &[f64],
        signals: &BTreeMap<Signal, Vec<f64>>,
    ) -> Result<(), IdentError> {
        if t_s.len() < MIN_SAMPLES {
            return Err(IdentError::data(
                name,
                None,
                None,
                None,
                format!("{} samples; at least {MIN_SAMPLES} are needed", t_s.len()),
            ));
        }
        check_time(t_s)
            .map_err(|(i, m)| IdentError::data(name, Some("time"), Some(i + 1), None, m))?;
        for (sig, v) in signals {
            if v.len() != t_s.len() {
                return Err(IdentError::data(
                    name,
                    Some(sig.name()),
                    None,
                    None,
                    format!("{} values but {} time samples", v.len(), t_s.len()),
                ));
            }
            if let Some(i) = aero_model::fastmath::first_non_finite(v) {
                return Err(IdentError::data(
                    name,
                    Some(sig.name()),
                    Some(i + 1),
                    None,
                    format!("value {} is not a finite number", v[i]),
                ));
            }
        }
        Ok(())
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

    /// A signal by name: a canonical one ([`Signal::parse`]) or one of [`Manoeuvre::named`].
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        match Signal::parse(name) {
            Ok(s) => self.signal(s),
            Err(_) => self.named.get(name).map(Vec::as_slice),
        }
    }

    /// Every signal name present, canonical ones first (in [`Signal`] order), then the named.
    pub fn names(&self) -> Vec<&str> {
        self.signals
            .keys()
            .map(|s| s.name())
            .chain(self.named.keys().map(String::as_str))
            .collect()
    }

    /// Adds (or replaces) a signal by name: a canonical name goes to `signals`, any other to
    /// `named`. Errors (naming the manoeuvre, the signal and the 1-based sample) when the
    /// length differs from the time axis or a value is not finite.
    pub fn insert(&mut self, name: &str, values: Vec<f64>) -> Result<(), IdentError> {
        if values.len() != self.t_s.len() {
            return Err(IdentError::data(
                &self.name,
                Some(name),
                None,
                None,
                format!(
                    "{} values but {} time samples",
                    values.len(),
                    self.t_s.len()
                ),
            ));
        }
        if let Some(i) = aero_model::fastmath::first_non_finite(&values) {
            return Err(IdentError::data(
                &self.name,
                Some(name),
                Some(i + 1),
                None,
                format!("value {} is not a finite number", values[i]),
            ));
        }
        match Signal::parse(name) {
            Ok(s) => {
                self.signals.insert(s, values);
            }
            Err(_) => {
                self.named.insert(name.to_string(), values);
            }
        }
        Ok(())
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
        let named = self
            .named
            .iter()
            .map(|(k, v)| (k.clone(), v[i0..=i1].to_vec()))
            .collect();
        Ok(Manoeuvre {
            name: self.name.clone(),
            t_s: self.t_s[i0..=i1].to_vec(),
            signals,
            named,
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

/// Which CSV column (or MAT-file variable) holds a signal, under which name, and in which unit.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnSpec {
    /// The signal's name: a canonical one ([`Signal::name`]: `alpha`, `q`, ...) or the
    /// user's own (`w`, `thrust`, `pilot`), which must be a valid expression name
    /// (`[A-Za-z_][A-Za-z0-9_]*`).
    pub name: String,
    /// The CSV column header (the variable name in a MAT-file).
    pub column: String,
    /// The unit of the column's values.
    pub unit: Unit,
    /// The 1-based column of a matrix variable in a MAT-file (`data(:, index)`); `None` for
    /// a CSV column or a vector variable. A CSV record refuses an index.
    pub index: Option<usize>,
}

impl ColumnSpec {
    /// A column of canonical signal `signal`.
    pub fn canonical(signal: Signal, column: impl Into<String>, unit: Unit) -> Self {
        ColumnSpec {
            name: signal.name().to_string(),
            column: column.into(),
            unit,
            index: None,
        }
    }

    /// A column under any name (canonical or the user's own), without a matrix index.
    pub fn new(name: impl Into<String>, column: impl Into<String>, unit: Unit) -> Self {
        ColumnSpec {
            name: name.into(),
            column: column.into(),
            unit,
            index: None,
        }
    }

    /// The canonical signal of this column, when its name is one.
    pub fn signal(&self) -> Option<Signal> {
        Signal::parse(&self.name).ok()
    }

    /// Checks the column: a canonical signal's unit must measure its quantity (a named
    /// signal takes any unit); a named signal's name must be a valid expression name and not
    /// a reserved word (`bias`).
    pub fn check(&self) -> Result<(), IdentError> {
        match self.signal() {
            Some(s) => self.unit.check_for(s),
            None => check_signal_name(&self.name),
        }
    }
}

/// Checks a user's signal name: `[A-Za-z_][A-Za-z0-9_]*`, not `bias` (the constant
/// regressor).
pub fn check_signal_name(name: &str) -> Result<(), IdentError> {
    let mut chars = name.chars();
    let ok_start = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    if !ok_start || !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(IdentError::Spec(format!(
            "signal name `{name}` is not a name an expression can use (letters, digits and `_`, not starting with a digit)"
        )));
    }
    if name == "bias" {
        return Err(IdentError::Spec(
            "`bias` is the constant regressor and cannot name a signal".into(),
        ));
    }
    Ok(())
}

/// The largest flight-record CSV [`read_csv`] reads (256 MiB, some 2 million rows of 15
/// columns); it reads with this cap, so an endless file (`/dev/zero`) stops there.
pub const MAX_CSV_BYTES: u64 = 256 << 20;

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
    let bytes = read_capped(path, &file)?;
    read_csv_bytes(&file, &bytes, time_column, columns)
}

/// Reads a flight record of either kind: a MATLAB MAT-file ([`crate::mat::read_mat`]) when
/// its name ends in `.mat` or its bytes begin with a MAT-file header, else a CSV file
/// ([`read_csv`]). `time_index` is the 1-based column of a matrix time variable (MAT-files
/// only, as [`ColumnSpec::index`]). The same limits and errors as the reader it dispatches to.
pub fn read_record(
    path: &Path,
    time_column: &str,
    time_index: Option<usize>,
    columns: &[ColumnSpec],
) -> Result<Manoeuvre, IdentError> {
    let file = path.display().to_string();
    let bytes = read_capped(path, &file)?;
    let by_name = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mat"));
    if by_name || crate::mat::looks_like_mat(&bytes) {
        return crate::mat::read_mat_bytes(&file, &bytes, time_column, time_index, columns);
    }
    if time_index.is_some() {
        return Err(IdentError::data(
            &file,
            Some(time_column),
            None,
            None,
            "`index` addresses a column of a MAT-file's matrix variable; a CSV column is named by its header alone",
        ));
    }
    read_csv_bytes(&file, &bytes, time_column, columns)
}

/// The bytes of `path`, read with the cap [`MAX_CSV_BYTES`] (an endless file stops there).
pub(crate) fn read_capped(path: &Path, file: &str) -> Result<Vec<u8>, IdentError> {
    use std::io::Read;
    let cannot =
        |e: std::io::Error| IdentError::data(file, None, None, None, format!("cannot read: {e}"));
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(cannot)?
        .take(MAX_CSV_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_CSV_BYTES {
        return Err(too_large(file));
    }
    Ok(bytes)
}

/// The 1-based line of byte offsets into a text, asked in increasing order (each byte is
/// looked at once).
struct LineCounter<'a> {
    bytes: &'a [u8],
    at: usize,
    line: u64,
}

impl<'a> LineCounter<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        LineCounter {
            bytes,
            at: 0,
            line: 1,
        }
    }

    /// The line of the record the csv reader places at `offset`: that position can be the
    /// end of the previous line (the `\n` of a CRLF), so line ends there are skipped.
    fn line_at(&mut self, offset: usize) -> u64 {
        let mut end = offset.min(self.bytes.len());
        while matches!(self.bytes.get(end), Some(b'\r' | b'\n')) {
            end += 1;
        }
        if end > self.at {
            let n = self.bytes[self.at..end]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            self.line += n as u64;
            self.at = end;
        }
        self.line
    }
}

/// Most characters of header column names an error message lists.
const MAX_LISTED_CHARS: usize = 400;

/// The header's columns for an error message: each [`quoted`], as many as fit in
/// [`MAX_LISTED_CHARS`], then how many more.
fn column_list(headers: &csv::StringRecord) -> String {
    let mut out = String::new();
    for (i, h) in headers.iter().enumerate() {
        let q = quoted(h);
        if i > 0 && out.chars().count() + q.chars().count() > MAX_LISTED_CHARS {
            out.push_str(&format!(", ... {} more", headers.len() - i));
            break;
        }
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str(&q);
    }
    out
}

/// Checks a column map: each column ([`ColumnSpec::check`]), no signal mapped twice.
pub(crate) fn check_columns(file: &str, columns: &[ColumnSpec]) -> Result<(), IdentError> {
    for (i, c) in columns.iter().enumerate() {
        c.check()
            .map_err(|e| IdentError::data(file, Some(&c.column), None, None, e.to_string()))?;
        if columns[..i].iter().any(|o| o.name == c.name) {
            return Err(IdentError::data(
                file,
                Some(&c.column),
                None,
                None,
                format!("signal `{}` is mapped twice", c.name),
            ));
        }
    }
    Ok(())
}

/// A value of a record (in the file's units): finite and within [`MAX_ABS_VALUE`].
pub(crate) fn check_value(v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("value {v} is not finite"));
    }
    if v.abs() > MAX_ABS_VALUE {
        return Err(format!("value {v:e} is beyond {MAX_ABS_VALUE:e}: no flight-test quantity is that large (a unit or export error?)"));
    }
    Ok(())
}

/// The manoeuvre of a record read: at least [`MIN_SAMPLES`] (`what`: "data rows" or
/// "samples" in the message), canonical columns to `signals`, the others to `named`.
pub(crate) fn assemble(
    file: &str,
    t: Vec<f64>,
    columns: &[ColumnSpec],
    vals: Vec<Vec<f64>>,
    what: &str,
    lines: Option<&[u64]>,
) -> Result<Manoeuvre, IdentError> {
    if t.len() < MIN_SAMPLES {
        return Err(IdentError::data(
            file,
            None,
            None,
            None,
            format!("{} {what}; at least {MIN_SAMPLES} are needed", t.len()),
        ));
    }
    check_airspeed(file, columns, &vals, lines)?;
    let mut signals = BTreeMap::new();
    let mut named = BTreeMap::new();
    for (c, v) in columns.iter().zip(vals) {
        match c.signal() {
            Some(s) => {
                signals.insert(s, v);
            }
            None => {
                named.insert(c.name.clone(), v);
            }
        }
    }
    let mut m = Manoeuvre::new(file, t, signals)?;
    m.named = named;
    Ok(m)
}

/// The error of a flight record above [`MAX_CSV_BYTES`] (CSV or MAT-file).
pub(crate) fn too_large(source: &str) -> IdentError {
    IdentError::data(
        source,
        None,
        None,
        None,
        format!(
            "the file is larger than {} MiB (the limit for a flight record)",
            MAX_CSV_BYTES >> 20
        ),
    )
}

/// Airspeed is a magnitude: a negative one is a negated column (or a signed velocity
/// component), and it flips the sign of every airspeed-scaled estimate silently. `lines`:
/// the file line of each sample, where there are lines.
fn check_airspeed(
    file: &str,
    columns: &[ColumnSpec],
    vals: &[Vec<f64>],
    lines: Option<&[u64]>,
) -> Result<(), IdentError> {
    for (c, v) in columns.iter().zip(vals) {
        if c.signal() != Some(Signal::Airspeed) {
            continue;
        }
        if let Some(i) = v.iter().position(|&x| x < 0.0) {
            return Err(IdentError::data(
                file,
                Some(&c.column),
                Some(i + 1),
                lines.map(|l| l[i]),
                format!(
                    "airspeed {} m/s is negative (a negated column, or a velocity component instead of the airspeed?)",
                    v[i]
                ),
            ));
        }
    }
    Ok(())
}

/// As [`read_csv`], from bytes already in memory; `source` names them in errors.
pub fn read_csv_bytes(
    source: &str,
    bytes: &[u8],
    time_column: &str,
    columns: &[ColumnSpec],
) -> Result<Manoeuvre, IdentError> {
    let file = source;
    check_columns(file, columns)?;
    if let Some(c) = columns.iter().find(|c| c.index.is_some()) {
        return Err(IdentError::data(
            file,
            Some(&c.column),
            None,
            None,
            format!("signal `{}`: `index` addresses a column of a MAT-file's matrix variable; a CSV column is named by its header alone", c.name),
        ));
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
                    column_list(&headers)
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
    let mut lines_to = LineCounter::new(bytes);
    loop {
        let more = rdr.read_record(&mut record).map_err(|e| {
            let line = e.position().map(|p| lines_to.line_at(p.byte() as usize));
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
        // The line from the record's byte offset (the csv crate's own line count is one short
        // per line in a file with CRLF line ends).
        let line = match record.position() {
            Some(p) => lines_to.line_at(p.byte() as usize),
            None => row as u64 + 1,
        };
        let parse = |col: usize, name: &str| -> Result<f64, IdentError> {
            let s = record.get(col).unwrap_or("");
            let v: f64 = s.parse().map_err(|_| {
                IdentError::data(
                    file,
                    Some(name),
                    Some(row),
                    Some(line),
                    format!("`{}` is not a number", quoted(s)),
                )
            })?;
            if !v.is_finite() {
                return Err(IdentError::data(
                    file,
                    Some(name),
                    Some(row),
                    Some(line),
                    format!("value `{}` is not finite", quoted(s)),
                ));
            }
            if v.abs() > MAX_ABS_VALUE {
                return Err(IdentError::data(
                    file,
                    Some(name),
                    Some(row),
                    Some(line),
                    format!("value `{}` is beyond {MAX_ABS_VALUE:e}: no flight-test quantity is that large (a unit or export error?)", quoted(s)),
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
    assemble(file, t, columns, vals, "data rows", Some(&lines))
}

/// The manoeuvres with the derived signals of a model added (`[data.derived]`: `alpha =
/// atan(w / 44.5695)`), evaluated in order over each manoeuvre's columns, SI. `deriv(x)` is
/// the smoothed derivative `diff` of `x`. A derived signal a manoeuvre already has is kept as
/// it is (so deriving twice changes nothing); borrowed when there is nothing to derive.
///
/// Errors: a name that is neither a signal of the manoeuvre nor an earlier derived signal
/// (naming the derived signal and the unknown name), a value that is not finite (naming the
/// derived signal, the manoeuvre and the sample).
pub fn with_derived<'a>(
    manoeuvres: &'a [Manoeuvre],
    derived: &[crate::model::NamedExpr],
    diff: &crate::diff::Differentiation,
) -> Result<std::borrow::Cow<'a, [Manoeuvre]>, IdentError> {
    if derived.is_empty()
        || manoeuvres
            .iter()
            .all(|m| derived.iter().all(|d| m.column(&d.name).is_some()))
    {
        return Ok(std::borrow::Cow::Borrowed(manoeuvres));
    }
    let mut out = manoeuvres.to_vec();
    for m in &mut out {
        for d in derived {
            if m.column(&d.name).is_some() {
                continue;
            }
            let values = eval_on(m, &d.expr, diff).map_err(|e| match e {
                EvalError::Unknown(name) => IdentError::Spec(format!(
                    "derived signal `{}`: unknown signal `{name}` in `{}` (signals of `{}`: {})",
                    d.name,
                    d.expr,
                    m.name,
                    m.names().join(", ")
                )),
                EvalError::Ident(e) => e,
            })?;
            if let Some(i) = aero_model::fastmath::first_non_finite(&values) {
                return Err(IdentError::data(
                    &m.name,
                    Some(&d.name),
                    Some(i + 1),
                    None,
                    format!(
                        "derived signal `{} = {}` is {} here (outside its domain?)",
                        d.name, d.expr, values[i]
                    ),
                ));
            }
            m.insert(&d.name, values)?;
        }
    }
    Ok(std::borrow::Cow::Owned(out))
}

/// The manoeuvre at mid-samples `t_k + dt/2`, for equation error on a record whose inputs
/// are held between samples (zero-order hold): the signals named in `held` keep their value
/// at `t_k`, every other signal is the average of `t_k` and `t_(k+1)`, and each derivative
/// (`qdot`, `alphadot`, `vdot`) the record has no column for is the two-point difference
/// `(x_(k+1) - x_k) / dt` of its state. For a continuous-time model driven by held inputs
/// all three are right to `O(dt^2)` at the mid-sample, where the sample-aligned central
/// difference mixes the inputs before and after `t_k` (a half-sample delay).
///
/// Errors: a name in `held` that is no signal of the manoeuvre, fewer than 3 samples.
///
/// ```
/// use ident_ls::{data::mid_sample, Manoeuvre, Signal};
/// use std::collections::BTreeMap;
///
/// // q = 2 t under a held elevator: the mid-sample slope is exact, q is averaged.
/// let t: Vec<f64> = (0..12).map(|i| i as f64 * 0.5).collect();
/// let q: Vec<f64> = t.iter().map(|t| 2.0 * t).collect();
/// let de: Vec<f64> = (0..12).map(|i| 0.1 * i as f64).collect();
/// let m = Manoeuvre::new("m", t, BTreeMap::from([(Signal::Q, q), (Signal::Elevator, de)]))?;
/// let mid = mid_sample(&m, &["elevator".to_string()])?;
/// assert_eq!(mid.len(), 11);
/// assert_eq!(mid.t_s[..3], [0.25, 0.75, 1.25]);
/// assert_eq!(mid.signal(Signal::Qdot).unwrap()[..3], [2.0, 2.0, 2.0]);
/// assert_eq!(mid.signal(Signal::Q).unwrap()[..3], [0.5, 1.5, 2.5]);
/// assert_eq!(mid.signal(Signal::Elevator).unwrap()[..3], [0.0, 0.1, 0.2]);
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
pub fn mid_sample(m: &Manoeuvre, held: &[String]) -> Result<Manoeuvre, IdentError> {
    let n = m.len();
    if n < 3 {
        return Err(IdentError::data(
            &m.name,
            None,
            None,
            None,
            format!("mid-sample equation error needs at least 3 samples, got {n}"),
        ));
    }
    let names = m.names();
    for h in held {
        if m.column(h).is_none() {
            return Err(IdentError::Spec(format!(
                "held input `{h}` is no signal of `{}` (signals: {})",
                m.name,
                names.join(", ")
            )));
        }
    }
    let dt = m.dt_s();
    let mid = |name: &str, v: &[f64]| -> Vec<f64> {
        if held.iter().any(|h| h == name) {
            v[..n - 1].to_vec()
        } else {
            v.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
        }
    };
    let t: Vec<f64> = m.t_s.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let mut signals: BTreeMap<Signal, Vec<f64>> = m
        .signals
        .iter()
        .map(|(s, v)| (*s, mid(s.name(), v)))
        .collect();
    for (target, source) in [
        (Signal::Qdot, Signal::Q),
        (Signal::Alphadot, Signal::Alpha),
        (Signal::Vdot, Signal::Airspeed),
    ] {
        if let (None, Some(x)) = (m.signal(target), m.signal(source)) {
            signals.insert(target, x.windows(2).map(|w| (w[1] - w[0]) / dt).collect());
        }
    }
    let mut out = Manoeuvre::new(&m.name, t, signals)?;
    for (k, v) in &m.named {
        out.insert(k, mid(k, v))?;
    }
    Ok(out)
}

/// The manoeuvres equation error regresses: [`with_derived`], then [`mid_sample`] when the
/// spec names held inputs (`settings.held_inputs`).
pub(crate) fn equation_error_records<'a>(
    manoeuvres: &'a [Manoeuvre],
    spec: &crate::model::EstimationSpec,
) -> Result<std::borrow::Cow<'a, [Manoeuvre]>, IdentError> {
    let derived = with_derived(manoeuvres, &spec.derived, &spec.differentiation)?;
    if spec.settings.held_inputs.is_empty() {
        return Ok(derived);
    }
    derived
        .iter()
        .map(|m| mid_sample(m, &spec.settings.held_inputs))
        .collect::<Result<Vec<_>, _>>()
        .map(std::borrow::Cow::Owned)
}

/// Why an expression could not be evaluated over a manoeuvre.
pub(crate) enum EvalError {
    /// A name that is no column.
    Unknown(String),
    /// The differentiator failed.
    Ident(IdentError),
}

/// Evaluates `expr` over the columns of `m` (by [`Manoeuvre::column`]).
pub(crate) fn eval_on(
    m: &Manoeuvre,
    expr: &crate::expr::Expr,
    diff: &crate::diff::Differentiation,
) -> Result<Vec<f64>, EvalError> {
    eval_with(expr, m.len(), m.dt_s(), |name| m.column(name), diff)
}

/// Evaluates `expr` over `n` samples, the columns found by `column`.
pub(crate) fn eval_with<'c>(
    expr: &crate::expr::Expr,
    n: usize,
    dt_s: f64,
    column: impl Fn(&str) -> Option<&'c [f64]>,
    diff: &crate::diff::Differentiation,
) -> Result<Vec<f64>, EvalError> {
    let names = expr.names();
    let mut cols: Vec<&[f64]> = Vec::with_capacity(names.len());
    for name in &names {
        match column(name) {
            Some(c) => cols.push(c),
            None => return Err(EvalError::Unknown((*name).to_string())),
        }
    }
    let program = expr
        .compile(|name| names.iter().position(|n| *n == name))
        .map_err(|e| EvalError::Ident(IdentError::Spec(e.to_string())))?;
    program
        .try_eval(&cols, n, |y| diff.differentiate(y, dt_s))
        .map_err(EvalError::Ident)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// `check_time` as it was before the span shortcut: the median rule on every grid.
    fn check_time_by_median(t: &[f64]) -> Result<(), (usize, String)> {
        check_increasing(t)?;
        check_uniform_by_median(t)
    }

    #[test]
    fn time_checks_with_the_span_shortcut_are_those_of_the_median_rule() {
        // Grids k dt with jitter up to about twice the tolerance (so both sides of the span
        // test and of the median rule occur), occasional single outlying steps, and
        // rates from 1 Hz to 1 kHz at times up to 1e5 s (rounding of k / rate).
        let mut rng = rand::rngs::StdRng::seed_from_u64(19);
        let (mut passed, mut failed) = (0, 0);
        for case in 0..3000 {
            let n = rng.random_range(2..400);
            let rate_hz = [1.0, 20.0, 50.0, 100.0, 256.0, 1000.0][case % 6];
            let t0 = [0.0, 12.5, 1e5][case % 3];
            let jitter = rng.random_range(0.0..0.025) / rate_hz;
            let mut t: Vec<f64> = (0..n)
                .map(|k| t0 + k as f64 / rate_hz + rng.random_range(-0.5..0.5) * jitter)
                .collect();
            if case % 7 == 0 {
                let k = rng.random_range(1..n);
                let shift = rng.random_range(0.0..0.05) / rate_hz;
                t[k..].iter_mut().for_each(|v| *v += shift);
            }
            let fast = check_time(&t);
            assert_eq!(fast, check_time_by_median(&t), "case {case}: {t:?}");
            if fast.is_ok() {
                passed += 1;
            } else {
                failed += 1;
            }
        }
        // both outcomes are exercised
        assert!(
            passed > 300 && failed > 300,
            "{passed} passed, {failed} failed"
        );
    }
}
