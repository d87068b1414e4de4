//! The expression language of the open model structure (`ident_ls::expr`): grammar,
//! precedence, errors, canonical printing and column evaluation.

use ident_ls::expr::{BinOp, Expr, ExprErrorKind, Func, Node, Program, MAX_DEPTH};
use proptest::prelude::*;
use std::cell::{Cell, RefCell};

// ---------------------------------------------------------------------------------------------
// Helpers

fn parse(text: &str) -> Expr {
    Expr::parse(text).unwrap_or_else(|e| panic!("{text:?} does not parse: {e}"))
}

/// The value of an expression without names.
fn value(text: &str) -> f64 {
    let program = parse(text).compile(|_| None).unwrap();
    program.eval_scalar(&[])
}

/// The error message of a text that does not parse.
fn parse_error(text: &str) -> String {
    match Expr::parse(text) {
        Ok(e) => panic!("{text:?} parsed as {e}"),
        Err(e) => e.to_string(),
    }
}

fn num(v: f64) -> Node {
    Node::Num(v)
}

fn name(n: &str) -> Node {
    Node::name(n)
}

fn bin(op: BinOp, l: Node, r: Node) -> Node {
    Node::binary(op, l, r)
}

fn no_deriv(_: &[f64]) -> Vec<f64> {
    panic!("no deriv in this expression")
}

/// Compiles with the names `a`, `b`, `c`, ... in slots 0, 1, 2, ...
fn compile_abc(e: &Expr) -> Program {
    e.compile(|n| SLOTS.iter().position(|s| *s == n)).unwrap()
}

const SLOTS: [&str; 4] = ["a", "b", "c", "d"];

fn same_bits(x: f64, y: f64) -> bool {
    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())
}

fn column(n: usize, f: impl Fn(f64) -> f64) -> Vec<f64> {
    (0..n).map(|i| f(i as f64)).collect()
}

// ---------------------------------------------------------------------------------------------
// Grammar, precedence and associativity

#[test]
fn power_is_right_associative() {
    assert_eq!(value("2^3^2"), 512.0);
    assert_eq!(
        *parse("a^b^c").node(),
        bin(BinOp::Pow, name("a"), bin(BinOp::Pow, name("b"), name("c")))
    );
}

#[test]
fn power_binds_tighter_than_a_unary_minus_on_its_left() {
    assert_eq!(value("-2^2"), -4.0);
    assert_eq!(
        *parse("-x^2").node(),
        Node::negation(bin(BinOp::Pow, name("x"), num(2.0)))
    );
}

#[test]
fn power_accepts_a_negative_exponent() {
    assert_eq!(value("2^-1"), 0.5);
    assert_eq!(value("2^-1*3"), 1.5);
    assert_eq!(value("2^-1^2"), 0.5);
}

#[test]
fn subtraction_is_left_associative() {
    assert_eq!(value("1-2-3"), -4.0);
    assert_eq!(value("1 - (2 - 3)"), 2.0);
}

#[test]
fn division_is_left_associative() {
    assert_eq!(value("8/4/2"), 1.0);
    assert_eq!(value("8/(4/2)"), 4.0);
}

#[test]
fn products_bind_tighter_than_sums() {
    assert_eq!(value("1 + 2*3"), 7.0);
    assert_eq!(value("(1 + 2)*3"), 9.0);
    assert_eq!(value("2*3^2"), 18.0);
}

#[test]
fn unary_minus_binds_tighter_than_products_and_may_follow_an_operator() {
    assert_eq!(
        *parse("-a*b").node(),
        bin(BinOp::Mul, Node::negation(name("a")), name("b"))
    );
    assert_eq!(
        *parse("a*-b").node(),
        bin(BinOp::Mul, name("a"), Node::negation(name("b")))
    );
    assert_eq!(value("1 - -2"), 3.0);
    assert_eq!(value("--3"), 3.0);
}

#[test]
fn numbers_accept_the_usual_forms() {
    for (text, v) in [
        ("1", 1.0),
        ("0.5", 0.5),
        ("1e-3", 1e-3),
        ("1E+3", 1e3),
        (".5", 0.5),
        ("2.", 2.0),
        ("44.5695", 44.5695),
        ("1.5e2", 150.0),
    ] {
        assert_eq!(*parse(text).node(), num(v), "{text}");
    }
    // A literal is never negative: `-1` is a negation.
    assert_eq!(*parse("-1").node(), Node::negation(num(1.0)));
}

