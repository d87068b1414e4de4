//! [`Program`]: an expression compiled to stack instructions over columns.

use super::{BinOp, Func, Node, MAX_INTEGER_EXPONENT};
use std::convert::Infallible;
use std::fmt;

/// One stack instruction.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    /// Push a constant.
    Push(f64),
    /// Push the column (or value) of a slot.
    Load(usize),
    Neg,
    Add,
    Sub,
    Mul,
    Div,
    /// The top to a constant integer power, as a product chain (see [`int_pow`]).
    Powi(i32),
    /// `a^b` by [`f64::powf`] (`b` on top).
    Powf,
    /// A one-argument function other than `deriv`.
    Func1(Func),
    /// `atan2`, `min`, `max` (second argument on top).
    Func2(Func),
    /// `deriv` of the top, by the caller's differentiator.
    Deriv,
}

/// An [`Expr`](super::Expr) compiled by [`Expr::compile`](super::Expr::compile): stack
/// instructions over column slots, constants folded.
///
/// Its `Display` lists the instructions, one a line (`load 0`, `push 0.5`, `mul`, `powi 2`,
/// `sin`, `deriv`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    ops: Vec<Op>,
    /// The deepest the stack gets.
    max_stack: usize,
    /// One more than the largest slot loaded (0 when none).
    slots: usize,
    uses_deriv: bool,
}

/// `x^k` for a constant integer `k`: `1` for `k = 0`, the chain `x*x*...*x` of `|k|` factors
/// multiplied left to right, and its reciprocal for `k < 0`.
fn int_pow(x: f64, k: i32) -> f64 {
    if k == 0 {
        return 1.0;
    }
    let mut p = x;
    for _ in 1..k.unsigned_abs() {
        p *= x;
    }
    if k < 0 {
        1.0 / p
    } else {
        p
    }
}

/// The integer `k` of a constant exponent that takes the [`int_pow`] chain.
fn small_integer(b: f64) -> Option<i32> {
    (b.fract() == 0.0 && b.abs() <= f64::from(MAX_INTEGER_EXPONENT)).then_some(b as i32)
}

#[inline]
fn func1(f: Func, x: f64) -> f64 {
    match f {
        Func::Sin => x.sin(),
        Func::Cos => x.cos(),
        Func::Tan => x.tan(),
        Func::Atan => x.atan(),
        Func::Sqrt => x.sqrt(),
        Func::Abs => x.abs(),
        Func::Exp => x.exp(),
        Func::Atan2 | Func::Min | Func::Max | Func::Deriv => f64::NAN,
    }
}

#[inline]
fn func2(f: Func, a: f64, b: f64) -> f64 {
    match f {
        Func::Atan2 => a.atan2(b),
        Func::Min => a.min(b),
        Func::Max => a.max(b),
        _ => f64::NAN,
    }
}

#[inline]
fn binary(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
        BinOp::Pow => match small_integer(b) {
            Some(k) => int_pow(a, k),
            None => a.powf(b),
        },
    }
}

/// A sub-expression during compilation: a folded constant or instructions.
enum Code {
    Const(f64),
    Ops(Vec<Op>),
}

impl Code {
    fn into_ops(self) -> Vec<Op> {
        match self {
            Code::Const(c) => vec![Op::Push(c)],
            Code::Ops(ops) => ops,
        }
    }
}

/// The instructions of `args` followed by `op`, or the folded constant when every argument is
/// one and `fold` is given.
/// How a folded instruction computes its value from its constant arguments.
type Fold<'a> = Option<&'a dyn Fn(&[f64]) -> f64>;

fn emit(args: Vec<Code>, op: Op, fold: Fold<'_>) -> Code {
    if let Some(fold) = fold {
        let consts: Vec<f64> = args
            .iter()
            .filter_map(|c| match c {
                Code::Const(v) => Some(*v),
                Code::Ops(_) => None,
            })
            .collect();
        if consts.len() == args.len() {
            return Code::Const(fold(&consts));
        }
    }
    let mut ops = Vec::new();
    for a in args {
        ops.extend(a.into_ops());
    }
    ops.push(op);
    Code::Ops(ops)
}

