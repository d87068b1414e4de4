//! # The expression language of the open model structure
//!
//! Derived signals, regressors, outputs, state equations and observations of a model written in
//! TOML are expressions over named signals: `atan(w / 44.5695)`, `alpha^2`, `alpha*elevator`,
//! `max(alpha - 0.2, 0)`, `deriv(q)`. [`Expr::parse`] reads one into a tree ([`Node`]),
//! [`Expr::compile`] maps its names to column slots and folds its constants into a [`Program`],
//! and [`Program::eval`] evaluates that over whole columns (one pass per instruction, not one
//! tree walk per sample); [`Program::eval_scalar`] evaluates it at one point (ODE right-hand
//! sides).
//!
//! ## Grammar
//!
//! ```text
//! expr    = expr ('+' | '-') expr | expr ('*' | '/') expr | '-' expr | expr '^' expr
//!         | '(' expr ')' | call | number | name
//! call    = function '(' [expr {',' expr}] ')'
//! number  = digits ['.' [digits]] [exponent] | '.' digits [exponent]     (1, 0.5, 1e-3, .5, 2.)
//! exponent= ('e' | 'E') ['+' | '-'] digits
//! name    = [A-Za-z_][A-Za-z0-9_]*
//! function= sin | cos | tan | atan | atan2 | sqrt | abs | exp | min | max | deriv
//! ```
//!
//! White space (any Unicode white space) may separate tokens. A name followed by `(` is a call
//! (so a signal may be called `min` and still be used as `min`); an unknown function is an error
//! naming it and listing the known ones, and the number of arguments is checked (`atan2`, `min`
//! and `max` take 2, the others 1). Number literals are never negative: `-1` is the negation of
//! `1`. There is no unary `+`, no implicit multiplication and no `**`.
//!
//! ## Precedence, loosest first
//!
//! | operators | associativity | example |
//! |-----------|---------------|---------|
//! | `+` `-` (binary) | left | `1 - 2 - 3 = (1 - 2) - 3 = -4` |
//! | `*` `/` | left | `8/4/2 = (8/4)/2 = 1` |
//! | `-` (unary) | prefix | `-a*b = (-a)*b`, `a*-b = a*(-b)` |
//! | `^` | right | `2^3^2 = 2^(3^2) = 512`, `-2^2 = -(2^2) = -4`, `2^-1 = 0.5` |
//! | calls, `( )` | | `sin(x)^2 = (sin(x))^2` |
//!
//! As in Python and Fortran, `^` binds tighter than a unary minus on its left, and its right
//! operand may start with a unary minus (`2^-1^2 = 2^(-(1^2))`). Nesting is limited to
//! [`MAX_DEPTH`] levels so that no input can exhaust the stack.
//!
//! ## Printing
//!
//! [`Expr`]'s `Display` (and [`Expr::label`], the parameter label of a regressor) is canonical:
//! minimal parentheses, no spaces around `*`, `/` and `^`, one around binary `+` and `-`, `", "`
//! between arguments (`alpha^2`, `alpha*elevator`, `max(alpha - 0.2, 0)`), numbers in the
//! shortest form that reads back to the same `f64` bits (`0.1`, `44.5695`, `1e-7`, `1e16`).
//! `Expr::parse(&e.to_string()) == e` for every expression the parser can produce.
//!
//! ## Evaluation rules
//!
//! * `+ - * /`, unary `-`, `sin cos tan atan sqrt abs exp` are the `f64` operations and methods
//!   of the same name, per sample; `atan2(y, x)` is [`f64::atan2`] (`y` first, as in std and C),
//!   `min`/`max` are [`f64::min`]/[`f64::max`] (a NaN argument gives the other argument).
//! * A name evaluates to its column, bit for bit; `a*b` to `a[i] * b[i]`, bit for bit.
//! * **Integer exponents**: when the exponent of `^` is a constant (after folding, so `x^2`,
//!   `x^-1`, `x^(1+1)`) whose value is an integer `k` with `|k| <=` [`MAX_INTEGER_EXPONENT`],
//!   `x^k` is the product chain `x*x*...*x` (`k` factors, multiplied left to right, which is
//!   what a hand-written `a*a*a` computes) and `x^-k` is `1 / (x*x*...*x)`; `x^0` is `1` and
//!   `x^1` is `x`. So `alpha^2` is exactly `alpha[i] * alpha[i]` (also what `powi(2)` gives),
//!   `alpha^3` exactly `alpha[i] * alpha[i] * alpha[i]`. Every other power (`x^0.5`, `x^y`,
//!   `x^20`) is [`f64::powf`].
//! * **Constant folding**: every sub-expression without a name and without `deriv` is evaluated
//!   once at compile time, with the same operations, so folding never changes a result.
//! * **`deriv(x)`** evaluates `x` over the columns and hands the result to the caller's
//!   differentiator ([`Program::eval`]'s `deriv` callback, e.g. the smoothed differentiator of
//!   [`crate::diff`]); `deriv` of a constant is not folded but differentiated like any column.
//!   [`Program::eval_scalar`] has no time axis: there `deriv(...)` evaluates to NaN (check
//!   [`Program::uses_deriv`] when building an ODE right-hand side).
//!
//! ## Example
//!
//! ```
//! use ident_ls::expr::Expr;
//!
//! let e = Expr::parse("qbar * 122.6 / 45000 * (CL*sin(alpha) - CD*cos(alpha)) + 2^-1")?;
//! assert_eq!(e.names(), ["qbar", "CL", "alpha", "CD"]);
//! assert_eq!(e.to_string(), "qbar*122.6/45000*(CL*sin(alpha) - CD*cos(alpha)) + 2^-1");
//!
//! // Slots: the columns' positions in the slice given to `eval`.
//! let order = ["alpha", "qbar", "CL", "CD"];
//! let program = e.compile(|name| order.iter().position(|n| *n == name))?;
//! // `2^-1` was folded into one constant; `alpha` is loaded twice, from slot 0.
//! assert_eq!(
//!     program.to_string(),
//!     "load 1\npush 122.6\nmul\npush 45000\ndiv\nload 2\nload 0\nsin\nmul\nload 3\nload 0\n\
//!      cos\nmul\nsub\nmul\npush 0.5\nadd\n"
//! );
//!
//! let alpha = [0.0, 0.1];
//! let qbar = [1000.0, 2000.0];
//! let cl = [0.5, 0.9];
//! let cd = [0.03, 0.05];
//! let y = program.eval(&[&alpha, &qbar, &cl, &cd], 2, &|_| unreachable!());
//! let want = |i: usize| {
//!     qbar[i] * 122.6 / 45000.0 * (cl[i] * alpha[i].sin() - cd[i] * alpha[i].cos()) + 0.5
//! };
//! assert_eq!(y, [want(0), want(1)]);
//! assert_eq!(program.eval_scalar(&[alpha[1], qbar[1], cl[1], cd[1]]), want(1));
//! # Ok::<(), ident_ls::expr::ExprError>(())
//! ```