#[test]
fn a_name_followed_by_a_parenthesis_is_a_call_otherwise_a_name() {
    assert_eq!(
        *parse("min(a, b) + min").node(),
        bin(
            BinOp::Add,
            Node::Call {
                func: Func::Min,
                args: vec![name("a"), name("b")]
            },
            name("min")
        )
    );
}

#[test]
fn white_space_is_ignored_between_tokens() {
    assert_eq!(parse(" \talpha\n*  elevator "), parse("alpha*elevator"));
}

#[test]
fn the_model_examples_of_the_issue_parse() {
    for text in [
        "atan(w / 44.5695)",
        "alpha^2",
        "alpha*elevator",
        "max(alpha - 0.2, 0)",
        "deriv(q)",
        "Z + 44.5695 * q",
        "qbar * 122.6 / 45000 * (CL * sin(alpha) - CD * cos(alpha)) + thrust * cos(0.0524) / 45000",
        "atan2(w, u) + sqrt(abs(u)) * exp(-tan(1e-3)) - min(q, 0)",
    ] {
        let e = parse(text);
        assert_eq!(Expr::parse(&e.to_string()).unwrap(), e, "{text}");
    }
}

// ---------------------------------------------------------------------------------------------
// Errors

#[test]
fn empty_expression_is_an_error() {
    for text in ["", "   ", "\t\n"] {
        let e = Expr::parse(text).unwrap_err();
        assert_eq!(*e.kind(), ExprErrorKind::Empty);
        assert_eq!(e.to_string(), "empty expression");
    }
}

#[test]
fn unexpected_token_is_reported_with_its_column() {
    let e = Expr::parse("(a + b))").unwrap_err();
    assert_eq!(e.column(), 8);
    assert_eq!(e.offset(), 7);
    assert_eq!(
        e.to_string(),
        "unexpected ')' at column 8 (expected an operator or the end)"
    );
    assert_eq!(
        parse_error("sin(x) +"),
        "unexpected end of expression at column 9 (expected an operand)"
    );
    assert_eq!(
        parse_error("a b"),
        "unexpected name 'b' at column 3 (expected an operator or the end)"
    );
    assert_eq!(
        parse_error("(a"),
        "unexpected end of expression at column 3 (expected an operator or ')')"
    );
    assert_eq!(
        parse_error("max(a b)"),
        "unexpected name 'b' at column 7 (expected an operator, ',' or ')')"
    );
    assert_eq!(
        parse_error("2 * * 3"),
        "unexpected '*' at column 5 (expected an operand)"
    );
    assert_eq!(
        parse_error("+x"),
        "unexpected '+' at column 1 (expected an operand)"
    );
    assert_eq!(
        parse_error("2x"),
        "unexpected name 'x' at column 2 (expected an operator or the end)"
    );
}

#[test]
fn columns_count_characters_not_bytes() {
    let e = Expr::parse("sin(x) + é").unwrap_err();
    assert_eq!(*e.kind(), ExprErrorKind::UnexpectedCharacter { ch: 'é' });
    assert_eq!((e.offset(), e.column()), (9, 10));
    assert_eq!(e.to_string(), "unexpected character 'é' at column 10");
    let e = Expr::parse("\u{3b1}\u{3b2} ) ").unwrap_err();
    assert_eq!(e.column(), 1);
    assert_eq!(parse_error("a # b"), "unexpected character '#' at column 3");
    assert_eq!(
        parse_error("a ** b"),
        "unexpected '*' at column 4 (expected an operand)"
    );
}

#[test]
fn unknown_function_is_named_in_the_error() {
    let e = Expr::parse("2 * sine(alpha)").unwrap_err();
    assert_eq!(
        *e.kind(),
        ExprErrorKind::UnknownFunction {
            name: "sine".into()
        }
    );
    assert_eq!(e.name(), Some("sine"));
    assert_eq!(e.column(), 5);
    assert_eq!(
        e.to_string(),
        "unknown function 'sine' at column 5 (known: sin, cos, tan, atan, atan2, sqrt, abs, exp, \
         min, max, deriv)"
    );
    // Exactly the listed functions: no `ln`, `log`, `pow`, and names are case-sensitive.
    for f in ["ln", "log", "pow", "Sin"] {
        assert!(parse_error(&format!("{f}(x)")).starts_with(&format!("unknown function '{f}'")));
    }
}

