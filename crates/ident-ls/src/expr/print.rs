//! The canonical printing of a [`Node`]: minimal parentheses, shortest round-trip numbers.

use super::{BinOp, NameSite, Node};

/// Binding levels for printing, loosest first: a child is parenthesised when its level is too
/// low for its place (see [`print_node`]).
const SUM: u8 = 1;
const PRODUCT: u8 = 2;
const NEGATION: u8 = 3;
const POWER: u8 = 4;
const ATOM: u8 = 5;

fn level(node: &Node) -> u8 {
    match node {
        Node::Num(_) | Node::Name(_) | Node::Call { .. } => ATOM,
        Node::Neg(_) => NEGATION,
        Node::Binary { op, .. } => match op {
            BinOp::Add | BinOp::Sub => SUM,
            BinOp::Mul | BinOp::Div => PRODUCT,
            BinOp::Pow => POWER,
        },
    }
}

/// The canonical text and the distinct names in order of first appearance with their position.
pub(super) fn print_with_sites(node: &Node) -> (String, Vec<NameSite>) {
    let mut out = String::new();
    let mut sites = Vec::new();
    print_node(node, &mut out, &mut sites);
    for site in &mut sites {
        site.column = out[..site.offset].chars().count() + 1;
    }
    (out, sites)
}

/// Writes a number so that it reads back to the same bits: `{}` (shortest round-trip, no
/// exponent) for `0` and `1e-5 <= v < 1e16`, `{:e}` (shortest round-trip, with exponent)
/// otherwise. Values the parser never produces are written as parenthesised expressions of the
/// same value: `(-1)`, `(0/0)`, `(1/0)`, `(-1/0)`.
pub(super) fn write_number(v: f64, out: &mut String) {
    use std::fmt::Write;
    if v.is_nan() {
        out.push_str("(0/0)");
    } else if v.is_infinite() {
        out.push_str(if v > 0.0 { "(1/0)" } else { "(-1/0)" });
    } else if v.is_sign_negative() {
        if v == 0.0 {
            out.push_str("(-0)");
        } else {
            out.push_str("(-");
            write_number(-v, out);
            out.push(')');
        }
    } else if v == 0.0 || (1e-5..1e16).contains(&v) {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

fn child(node: &Node, parens: bool, out: &mut String, sites: &mut Vec<NameSite>) {
    if parens {
        out.push('(');
    }
    print_node(node, out, sites);
    if parens {
        out.push(')');
    }
}

/// Parenthesisation, consistent with the parser's binding powers:
/// * `a + b`, `a - b`: `b` in parentheses when it is a sum itself (left associativity);
/// * `a * b`, `a / b`: `a` when it is a sum, `b` when it is a sum or a product;
/// * `-a`: `a` when it is a sum or a product (`-(a*b)`; `-a^2` is `-(a^2)`);
/// * `a ^ b`: `a` when it is anything but an atom (`(-a)^b`, `(a^b)^c`), `b` when it is a sum or
///   a product (a negation or a power on the right needs none: `a^-b`, `a^b^c`).
fn print_node(node: &Node, out: &mut String, sites: &mut Vec<NameSite>) {
    match node {
        Node::Num(v) => write_number(*v, out),
        Node::Name(name) => {
            if !sites.iter().any(|s| s.name == *name) {
                sites.push(NameSite {
                    name: name.clone(),
                    offset: out.len(),
                    column: 0,
                });
            }
            out.push_str(name);
        }
        Node::Neg(x) => {
            out.push('-');
            child(x, level(x) < NEGATION, out, sites);
        }
        Node::Binary { op, lhs, rhs } => {
            let (lhs_parens, rhs_parens, spaced) = match op {
                BinOp::Add | BinOp::Sub => (level(lhs) < SUM, level(rhs) <= SUM, true),
                BinOp::Mul | BinOp::Div => (level(lhs) < PRODUCT, level(rhs) <= PRODUCT, false),
                BinOp::Pow => (level(lhs) <= POWER, level(rhs) < NEGATION, false),
            };
            child(lhs, lhs_parens, out, sites);
            if spaced {
                out.push(' ');
            }
            out.push(op.symbol());
            if spaced {
                out.push(' ');
            }
            child(rhs, rhs_parens, out, sites);
        }
        Node::Call { func, args } => {
            out.push_str(func.name());
            out.push('(');
            for (i, a) in args.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                print_node(a, out, sites);
            }
            out.push(')');
        }
    }
}
