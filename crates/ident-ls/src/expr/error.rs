//! [`ExprError`]: what went wrong in an expression, and where.

use super::Func;
use std::fmt;

/// What went wrong in an expression (the position is in the enclosing [`ExprError`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ExprErrorKind {
    /// The text is empty or only white space.
    Empty,
    /// A token where another kind was expected (`found` and `expected` are ready to print:
    /// `')'`, `end of expression`, `name 'x'`; `an operand`, `an operator or the end`).
    UnexpectedToken {
        /// The token found, as printed in the message.
        found: String,
        /// What the grammar allows at this point.
        expected: &'static str,
    },
    /// A character that starts no token (`#`, `;`, `!`, a lone `.`).
    UnexpectedCharacter {
        /// The character.
        ch: char,
    },
    /// A number literal that overflows `f64` (`1e999`).
    NumberOutOfRange {
        /// The literal as written.
        text: String,
    },
    /// A call of a function that is not in [`Func::ALL`].
    UnknownFunction {
        /// The name as written.
        name: String,
    },
    /// A known function called with the wrong number of arguments.
    Arity {
        /// The function.
        func: Func,
        /// The number of arguments given.
        got: usize,
    },
    /// Nesting deeper than [`MAX_DEPTH`](super::MAX_DEPTH) (parentheses, operators or calls).
    TooDeep,
    /// A name the resolver passed to [`Expr::compile`](super::Expr::compile) does not know.
    UnknownName {
        /// The name.
        name: String,
    },
}

/// An error in an expression: its [kind](ExprError::kind) and where it is, as a byte offset and a
/// 1-based character column in the text.
///
/// Displayed as one line, e.g. `unexpected ')' at column 7 (expected an operand)`,
/// `unknown function 'sine' at column 1 (known: sin, cos, ...)`,
/// `'atan2' takes 2 arguments, got 1 (column 1)`, `unknown name 'thrst' at column 5`,
/// `empty expression`.
///
/// For a parse error the position is in the parsed text; for [`ExprError::kind`]
/// [`ExprErrorKind::UnknownName`] from [`Expr::compile`](super::Expr::compile) it is the first
/// appearance of the name in the parsed text (or in the canonical printing of an expression
/// built from a [`Node`](super::Node)).
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    kind: ExprErrorKind,
    offset: usize,
    column: usize,
}

impl ExprError {
    /// An error of `kind` at byte `offset` of `text`.
    pub(crate) fn at(kind: ExprErrorKind, text: &str, offset: usize) -> ExprError {
        let offset = offset.min(text.len());
        let column = text.get(..offset).map_or(offset, |s| s.chars().count()) + 1;
        ExprError {
            kind,
            offset,
            column,
        }
    }
    /// An error of `kind` at a known byte offset and column.
    pub(crate) fn with_position(kind: ExprErrorKind, offset: usize, column: usize) -> ExprError {
        ExprError {
            kind,
            offset,
            column,
        }
    }
    /// What went wrong.
    pub fn kind(&self) -> &ExprErrorKind {
        &self.kind
    }
    /// Byte offset in the text (the text's length for a problem at its end).
    pub fn offset(&self) -> usize {
        self.offset
    }
    /// 1-based character column in the text.
    pub fn column(&self) -> usize {
        self.column
    }
    /// The name an [`ExprErrorKind::UnknownName`] or [`ExprErrorKind::UnknownFunction`] is
    /// about, so that the caller can say `unknown signal 'thrst' in equation Z regressor 3`.
    pub fn name(&self) -> Option<&str> {
        match &self.kind {
            ExprErrorKind::UnknownName { name } | ExprErrorKind::UnknownFunction { name } => {
                Some(name)
            }
            _ => None,
        }
    }
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.column;
        match &self.kind {
            ExprErrorKind::Empty => write!(f, "empty expression"),
            ExprErrorKind::UnexpectedToken { found, expected } => {
                write!(f, "unexpected {found} at column {c} (expected {expected})")
            }
            ExprErrorKind::UnexpectedCharacter { ch } => {
                write!(f, "unexpected character '{ch}' at column {c}")
            }
            ExprErrorKind::NumberOutOfRange { text } => {
                write!(f, "number '{text}' at column {c} is out of range")
            }
            ExprErrorKind::UnknownFunction { name } => {
                write!(f, "unknown function '{name}' at column {c} (known: ")?;
                for (i, func) in Func::ALL.iter().enumerate() {
                    if i > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{}", func.name())?;
                }
                write!(f, ")")
            }
            ExprErrorKind::Arity { func, got } => {
                let want = func.arity();
                let s = if want == 1 { "" } else { "s" };
                write!(
                    f,
                    "'{}' takes {want} argument{s}, got {got} (column {c})",
                    func.name()
                )
            }
            ExprErrorKind::TooDeep => write!(
                f,
                "expression nested more than {} levels deep at column {c}",
                super::MAX_DEPTH
            ),
            ExprErrorKind::UnknownName { name } => {
                write!(f, "unknown name '{name}' at column {c}")
            }
        }
    }
}

impl std::error::Error for ExprError {}