#[test]
fn function_arity_is_checked() {
    let e = Expr::parse("1 + atan2(y)").unwrap_err();
    assert_eq!(
        *e.kind(),
        ExprErrorKind::Arity {
            func: Func::Atan2,
            got: 1
        }
    );
    assert_eq!(e.to_string(), "'atan2' takes 2 arguments, got 1 (column 5)");
    assert_eq!(
        parse_error("sin(a, b)"),
        "'sin' takes 1 argument, got 2 (column 1)"
    );
    assert_eq!(
        parse_error("deriv()"),
        "'deriv' takes 1 argument, got 0 (column 1)"
    );
    assert_eq!(
        parse_error("max(1, 2, 3)"),
        "'max' takes 2 arguments, got 3 (column 1)"
    );
    for f in Func::ALL {
        let args = vec!["x"; f.arity()].join(", ");
        parse(&format!("{f}({args})"));
    }
}

#[test]
fn unknown_name_is_named_in_the_compile_error_with_its_column() {
    let e = parse("alpha + thrst*2 + thrst");
    let err = e.compile(|n| (n == "alpha").then_some(0)).unwrap_err();
    assert_eq!(
        *err.kind(),
        ExprErrorKind::UnknownName {
            name: "thrst".into()
        }
    );
    assert_eq!(err.name(), Some("thrst"));
    assert_eq!(err.column(), 9);
    assert_eq!(err.to_string(), "unknown name 'thrst' at column 9");
    // An expression built from a tree: the column in its canonical printing.
    let built = Expr::from(bin(BinOp::Mul, name("alpha"), name("thrst")));
    assert_eq!(
        built
            .compile(|n| (n == "alpha").then_some(0))
            .unwrap_err()
            .column(),
        7
    );
}

