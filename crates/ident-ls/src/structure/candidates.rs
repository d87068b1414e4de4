//! Generated candidate regressors: `poly(x, n)` and `spline(x, [knots])`.

use crate::error::IdentError;
use crate::expr::{BinOp, Expr, Func, Node, MAX_INTEGER_EXPONENT};

/// Expands generated candidates into expressions (their [`Expr::label`]s are the canonical
/// texts):
///
/// * `poly(x, n)`: `x`, `x^2`, ..., `x^n` (`1 <= n <=` [`MAX_INTEGER_EXPONENT`], so every
///   power is an exact product chain); `x` any expression.
/// * `spline(x, [k1, k2, ...])`: the truncated linear splines `max(x - k1, 0)`,
///   `max(x - k2, 0)`, ... (a negative knot gives `max(x + |k|, 0)`).
/// * any other text: itself, parsed by [`Expr::parse`].
///
/// # Errors
/// [`IdentError::Spec`] naming the text: a parse error, a wrong number of arguments, a degree
/// that is not an integer in range, an empty or non-numeric knot list.
///
/// ```
/// use ident_ls::structure::expand_candidates;
///
/// let texts = ["poly(alpha, 3)", "spline(alpha, [0.1, 0.15])", "alpha*de"].map(String::from);
/// let labels: Vec<String> = expand_candidates(&texts)?.iter().map(|e| e.label()).collect();
/// assert_eq!(
///     labels,
///     ["alpha", "alpha^2", "alpha^3", "max(alpha - 0.1, 0)", "max(alpha - 0.15, 0)", "alpha*de"]
/// );
/// # Ok::<(), ident_ls::IdentError>(())
/// ```
pub fn expand_candidates(texts: &[String]) -> Result<Vec<Expr>, IdentError> {
    let mut out = Vec::new();
    for text in texts {
        out.extend(
            expand_one(text).map_err(|m| IdentError::Spec(format!("candidate `{text}`: {m}")))?,
        );
    }
    Ok(out)
}

fn expand_one(text: &str) -> Result<Vec<Expr>, String> {
    let s = text.trim();
    if let Some(inner) = call_arguments(s, "poly") {
        let args = split_top_level(inner);
        if args.len() != 2 {
            return Err(format!(
                "poly takes 2 arguments (expression, degree), got {}",
                args.len()
            ));
        }
        let x = parse(args[0])?;
        let degree: i32 = args[1]
            .trim()
            .parse()
            .ok()
            .filter(|d| (1..=MAX_INTEGER_EXPONENT).contains(d))
            .ok_or_else(|| {
                format!(
                    "the degree `{}` of poly is not an integer from 1 to {MAX_INTEGER_EXPONENT}",
                    args[1].trim()
                )
            })?;
        Ok((1..=degree)
            .map(|k| {
                if k == 1 {
                    x.clone()
                } else {
                    Expr::from(Node::binary(
                        BinOp::Pow,
                        x.node().clone(),
                        Node::Num(f64::from(k)),
                    ))
                }
            })
            .collect())
    } else if let Some(inner) = call_arguments(s, "spline") {
        let args = split_top_level(inner);
        if args.len() != 2 {
            return Err(format!(
                "spline takes 2 arguments (expression, [knots]), got {}",
                args.len()
            ));
        }
        let x = parse(args[0])?;
        let list = args[1]
            .trim()
            .strip_prefix('[')
            .and_then(|l| l.strip_suffix(']'))
            .ok_or_else(|| {
                format!(
                    "the knots of spline must be a list `[k1, k2, ...]`, got `{}`",
                    args[1].trim()
                )
            })?;
        if list.trim().is_empty() {
            return Err("spline has no knots".into());
        }
        list.split(',')
            .map(|k| {
                let v: f64 = k
                    .trim()
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| format!("the knot `{}` is not a number", k.trim()))?;
                let shifted = if v < 0.0 {
                    Node::binary(BinOp::Add, x.node().clone(), Node::Num(-v))
                } else {
                    Node::binary(BinOp::Sub, x.node().clone(), Node::Num(v))
                };
                Ok(Expr::from(Node::Call {
                    func: Func::Max,
                    args: vec![shifted, Node::Num(0.0)],
                }))
            })
            .collect()
    } else {
        Ok(vec![parse(s)?])
    }
}

fn parse(text: &str) -> Result<Expr, String> {
    Expr::parse(text.trim()).map_err(|e| e.to_string())
}

/// The text between the parentheses of `name(...)` when `s` is exactly one such call.
fn call_arguments<'a>(s: &'a str, name: &str) -> Option<&'a str> {
    let rest = s.strip_prefix(name)?.trim_start();
    let inner = rest.strip_prefix('(')?.strip_suffix(')')?;
    // The opening parenthesis must close at the very end.
    let mut depth = 0i32;
    for ch in inner.chars() {
        match ch {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth < 0 {
                    return None;
                }
            }
            _ => {}
        }
    }
    (depth == 0).then_some(inner)
}

/// Splits at the commas outside parentheses and brackets.
fn split_top_level(s: &str) -> Vec<&str> {
    let mut parts = Vec::new();
    let mut depth = 0i32;
    let mut start = 0;
    for (i, ch) in s.char_indices() {
        match ch {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
}