mod compile;
mod error;
mod parse;
mod print;

pub use compile::Program;
pub use error::{ExprError, ExprErrorKind};

use std::fmt;
use std::str::FromStr;

/// The deepest nesting the parser accepts (parentheses, operator chains, calls, unary minus):
/// deeper input is an [`ExprErrorKind::TooDeep`] error, so that no text can overflow the stack.
pub const MAX_DEPTH: usize = 256;

/// The largest `|k|` for which `x^k` with a constant integer `k` is the product chain
/// `x*x*...*x` rather than [`f64::powf`] (see the module's evaluation rules).
pub const MAX_INTEGER_EXPONENT: i32 = 8;

/// A binary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^` (right-associative; see the module's integer-exponent rule)
    Pow,
}

impl BinOp {
    /// The operator's symbol.
    pub fn symbol(self) -> char {
        match self {
            BinOp::Add => '+',
            BinOp::Sub => '-',
            BinOp::Mul => '*',
            BinOp::Div => '/',
            BinOp::Pow => '^',
        }
    }
}

/// A function of the language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    /// `sin(x)`, radians.
    Sin,
    /// `cos(x)`, radians.
    Cos,
    /// `tan(x)`, radians.
    Tan,
    /// `atan(x)`, radians.
    Atan,
    /// `atan2(y, x)`: [`f64::atan2`], the angle of the point `(x, y)`, `y` first.
    Atan2,
    /// `sqrt(x)`.
    Sqrt,
    /// `abs(x)`.
    Abs,
    /// `exp(x)`.
    Exp,
    /// `min(a, b)`: [`f64::min`].
    Min,
    /// `max(a, b)`: [`f64::max`].
    Max,
    /// `deriv(x)`: the time derivative of `x`, computed by the caller's differentiator.
    Deriv,
}