#[test]
fn number_out_of_range_is_an_error() {
    assert_eq!(
        parse_error("x * 1e999"),
        "number '1e999' at column 5 is out of range"
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let big = 100_000;
    for text in [
        format!("{}x{}", "(".repeat(big), ")".repeat(big)),
        format!("{}x", "-".repeat(big)),
        format!("{}x", "x+".repeat(big)),
        format!("{}2", "2^".repeat(big)),
        format!("{}x{}", "sin(".repeat(big), ")".repeat(big)),
        "(".repeat(big),
    ] {
        let e = Expr::parse(&text).unwrap_err();
        assert_eq!(*e.kind(), ExprErrorKind::TooDeep, "{}", &text[..20]);
    }
    // Reasonable nesting is fine.
    let n = MAX_DEPTH / 2;
    parse(&format!("{}x{}", "(".repeat(n), ")".repeat(n)));
    parse(&format!("{}x", "x+".repeat(n)));
}

// ---------------------------------------------------------------------------------------------
// Names, labels, printing

#[test]
fn names_are_listed_once_in_order_of_first_appearance() {
    let e = parse("deriv(q) * q + alpha - sin(q) * min(alpha, de)");
    assert_eq!(e.names(), ["q", "alpha", "de"]);
    assert!(parse("3 * sin(2)").names().is_empty());
}

#[test]
fn uses_deriv_detects_a_deriv_call_anywhere() {
    assert!(parse("1 + 2*sin(deriv(q))").uses_deriv());
    assert!(!parse("deriv + q").uses_deriv());
}

#[test]
fn label_is_the_canonical_text() {
    for (text, label) in [
        ("alpha ^ 2", "alpha^2"),
        ("alpha * elevator", "alpha*elevator"),
        ("max(alpha-0.2,0)", "max(alpha - 0.2, 0)"),
        ("((a+b))*c", "(a + b)*c"),
        ("a - (b + c)", "a - (b + c)"),
        ("(a - b) + c", "a - b + c"),
        ("a/(b*c)", "a/(b*c)"),
        ("(-a)^2", "(-a)^2"),
        ("-(a^2)", "-a^2"),
        ("(a^b)^c", "(a^b)^c"),
        ("a^(b^c)", "a^b^c"),
        ("a^(-b)", "a^-b"),
        ("-(a*b)", "-(a*b)"),
        ("(-a)*b", "-a*b"),
        ("a + (-b)", "a + -b"),
        ("2^(1+1)", "2^(1 + 1)"),
        ("1e-7 + 1e16 + 0.1 + 1.5E3", "1e-7 + 1e16 + 0.1 + 1500"),
    ] {
        assert_eq!(parse(text).label(), label, "{text}");
    }
}

#[test]
fn hand_built_numbers_outside_the_literal_range_print_as_expressions_of_their_value() {
    for v in [-1.5, f64::INFINITY, f64::NEG_INFINITY, -0.0] {
        let e = Expr::from(num(v));
        assert!(same_bits(value(&e.to_string()), v), "{v}: {e}");
    }
    assert!(value(&Expr::from(num(f64::NAN)).to_string()).is_nan());
}

// ---------------------------------------------------------------------------------------------
// Evaluation

#[test]
fn a_single_name_evaluates_to_its_column_bit_for_bit() {
    let x = [0.1, -3.5e-310, f64::NAN, -0.0, 1e300, f64::INFINITY];
    let program = parse("b").compile(|n| (n == "b").then_some(1)).unwrap();
    let y = program.eval(&[&[9.0; 6], &x], x.len(), &no_deriv);
    assert!(x.iter().zip(&y).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn a_product_of_two_names_is_the_product_of_the_columns_bit_for_bit() {
    let a = column(500, |t| (0.37 * t).sin() * 0.1);
    let b = column(500, |t| (0.11 * t).cos() * 0.02 - 0.01);
    let program = compile_abc(&parse("a*b"));
    let y = program.eval(&[&a, &b], a.len(), &no_deriv);
    for i in 0..a.len() {
        assert_eq!(y[i].to_bits(), (a[i] * b[i]).to_bits());
    }
}

#[test]
fn square_is_the_column_times_itself_bit_for_bit() {
    let alpha = column(1000, |t| {
        0.05 + 0.03 * (0.713 * t).sin() + 1e-3 * (3.1 * t).cos()
    });
    let program = parse("alpha^2").compile(|_| Some(0)).unwrap();
    assert_eq!(program.to_string(), "load 0\npowi 2\n");
    let y = program.eval(&[&alpha], alpha.len(), &no_deriv);
    for i in 0..alpha.len() {
        assert_eq!(y[i].to_bits(), (alpha[i] * alpha[i]).to_bits());
        assert_eq!(y[i].to_bits(), alpha[i].powi(2).to_bits());
        assert_eq!(program.eval_scalar(&[alpha[i]]).to_bits(), y[i].to_bits());
    }
}

#[test]
fn small_integer_powers_are_left_to_right_product_chains() {
    let x = column(300, |t| 0.9 + 0.37 * (0.291 * t).sin());
    let eval = |text: &str| {
        let p = parse(text).compile(|_| Some(0)).unwrap();
        p.eval(&[&x], x.len(), &no_deriv)
    };
    let (cube, fourth, inv2, zero, one, folded) = (
        eval("x^3"),
        eval("x^4"),
        eval("x^-2"),
        eval("x^0"),
        eval("x^1"),
        eval("x^(1 + 1)"),
    );
    for i in 0..x.len() {
        let v = x[i];
        assert_eq!(cube[i].to_bits(), (v * v * v).to_bits());
        assert_eq!(fourth[i].to_bits(), (v * v * v * v).to_bits());
        assert_eq!(inv2[i].to_bits(), (1.0 / (v * v)).to_bits());
        assert_eq!(zero[i], 1.0);
        assert_eq!(one[i].to_bits(), v.to_bits());
        assert_eq!(folded[i].to_bits(), (v * v).to_bits());
    }
}

#[test]
fn other_powers_use_powf() {
    let x = column(50, |t| 0.5 + 0.01 * t);
    let y = column(50, |t| 2.0 - 0.03 * t);
    let p = compile_abc(&parse("a^0.5 + a^b + a^9"));
    let z = p.eval(&[&x, &y], x.len(), &no_deriv);
    for i in 0..x.len() {
        let want = x[i].powf(0.5) + x[i].powf(y[i]) + x[i].powf(9.0);
        assert_eq!(z[i].to_bits(), want.to_bits());
    }
}

type Unary = fn(f64) -> f64;
type Binary = fn(f64, f64) -> f64;

#[test]
fn each_function_matches_std_on_a_column() {
    let x = column(400, |t| (t - 200.0) * 0.0173);
    let y = column(400, |t| ((t * 0.61).sin() - 0.2) * 3.0);
    let mut x_nan = x.clone();
    x_nan[7] = f64::NAN;
    let one: [(&str, Unary); 7] = [
        ("sin", f64::sin),
        ("cos", f64::cos),
        ("tan", f64::tan),
        ("atan", f64::atan),
        ("sqrt", f64::sqrt),
        ("abs", f64::abs),
        ("exp", f64::exp),
    ];
    for (f, std_f) in one {
        let p = compile_abc(&parse(&format!("{f}(a)")));
        let z = p.eval(&[&x], x.len(), &no_deriv);
        for i in 0..x.len() {
            assert!(same_bits(z[i], std_f(x[i])), "{f}({})", x[i]);
            assert!(same_bits(p.eval_scalar(&[x[i]]), z[i]));
        }
    }
    let two: [(&str, Binary); 3] = [("atan2", f64::atan2), ("min", f64::min), ("max", f64::max)];
    for (f, std_f) in two {
        let p = compile_abc(&parse(&format!("{f}(a, b)")));
        let z = p.eval(&[&x_nan, &y], x.len(), &no_deriv);
        for i in 0..x.len() {
            assert!(same_bits(z[i], std_f(x_nan[i], y[i])), "{f}");
        }
    }
    // atan2 takes y first, as std: atan2(1, 0) = pi/2.
    assert_eq!(value("atan2(1, 0)"), std::f64::consts::FRAC_PI_2);
    // min/max ignore a NaN argument, as std.
    assert_eq!(value("max(0/0, 2)"), 2.0);
}

#[test]
fn deriv_calls_the_differentiator_on_the_evaluated_argument() {
    let q = column(64, |t| (0.2 * t).sin());
    let calls = Cell::new(0);
    let seen = RefCell::new(Vec::new());
    let differentiator = |x: &[f64]| {
        calls.set(calls.get() + 1);
        *seen.borrow_mut() = x.to_vec();
        x.iter().map(|v| 10.0 * v).collect()
    };
    let p = parse("deriv(2*q) + 1").compile(|_| Some(0)).unwrap();
    assert!(p.uses_deriv());
    let y = p.eval(&[&q], q.len(), &differentiator);
    assert_eq!(calls.get(), 1);
    for i in 0..q.len() {
        assert_eq!(seen.borrow()[i], 2.0 * q[i]);
        assert_eq!(y[i], 10.0 * (2.0 * q[i]) + 1.0);
    }
    // deriv of a constant is differentiated too, not folded.
    let p = parse("deriv(3)").compile(|_| None).unwrap();
    assert_eq!(p.constant(), None);
    let y = p.eval(&[], 5, &|x: &[f64]| {
        assert_eq!(x, [3.0; 5]);
        vec![0.25; 5]
    });
    assert_eq!(y, [0.25; 5]);
}

#[test]
fn a_failing_differentiator_fails_the_evaluation() {
    let p = parse("q + deriv(q)").compile(|_| Some(0)).unwrap();
    let r: Result<Vec<f64>, String> =
        p.try_eval(&[&[1.0, 2.0]], 2, |_: &[f64]| Err("too short".to_string()));
    assert_eq!(r, Err("too short".to_string()));
}

#[test]
fn scalar_evaluation_gives_nan_for_deriv() {
    let p = parse("1 + deriv(q)").compile(|_| Some(0)).unwrap();
    assert!(p.eval_scalar(&[1.0]).is_nan());
}

#[test]
fn constants_are_folded_at_compile_time() {
    let p = parse("2^-1 * sin(0.5) + 3").compile(|_| None).unwrap();
    assert_eq!(p.constant(), Some(0.5 * 0.5f64.sin() + 3.0));
    assert_eq!(p.slots(), 0);
    let p = parse("x * (1 + 2) * cos(0.0524)")
        .compile(|_| Some(2))
        .unwrap();
    assert_eq!(
        p.to_string(),
        format!("load 2\npush 3\nmul\npush {}\nmul\n", 0.0524f64.cos())
    );
    assert_eq!(p.slots(), 3);
    // A constant expression still evaluates to a column.
    assert_eq!(
        parse("-1")
            .compile(|_| None)
            .unwrap()
            .eval(&[], 3, &no_deriv),
        [-1.0; 3]
    );
}

#[test]
fn columns_longer_than_n_are_cut_to_n() {
    let p = parse("a + 1").compile(|_| Some(0)).unwrap();
    assert_eq!(p.eval(&[&[1.0, 2.0, 3.0]], 2, &no_deriv), [2.0, 3.0]);
}

// ---------------------------------------------------------------------------------------------
// Properties

/// A tree-walking reference of the documented evaluation rules (no folding).
fn reference(node: &Node, values: &[f64]) -> f64 {
    fn constant(node: &Node) -> bool {
        match node {
            Node::Num(_) => true,
            Node::Name(_) => false,
            Node::Neg(x) => constant(x),
            Node::Binary { lhs, rhs, .. } => constant(lhs) && constant(rhs),
            Node::Call { func, args } => *func != Func::Deriv && args.iter().all(constant),
        }
    }
    match node {
        Node::Num(v) => *v,
        Node::Name(n) => values[SLOTS.iter().position(|s| s == n).unwrap()],
        Node::Neg(x) => -reference(x, values),
        Node::Binary { op, lhs, rhs } => {
            let a = reference(lhs, values);
            let b = reference(rhs, values);
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                BinOp::Pow if constant(rhs) && b.fract() == 0.0 && b.abs() <= 8.0 => {
                    let k = b.abs() as usize;
                    let mut p = if k == 0 { 1.0 } else { a };
                    for _ in 1..k {
                        p *= a;
                    }
                    if b < 0.0 {
                        1.0 / p
                    } else {
                        p
                    }
                }
                BinOp::Pow => a.powf(b),
            }
        }
        Node::Call { func, args } => {
            let v: Vec<f64> = args.iter().map(|a| reference(a, values)).collect();
            match func {
                Func::Sin => v[0].sin(),
                Func::Cos => v[0].cos(),
                Func::Tan => v[0].tan(),
                Func::Atan => v[0].atan(),
                Func::Atan2 => v[0].atan2(v[1]),
                Func::Sqrt => v[0].sqrt(),
                Func::Abs => v[0].abs(),
                Func::Exp => v[0].exp(),
                Func::Min => v[0].min(v[1]),
                Func::Max => v[0].max(v[1]),
                Func::Deriv => f64::NAN,
            }
        }
    }
}

fn binop() -> impl Strategy<Value = BinOp> {
    prop::sample::select(vec![
        BinOp::Add,
        BinOp::Sub,
        BinOp::Mul,
        BinOp::Div,
        BinOp::Pow,
    ])
}

/// Trees as the parser produces them (finite non-negative literals, right arities), over
/// `names` and numbers from `numbers`.
fn tree(
    names: BoxedStrategy<String>,
    numbers: BoxedStrategy<f64>,
    funcs: Vec<Func>,
) -> impl Strategy<Value = Node> {
    let leaf = prop_oneof![numbers.prop_map(Node::Num), names.prop_map(Node::Name)];
    leaf.prop_recursive(6, 48, 3, move |inner| {
        prop_oneof![
            inner.clone().prop_map(Node::negation),
            (binop(), inner.clone(), inner.clone()).prop_map(|(op, l, r)| Node::binary(op, l, r)),
            (
                prop::sample::select(funcs.clone()),
                prop::collection::vec(inner, 2)
            )
                .prop_map(|(func, mut args)| {
                    args.truncate(func.arity());
                    Node::Call { func, args }
                }),
        ]
    })
}

fn any_tree() -> impl Strategy<Value = Node> {
    let names = prop_oneof![
        "[A-Za-z_][A-Za-z0-9_]{0,5}",
        prop::sample::select(vec!["sin", "min", "deriv", "e", "E1", "inf", "nan"])
            .prop_map(String::from),
    ]
    .boxed();
    let numbers = prop_oneof![
        any::<f64>()
            .prop_filter("finite", |v| v.is_finite())
            .prop_map(f64::abs),
        (0u8..12).prop_map(f64::from),
        Just(0.5),
        Just(44.5695),
    ]
    .boxed();
    tree(names, numbers, Func::ALL.to_vec())
}

fn numeric_tree() -> impl Strategy<Value = Node> {
    let names = prop::sample::select(SLOTS.to_vec())
        .prop_map(String::from)
        .boxed();
    let numbers = prop_oneof![
        (0u8..10).prop_map(f64::from),
        Just(0.5),
        Just(2.5),
        (0.0..100.0f64),
    ]
    .boxed();
    let funcs = Func::ALL
        .into_iter()
        .filter(|f| *f != Func::Deriv)
        .collect();
    tree(names, numbers, funcs)
}

proptest! {
    #[test]
    fn printed_trees_parse_back_to_the_same_tree(node in any_tree()) {
        let e = Expr::from(node);
        let text = e.to_string();
        let back = Expr::parse(&text);
        prop_assert!(back.is_ok(), "{:?} does not parse: {}", text, back.unwrap_err());
        prop_assert_eq!(back.unwrap(), e);
    }

    #[test]
    fn printing_is_idempotent(node in any_tree()) {
        let once = Expr::from(node).to_string();
        let twice = Expr::parse(&once).unwrap().to_string();
        prop_assert_eq!(once, twice);
    }

    #[test]
    fn numbers_print_back_to_the_same_bits(v in any::<f64>().prop_filter("finite", |v| v.is_finite())) {
        let v = v.abs();
        let text = Expr::from(Node::Num(v)).to_string();
        let back = Expr::parse(&text).unwrap();
        match back.node() {
            Node::Num(w) => prop_assert_eq!(w.to_bits(), v.to_bits(), "{}", text),
            other => prop_assert!(false, "{} parsed as {:?}", text, other),
        }
    }

    #[test]
    fn arbitrary_strings_never_panic_the_parser(text in any::<String>()) {
        if let Ok(e) = Expr::parse(&text) {
            prop_assert_eq!(Expr::parse(&e.to_string()).unwrap(), e);
        }
    }

    #[test]
    fn expression_like_strings_never_panic_and_reparse(
        text in "[-+*/^(),. 0-9a-eE_x]{0,40}|(sin|atan2|max|deriv|q|[(),+*^-]|1e|\\.5| ){0,20}"
    ) {
        match Expr::parse(&text) {
            Ok(e) => {
                let printed = e.to_string();
                prop_assert_eq!(Expr::parse(&printed).unwrap(), e);
                let _ = Expr::parse(&printed).unwrap().compile(|_| Some(0));
            }
            Err(err) => {
                prop_assert!(err.offset() <= text.len());
                prop_assert!(!err.to_string().is_empty());
            }
        }
    }

    #[test]
    fn compiled_evaluation_follows_the_reference_rules_bit_for_bit(
        node in numeric_tree(),
        rows in prop::collection::vec(prop::array::uniform4(-3.0..3.0f64), 1..8),
    ) {
        let e = Expr::from(node.clone());
        let p = compile_abc(&e);
        let cols: Vec<Vec<f64>> = (0..4).map(|j| rows.iter().map(|r| r[j]).collect()).collect();
        let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
        let y = p.eval(&refs, rows.len(), &no_deriv);
        prop_assert_eq!(y.len(), rows.len());
        for (i, r) in rows.iter().enumerate() {
            let want = reference(&node, r);
            prop_assert!(same_bits(y[i], want), "{}: {} vs {}", e, y[i], want);
            prop_assert!(same_bits(p.eval_scalar(r), want), "{} scalar", e);
        }
    }
}

#[cfg(feature = "serde")]
#[test]
fn expressions_deserialize_from_toml_strings_and_serialize_as_their_label() {
    #[derive(serde::Deserialize)]
    struct Regressor {
        expr: Expr,
    }
    let r: Regressor = toml::from_str(r#"expr = "alpha * elevator""#).unwrap();
    assert_eq!(r.expr, parse("alpha*elevator"));
    let err = toml::from_str::<Regressor>(r#"expr = "sine(alpha)""#)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("unknown function 'sine' at column 1"), "{err}");
    #[derive(serde::Serialize)]
    struct Out {
        expr: Expr,
    }
    let text = toml::to_string(&Out {
        expr: parse("max(alpha-0.2,0)"),
    })
    .unwrap();
    assert_eq!(text.trim(), r#"expr = "max(alpha - 0.2, 0)""#);
}