fn generate(node: &Node, slots: &[(&str, usize)]) -> Code {
    match node {
        Node::Num(v) => Code::Const(*v),
        Node::Name(name) => {
            let slot = slots
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, s)| *s)
                .expect("every name is resolved before generation");
            Code::Ops(vec![Op::Load(slot)])
        }
        Node::Neg(x) => emit(vec![generate(x, slots)], Op::Neg, Some(&|v| -v[0])),
        Node::Binary { op, lhs, rhs } => {
            let l = generate(lhs, slots);
            let r = generate(rhs, slots);
            if *op == BinOp::Pow {
                if let Code::Const(b) = r {
                    if let Some(k) = small_integer(b) {
                        return emit(vec![l], Op::Powi(k), Some(&|v| int_pow(v[0], k)));
                    }
                }
            }
            let instr = match op {
                BinOp::Add => Op::Add,
                BinOp::Sub => Op::Sub,
                BinOp::Mul => Op::Mul,
                BinOp::Div => Op::Div,
                BinOp::Pow => Op::Powf,
            };
            let op = *op;
            emit(vec![l, r], instr, Some(&|v| binary(op, v[0], v[1])))
        }
        Node::Call { func, args } => {
            let f = *func;
            let args: Vec<Code> = args.iter().map(|a| generate(a, slots)).collect();
            match (f, args.len(), f.arity()) {
                (Func::Deriv, 1, _) => emit(args, Op::Deriv, None),
                (_, 1, 1) => emit(args, Op::Func1(f), Some(&|v| func1(f, v[0]))),
                (_, 2, 2) => emit(args, Op::Func2(f), Some(&|v| func2(f, v[0], v[1]))),
                // A tree built by hand with the wrong number of arguments: NaN.
                _ => Code::Const(f64::NAN),
            }
        }
    }
}

/// Compiles `node`; `slots` maps every name in it to its slot.
pub(super) fn compile(node: &Node, slots: &[(&str, usize)]) -> Program {
    let ops = generate(node, slots).into_ops();
    let (mut depth, mut max_stack, mut n_slots, mut uses_deriv) = (0usize, 0, 0, false);
    for op in &ops {
        match op {
            Op::Push(_) => depth += 1,
            Op::Load(s) => {
                depth += 1;
                n_slots = n_slots.max(s + 1);
            }
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Powf | Op::Func2(_) => depth -= 1,
            Op::Deriv => uses_deriv = true,
            Op::Neg | Op::Powi(_) | Op::Func1(_) => {}
        }
        max_stack = max_stack.max(depth);
    }
    debug_assert_eq!(depth, 1);
    Program {
        ops,
        max_stack,
        slots: n_slots,
        uses_deriv,
    }
}

/// A value on the column stack: a constant, a borrowed column or an owned buffer (reused in
/// place by the next instruction).
enum Val<'c> {
    K(f64),
    C(&'c [f64]),
    B(Vec<f64>),
}