impl Func {
    /// Every function, in the order error messages list them.
    pub const ALL: [Func; 11] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Atan,
        Func::Atan2,
        Func::Sqrt,
        Func::Abs,
        Func::Exp,
        Func::Min,
        Func::Max,
        Func::Deriv,
    ];
    /// The name as written in expressions.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Atan => "atan",
            Func::Atan2 => "atan2",
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Exp => "exp",
            Func::Min => "min",
            Func::Max => "max",
            Func::Deriv => "deriv",
        }
    }
    /// The function of that name, if any (case-sensitive).
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }
    /// The number of arguments: 2 for `atan2`, `min`, `max`, 1 for the others.
    pub fn arity(self) -> usize {
        match self {
            Func::Atan2 | Func::Min | Func::Max => 2,
            _ => 1,
        }
    }
}

impl fmt::Display for Func {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A node of the expression tree.
///
/// The parser produces number literals that are finite and non-negative (`-1` is
/// `Neg(Num(1))`) and calls with the right number of arguments; only such trees print and read
/// back to themselves. A tree built by hand with a negative number prints it as `(-1)` (which
/// reads back as a negation, of the same value), NaN as `(0/0)` and infinities as `(1/0)`,
/// `(-1/0)`; names that are not identifiers and the wrong number of arguments print but do not
/// parse (and a call with the wrong number of arguments evaluates to NaN).
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// A number literal.
    Num(f64),
    /// A signal name.
    Name(String),
    /// Unary minus.
    Neg(Box<Node>),
    /// A binary operation.
    Binary {
        /// The operator.
        op: BinOp,
        /// Left operand.
        lhs: Box<Node>,
        /// Right operand.
        rhs: Box<Node>,
    },
    /// A function call.
    Call {
        /// The function.
        func: Func,
        /// The arguments, [`Func::arity`] of them.
        args: Vec<Node>,
    },
}

impl Node {
    /// `lhs op rhs`.
    pub fn binary(op: BinOp, lhs: Node, rhs: Node) -> Node {
        Node::Binary {
            op,
            lhs: Box::new(lhs),
            rhs: Box::new(rhs),
        }
    }
    /// `-x`.
    pub fn negation(x: Node) -> Node {
        Node::Neg(Box::new(x))
    }
    /// A signal name.
    pub fn name(name: impl Into<String>) -> Node {
        Node::Name(name.into())
    }
    /// Calls `f` on every node, parents before children, arguments left to right (the order of
    /// the printed text).
    fn visit<'a>(&'a self, f: &mut impl FnMut(&'a Node)) {
        f(self);
        match self {
            Node::Num(_) | Node::Name(_) => {}
            Node::Neg(x) => x.visit(f),
            Node::Binary { lhs, rhs, .. } => {
                lhs.visit(f);
                rhs.visit(f);
            }
            Node::Call { args, .. } => args.iter().for_each(|a| a.visit(f)),
        }
    }
}

/// Where a name first appears in the text.
#[derive(Debug, Clone)]
struct NameSite {
    name: String,
    offset: usize,
    column: usize,
}

