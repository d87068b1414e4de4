//! The error type of `ident-ls`.

use std::fmt;
use thiserror::Error;

/// Where in the input a problem was found: a file (or manoeuvre), optionally a column and a row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// File path (as given) or manoeuvre name.
    pub source: String,
    /// Column name (or canonical signal name) when the problem is in one column.
    pub column: Option<String>,
    /// 1-based data row (sample number) when the problem is in one row.
    pub row: Option<usize>,
    /// 1-based line number in the file, when known.
    pub line: Option<u64>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(c) = &self.column {
            write!(f, ": column `{c}`")?;
        }
        match (self.row, self.line) {
            (Some(r), Some(l)) => write!(f, ", data row {r} (line {l})"),
            (Some(r), None) => write!(f, ", sample {r}"),
            (None, Some(l)) => write!(f, ", line {l}"),
            (None, None) => Ok(()),
        }
    }
}

/// Everything that can go wrong in `ident-ls`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IdentError {
    /// A unit string that is not known.
    #[error("unknown unit `{unit}` (known: {known})")]
    UnknownUnit {
        /// The unit as written.
        unit: String,
        /// The accepted unit strings.
        known: String,
    },
    /// A unit whose dimension does not fit the signal (e.g. `deg` for airspeed).
    #[error("unit `{unit}` is a {unit_quantity} but signal `{signal}` is a {signal_quantity}")]
    UnitMismatch {
        /// Canonical signal name.
        signal: String,
        /// The unit as written.
        unit: String,
        /// What the unit measures.
        unit_quantity: String,
        /// What the signal needs.
        signal_quantity: String,
    },
    /// A name (signal, output, regressor) that is not known.
    #[error("unknown {what} `{name}` (expected one of: {expected})")]
    UnknownName {
        /// What kind of name (signal, output, regressor).
        what: &'static str,
        /// The name as written.
        name: String,
        /// The accepted names.
        expected: String,
    },
    /// Bad data: a missing column, a non-number, NaN, bad time, too few samples, ...
    #[error("{location}: {message}")]
    Data {
        /// Where.
        location: Location,
        /// What.
        message: String,
    },
    /// A signal an equation needs is not in a manoeuvre.
    #[error("equation `{equation}`: {needed_for} needs signal `{signal}`, which manoeuvre `{manoeuvre}` does not have")]
    MissingSignal {
        /// Equation name.
        equation: String,
        /// Manoeuvre name.
        manoeuvre: String,
        /// Canonical signal name.
        signal: String,
        /// The output or regressor that needs it.
        needed_for: String,
    },
    /// The estimation specification is inconsistent (missing aircraft data, duplicates, ...).
    #[error("{0}")]
    Spec(String),
    /// Fewer samples than the regression needs.
    #[error("equation `{equation}`: {samples} samples are too few for the {} regressors ({}); at least {} are needed", regressors.len(), regressors.join(", "), regressors.len() + 1)]
    TooFewSamples {
        /// Equation name.
        equation: String,
        /// Rows available.
        samples: usize,
        /// Regressor (parameter) names.
        regressors: Vec<String>,
    },
    /// Exactly (or numerically) collinear regressors: no unique answer.
    #[error("equation `{equation}`: regressors {} are collinear (condition number of the column-scaled regressor matrix {condition_number:.3e}); remove one of them or add excitation", regressors.join(", "))]
    Collinear {
        /// Equation name.
        equation: String,
        /// The regressors involved in the (near) linear dependence.
        regressors: Vec<String>,
        /// Condition number of the column-scaled regressor matrix (may be infinite).
        condition_number: f64,
    },
    /// A numerical failure that is not the user's fault.
    #[error("numerical failure: {0}")]
    Numerical(String),
}

impl IdentError {
    /// True when the error is about the user's input (files, units, specification, data
    /// content), as opposed to an internal numerical failure.
    pub fn is_input(&self) -> bool {
        !matches!(self, IdentError::Numerical(_))
    }

    pub(crate) fn data(
        source: &str,
        column: Option<&str>,
        row: Option<usize>,
        line: Option<u64>,
        message: impl Into<String>,
    ) -> Self {
        IdentError::Data {
            location: Location {
                source: source.to_string(),
                column: column.map(crate::data::quoted),
                row,
                line,
            },
            message: message.into(),
        }
    }
}