fn map1(v: Val<'_>, f: impl Fn(f64) -> f64) -> Val<'_> {
    match v {
        Val::K(c) => Val::K(f(c)),
        Val::C(s) => Val::B(s.iter().map(|&x| f(x)).collect()),
        Val::B(mut b) => {
            for x in &mut b {
                *x = f(*x);
            }
            Val::B(b)
        }
    }
}

fn map2<'c>(a: Val<'c>, b: Val<'c>, f: impl Fn(f64, f64) -> f64) -> Val<'c> {
    match (a, b) {
        (Val::K(x), Val::K(y)) => Val::K(f(x, y)),
        (Val::B(mut v), b) => {
            match b {
                Val::K(y) => v.iter_mut().for_each(|x| *x = f(*x, y)),
                Val::C(s) => v.iter_mut().zip(s).for_each(|(x, &y)| *x = f(*x, y)),
                Val::B(w) => v.iter_mut().zip(&w).for_each(|(x, &y)| *x = f(*x, y)),
            }
            Val::B(v)
        }
        (a, Val::B(mut w)) => {
            match a {
                Val::K(x) => w.iter_mut().for_each(|y| *y = f(x, *y)),
                Val::C(s) => w.iter_mut().zip(s).for_each(|(y, &x)| *y = f(x, *y)),
                Val::B(_) => unreachable!("matched by the first arm"),
            }
            Val::B(w)
        }
        (Val::K(x), Val::C(s)) => Val::B(s.iter().map(|&y| f(x, y)).collect()),
        (Val::C(s), Val::K(y)) => Val::B(s.iter().map(|&x| f(x, y)).collect()),
        (Val::C(s), Val::C(t)) => Val::B(s.iter().zip(t).map(|(&x, &y)| f(x, y)).collect()),
    }
}

impl Program {
    /// Evaluates over whole columns: `columns[slot]` is the column of the name resolved to
    /// `slot` (its first `n` samples are used), and the result has `n` samples. Each
    /// instruction is one pass over the columns; a name alone returns a copy of its column.
    ///
    /// `deriv` is called once per `deriv(...)` in the expression, on the evaluated argument
    /// (`n` samples), and must return its time derivative (`n` samples).
    ///
    /// # Panics
    /// If a slot the program loads is missing from `columns` or shorter than `n`, or `deriv`
    /// returns other than `n` samples.
    pub fn eval(
        &self,
        columns: &[&[f64]],
        n: usize,
        deriv: &dyn Fn(&[f64]) -> Vec<f64>,
    ) -> Vec<f64> {
        let Ok(v) = self.try_eval(columns, n, |x| Ok::<_, Infallible>(deriv(x)));
        v
    }

    /// [`Program::eval`] with a fallible differentiator (such as
    /// [`Differentiation::differentiate`](crate::Differentiation::differentiate)): its first
    /// error is returned.
    ///
    /// # Errors
    /// The error of `deriv`.
    ///
    /// # Panics
    /// As [`Program::eval`].
    pub fn try_eval<E, D>(&self, columns: &[&[f64]], n: usize, mut deriv: D) -> Result<Vec<f64>, E>
    where
        D: FnMut(&[f64]) -> Result<Vec<f64>, E>,
    {
        let mut stack: Vec<Val<'_>> = Vec::with_capacity(self.max_stack);
        for op in &self.ops {
            let v = match *op {
                Op::Push(c) => Val::K(c),
                Op::Load(slot) => {
                    let col = columns.get(slot).unwrap_or_else(|| {
                        panic!(
                            "expression loads slot {slot}, {} columns given",
                            columns.len()
                        )
                    });
                    assert!(
                        col.len() >= n,
                        "column of slot {slot} has {} samples, {n} wanted",
                        col.len()
                    );
                    Val::C(&col[..n])
                }
                Op::Neg => map1(pop(&mut stack), |x| -x),
                Op::Powi(k) => map1(pop(&mut stack), |x| int_pow(x, k)),
                Op::Func1(f) => map1(pop(&mut stack), |x| func1(f, x)),
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Powf | Op::Func2(_) => {
                    let b = pop(&mut stack);
                    let a = pop(&mut stack);
                    match *op {
                        Op::Add => map2(a, b, |x, y| x + y),
                        Op::Sub => map2(a, b, |x, y| x - y),
                        Op::Mul => map2(a, b, |x, y| x * y),
                        Op::Div => map2(a, b, |x, y| x / y),
                        Op::Powf => map2(a, b, f64::powf),
                        Op::Func2(f) => map2(a, b, |x, y| func2(f, x, y)),
                        _ => unreachable!("binary instructions only"),
                    }
                }
                Op::Deriv => {
                    let d = match pop(&mut stack) {
                        Val::K(c) => deriv(&vec![c; n])?,
                        Val::C(s) => deriv(s)?,
                        Val::B(b) => deriv(&b)?,
                    };
                    assert_eq!(
                        d.len(),
                        n,
                        "the differentiator returned {} samples",
                        d.len()
                    );
                    Val::B(d)
                }
            };
            stack.push(v);
        }
        Ok(match pop(&mut stack) {
            Val::K(c) => vec![c; n],
            Val::C(s) => s.to_vec(),
            Val::B(b) => b,
        })
    }

    /// Evaluates at one point: `values[slot]` is the value of the name resolved to `slot`.
    /// Allocates nothing when the stack needs at most 32 entries (expressions nested fewer
    /// than 32 levels deep). `deriv(...)` evaluates to NaN (there is no time axis; see
    /// [`Program::uses_deriv`]). Gives the same bits as [`Program::eval`] at that sample.
    ///
    /// # Panics
    /// If a slot the program loads is not in `values`.
    pub fn eval_scalar(&self, values: &[f64]) -> f64 {
        const INLINE: usize = 32;
        if self.max_stack <= INLINE {
            self.run_scalar(values, &mut [0.0; INLINE])
        } else {
            self.run_scalar(values, &mut vec![0.0; self.max_stack])
        }
    }

    fn run_scalar(&self, values: &[f64], stack: &mut [f64]) -> f64 {
        let mut sp = 0;
        for op in &self.ops {
            match *op {
                Op::Push(c) => {
                    stack[sp] = c;
                    sp += 1;
                }
                Op::Load(slot) => {
                    stack[sp] = values[slot];
                    sp += 1;
                }
                Op::Neg => stack[sp - 1] = -stack[sp - 1],
                Op::Powi(k) => stack[sp - 1] = int_pow(stack[sp - 1], k),
                Op::Func1(f) => stack[sp - 1] = func1(f, stack[sp - 1]),
                Op::Deriv => stack[sp - 1] = f64::NAN,
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Powf | Op::Func2(_) => {
                    sp -= 1;
                    let (a, b) = (stack[sp - 1], stack[sp]);
                    stack[sp - 1] = match *op {
                        Op::Add => a + b,
                        Op::Sub => a - b,
                        Op::Mul => a * b,
                        Op::Div => a / b,
                        Op::Powf => a.powf(b),
                        Op::Func2(f) => func2(f, a, b),
                        _ => unreachable!("binary instructions only"),
                    };
                }
            }
        }
        stack[0]
    }

    /// Whether the program calls `deriv` (then [`Program::eval_scalar`] gives NaN).
    pub fn uses_deriv(&self) -> bool {
        self.uses_deriv
    }

    /// The value, when the whole expression folded to a constant (`2^-1`, `sin(0.5)`).
    pub fn constant(&self) -> Option<f64> {
        match self.ops[..] {
            [Op::Push(c)] => Some(c),
            _ => None,
        }
    }

    /// The number of values [`Program::eval_scalar`] reads (one more than the largest slot
    /// loaded; 0 for a constant), and the least number of columns [`Program::eval`] needs.
    pub fn slots(&self) -> usize {
        self.slots
    }
}

fn pop<'c>(stack: &mut Vec<Val<'c>>) -> Val<'c> {
    stack
        .pop()
        .expect("compiled programs keep the stack balanced")
}

impl fmt::Display for Program {
    /// One instruction a line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for op in &self.ops {
            match op {
                Op::Push(c) => writeln!(f, "push {c}")?,
                Op::Load(s) => writeln!(f, "load {s}")?,
                Op::Neg => writeln!(f, "neg")?,
                Op::Add => writeln!(f, "add")?,
                Op::Sub => writeln!(f, "sub")?,
                Op::Mul => writeln!(f, "mul")?,
                Op::Div => writeln!(f, "div")?,
                Op::Powi(k) => writeln!(f, "powi {k}")?,
                Op::Powf => writeln!(f, "powf")?,
                Op::Func1(func) | Op::Func2(func) => writeln!(f, "{}", func.name())?,
                Op::Deriv => writeln!(f, "deriv")?,
            }
        }
        Ok(())
    }
}