/// A parsed expression: the tree ([`Expr::node`]) and where each name first appears in the text
/// (for the column of an unknown-name error from [`Expr::compile`]).
///
/// Equality compares the trees only: `Expr::parse("a*b") == Expr::parse("a * b")`.
#[derive(Debug, Clone)]
pub struct Expr {
    node: Node,
    /// Distinct names in order of first appearance, with their position.
    sites: Vec<NameSite>,
}

impl PartialEq for Expr {
    fn eq(&self, other: &Expr) -> bool {
        self.node == other.node
    }
}

impl Expr {
    /// Parses an expression (see the module's grammar). Never panics.
    ///
    /// # Errors
    /// [`ExprError`] with the position and a one-line message: an empty text, an unexpected
    /// token or character, an unknown function, the wrong number of arguments, a literal out of
    /// `f64`'s range, nesting deeper than [`MAX_DEPTH`].
    pub fn parse(text: &str) -> Result<Expr, ExprError> {
        let (node, sites) = parse::parse(text)?;
        Ok(Expr { node, sites })
    }
    /// The tree.
    pub fn node(&self) -> &Node {
        &self.node
    }
    /// The tree, by value.
    pub fn into_node(self) -> Node {
        self.node
    }
    /// Every name the expression references (not the function names), each once, in order of
    /// first appearance: `deriv(q) * q + alpha` gives `["q", "alpha"]`.
    pub fn names(&self) -> Vec<&str> {
        self.sites.iter().map(|s| s.name.as_str()).collect()
    }
    /// Whether the expression calls `deriv` anywhere.
    pub fn uses_deriv(&self) -> bool {
        let mut found = false;
        self.node.visit(&mut |n| {
            if matches!(
                n,
                Node::Call {
                    func: Func::Deriv,
                    ..
                }
            ) {
                found = true;
            }
        });
        found
    }
    /// The canonical text (the `Display` output), used as the label of a parameter whose
    /// regressor is this expression and has no explicit name: `alpha*elevator`, `alpha^2`.
    pub fn label(&self) -> String {
        self.to_string()
    }
    /// Compiles to a column [`Program`]: `resolve` maps each name to its slot (its index in the
    /// columns given to [`Program::eval`], or in the values given to
    /// [`Program::eval_scalar`]); sub-expressions without names and `deriv` are folded.
    /// `resolve` is called once per distinct name, in order of first appearance.
    ///
    /// # Errors
    /// [`ExprErrorKind::UnknownName`] for the first name `resolve` returns `None` for, with its
    /// position ([`ExprError::name`] gives it back).
    pub fn compile(&self, resolve: impl Fn(&str) -> Option<usize>) -> Result<Program, ExprError> {
        let mut slots = Vec::with_capacity(self.sites.len());
        for site in &self.sites {
            match resolve(&site.name) {
                Some(slot) => slots.push((site.name.as_str(), slot)),
                None => {
                    return Err(ExprError::with_position(
                        ExprErrorKind::UnknownName {
                            name: site.name.clone(),
                        },
                        site.offset,
                        site.column,
                    ))
                }
            }
        }
        Ok(compile::compile(&self.node, &slots))
    }
}

impl From<Node> for Expr {
    /// Wraps a tree; the name positions are those in its canonical printing.
    fn from(node: Node) -> Expr {
        let (_, sites) = print::print_with_sites(&node);
        Expr { node, sites }
    }
}

impl FromStr for Expr {
    type Err = ExprError;
    fn from_str(s: &str) -> Result<Expr, ExprError> {
        Expr::parse(s)
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for Expr {
    /// As its canonical text.
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Expr {
    /// From a string, parsed by [`Expr::parse`] (a parse error becomes the deserializer's
    /// custom error, with its message), so that a model file can hold `regressor = "alpha^2"`.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Expr, D::Error> {
        let text = <std::borrow::Cow<'de, str>>::deserialize(deserializer)?;
        Expr::parse(&text).map_err(serde::de::Error::custom)
    }
}

impl fmt::Display for Expr {
    /// The canonical text (see the module's Printing section).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.node, f)
    }
}

impl fmt::Display for Node {
    /// The canonical text (see the module's Printing section).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&print::print_with_sites(self).0)
    }
}
