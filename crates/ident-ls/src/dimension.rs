//! The SI units of parameters: the dimension of an equation's output divided by that of
//! its regressor, the one source of every report's unit column.
//!
//! Radians are dimensionless here: a parameter on an angle is "per rad" and its unit is
//! written without the `rad` (`M_alpha` of a `qdot` equation is `1/s^2`, `M_q` is `1/s`,
//! `Z_V` of an `az/V0` equation is `1/m`, `M_V` of `qdot` is `1/(m s)`). A coefficient
//! output (`CZ`, `CX`, `Cm`, `CL`, `CD`) is dimensionless (`1`). A bias has the output's unit.
//! An expression output or regressor has a unit when it is made of canonical signals,
//! numbers, `+ - * /`, integer powers, `deriv`, `sqrt` of an even power, `abs`, `min`,
//! `max` and the angle functions of dimensionless arguments; otherwise (a user's signal, a
//! derived signal, a sum of different units) the unit is unknown and written `-`.

use crate::expr::{BinOp, Func, Node};
use crate::model::{Estimates, OutputKind, Regressor};
use crate::units::{Quantity, Signal};
use std::fmt;

/// A dimension of the SI base units used here: metre, kilogram and second exponents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Dimension {
    /// Exponent of the metre.
    pub m: i32,
    /// Exponent of the kilogram.
    pub kg: i32,
    /// Exponent of the second.
    pub s: i32,
}

impl Dimension {
    /// A pure number (angles included).
    pub const ONE: Dimension = Dimension { m: 0, kg: 0, s: 0 };

    const fn new(m: i32, kg: i32, s: i32) -> Dimension {
        Dimension { m, kg, s }
    }

    /// The product `self * other`.
    pub fn times(self, o: Dimension) -> Dimension {
        Dimension::new(self.m + o.m, self.kg + o.kg, self.s + o.s)
    }

    /// The quotient `self / other`.
    pub fn per(self, o: Dimension) -> Dimension {
        Dimension::new(self.m - o.m, self.kg - o.kg, self.s - o.s)
    }

    /// `self^k`.
    pub fn pow(self, k: i32) -> Dimension {
        Dimension::new(self.m * k, self.kg * k, self.s * k)
    }

    /// True for a pure number.
    pub fn is_one(self) -> bool {
        self == Dimension::ONE
    }
}

impl fmt::Display for Dimension {
    /// `1`, `m/s^2`, `1/s`, `1/(m s)`, `kg m^2`: the positive exponents (m, kg, s) over the
    /// negative ones, a denominator of several factors in parentheses.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let factor = |sym: &str, e: i32| match e.abs() {
            1 => sym.to_string(),
            a => format!("{sym}^{a}"),
        };
        let parts = [("m", self.m), ("kg", self.kg), ("s", self.s)];
        let num: Vec<String> = parts
            .iter()
            .filter(|(_, e)| *e > 0)
            .map(|(s, e)| factor(s, *e))
            .collect();
        let den: Vec<String> = parts
            .iter()
            .filter(|(_, e)| *e < 0)
            .map(|(s, e)| factor(s, *e))
            .collect();
        let num = if num.is_empty() {
            "1".to_string()
        } else {
            num.join(" ")
        };
        match den.len() {
            0 => f.write_str(&num),
            1 => write!(f, "{num}/{}", den[0]),
            _ => write!(f, "{num}/({})", den.join(" ")),
        }
    }
}

impl Quantity {
    /// The SI dimension of the quantity (an angle is a pure number).
    pub fn dimension(self) -> Dimension {
        match self {
            Quantity::Angle | Quantity::Dimensionless => Dimension::ONE,
            Quantity::AngularRate => Dimension::new(0, 0, -1),
            Quantity::AngularAcceleration => Dimension::new(0, 0, -2),
            Quantity::Velocity => Dimension::new(1, 0, -1),
            Quantity::Acceleration => Dimension::new(1, 0, -2),
            Quantity::Pressure => Dimension::new(-1, 1, -2),
            Quantity::Density => Dimension::new(-3, 1, 0),
            Quantity::Force => Dimension::new(1, 1, -2),
            Quantity::Length => Dimension::new(1, 0, 0),
        }
    }
}

/// The dimension of an expression over canonical signals, `None` when it is not known (a
/// name that is not a canonical signal, a sum of different dimensions, a non-integer power,
/// a function of a dimensional argument that needs a pure number).
pub fn expression_dimension(node: &Node) -> Option<Dimension> {
    match node {
        Node::Num(_) => Some(Dimension::ONE),
        Node::Name(n) => Signal::parse(n).ok().map(|s| s.quantity().dimension()),
        Node::Neg(x) => expression_dimension(x),
        Node::Binary { op, lhs, rhs } => {
            let l = expression_dimension(lhs)?;
            match op {
                BinOp::Add | BinOp::Sub => {
                    let r = expression_dimension(rhs)?;
                    (l == r).then_some(l)
                }
                BinOp::Mul => Some(l.times(expression_dimension(rhs)?)),
                BinOp::Div => Some(l.per(expression_dimension(rhs)?)),
                BinOp::Pow => match rhs.as_ref() {
                    Node::Num(k) if k.fract() == 0.0 && k.abs() <= 64.0 => Some(l.pow(*k as i32)),
                    _ => l.is_one().then_some(Dimension::ONE),
                },
            }
        }
        Node::Call { func, args } => {
            let dims: Option<Vec<Dimension>> = args.iter().map(expression_dimension).collect();
            let dims = dims?;
            match func {
                Func::Sin | Func::Cos | Func::Tan | Func::Atan | Func::Exp => {
                    dims[0].is_one().then_some(Dimension::ONE)
                }
                Func::Atan2 => (dims[0] == dims[1]).then_some(Dimension::ONE),
                Func::Abs => Some(dims[0]),
                Func::Min | Func::Max => (dims[0] == dims[1]).then_some(dims[0]),
                Func::Sqrt => {
                    let d = dims[0];
                    (d.m % 2 == 0 && d.kg % 2 == 0 && d.s % 2 == 0).then_some(Dimension::new(
                        d.m / 2,
                        d.kg / 2,
                        d.s / 2,
                    ))
                }
                Func::Deriv => Some(dims[0].per(Dimension::new(0, 0, 1))),
            }
        }
    }
}

impl OutputKind {
    /// The SI dimension of the output (`az/V0`, `alphadot`: 1/s; `qdot`: 1/s^2; `axk`,
    /// `vdot`: m/s^2; coefficients: 1; an expression by [`expression_dimension`]).
    pub fn dimension(&self) -> Option<Dimension> {
        Some(match self {
            OutputKind::AzOverV0 | OutputKind::Alphadot => Dimension::new(0, 0, -1),
            OutputKind::Qdot => Dimension::new(0, 0, -2),
            OutputKind::Axk | OutputKind::Vdot => Dimension::new(1, 0, -2),
            OutputKind::CZ | OutputKind::CX | OutputKind::Cm | OutputKind::CL | OutputKind::CD => {
                Dimension::ONE
            }
            OutputKind::Expr(e) => return expression_dimension(e.node()),
        })
    }
}

impl Regressor {
    /// The SI dimension of the regressor (`V - V0`: m/s; angles, `qhat`, the bias: 1;
    /// `q`: 1/s; an expression by [`expression_dimension`]).
    pub fn dimension(&self) -> Option<Dimension> {
        Some(match self {
            Regressor::Airspeed => Dimension::new(1, 0, -1),
            Regressor::Q => Dimension::new(0, 0, -1),
            Regressor::Alpha
            | Regressor::QHat
            | Regressor::Theta
            | Regressor::Elevator
            | Regressor::Bias => Dimension::ONE,
            Regressor::Expr(e) => return expression_dimension(e.expr.node()),
        })
    }
}

/// The unit of the parameter of `regressor` in an equation of `output`: the output's
/// dimension over the regressor's, as text ([`Dimension`]'s display), or `-` when either
/// is unknown.
pub fn parameter_unit(output: &OutputKind, regressor: &Regressor) -> String {
    match (output.dimension(), regressor.dimension()) {
        (Some(o), Some(r)) => o.per(r).to_string(),
        _ => "-".to_string(),
    }
}

impl Estimates {
    /// The unit of parameter `name` ([`parameter_unit`] of its equation's output and its
    /// regressor); `-` when the name is not a parameter of these estimates or its unit is
    /// not known.
    pub fn parameter_unit(&self, name: &str) -> String {
        let Some(p) = self.get(name) else {
            return "-".to_string();
        };
        let Some(eq) = self.equation(&p.equation) else {
            return "-".to_string();
        };
        eq.terms
            .iter()
            .find(|r| format!("{}_{}", eq.name, r.short_name()) == name)
            .map_or_else(|| "-".to_string(), |r| parameter_unit(&eq.output, r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(output: &str, regressor: &str) -> String {
        parameter_unit(
            &OutputKind::parse(output).unwrap(),
            &Regressor::parse(regressor).unwrap(),
        )
    }

    #[test]
    fn pitch_equation_parameters_are_per_second_squared_per_regressor() {
        assert_eq!(unit("qdot", "alpha"), "1/s^2");
        assert_eq!(unit("qdot", "q"), "1/s");
        assert_eq!(unit("qdot", "de"), "1/s^2");
        assert_eq!(unit("qdot", "V"), "1/(m s)");
        assert_eq!(unit("qdot", "bias"), "1/s^2");
    }

    #[test]
    fn force_equations_divide_the_output_unit_by_the_regressor_unit() {
        assert_eq!(unit("az/V0", "alpha"), "1/s");
        assert_eq!(unit("az/V0", "V"), "1/m");
        assert_eq!(unit("az/V0", "q"), "1");
        assert_eq!(unit("axk", "V"), "1/s");
        assert_eq!(unit("axk", "alpha"), "m/s^2");
        assert_eq!(unit("vdot", "theta"), "m/s^2");
        assert_eq!(unit("alphadot", "alpha"), "1/s");
    }

    #[test]
    fn coefficient_outputs_are_dimensionless_per_regressor_unit() {
        for c in ["CZ", "CX", "Cm", "CL", "CD"] {
            assert_eq!(unit(c, "alpha"), "1", "{c}");
            assert_eq!(unit(c, "qhat"), "1", "{c}");
            assert_eq!(unit(c, "q"), "s", "{c}");
            assert_eq!(unit(c, "V"), "s/m", "{c}");
            assert_eq!(unit(c, "bias"), "1", "{c}");
        }
    }

    #[test]
    fn expression_terms_of_canonical_signals_have_derived_units() {
        assert_eq!(unit("qdot", "alpha^2"), "1/s^2");
        assert_eq!(unit("qdot", "alpha*q"), "1/s");
        assert_eq!(unit("qdot", "q*airspeed"), "1/m");
        assert_eq!(unit("az", "alpha"), "m/s^2");
        assert_eq!(unit("deriv(airspeed)", "airspeed"), "1/s");
        assert_eq!(unit("az", "qbar"), "m^2/kg");
        assert_eq!(unit("Cm", "max(alpha - 0.2, 0)"), "1");
        assert_eq!(unit("qdot", "sqrt(q^2)"), "1/s");
    }

    #[test]
    fn unknown_signals_and_inconsistent_expressions_have_no_unit() {
        assert_eq!(unit("qdot", "thrust"), "-");
        assert_eq!(unit("az - thrust/45000", "alpha"), "-");
        assert_eq!(unit("qdot", "alpha + q"), "-");
        assert_eq!(unit("qdot", "sin(airspeed)"), "-");
        assert_eq!(unit("qdot", "sqrt(airspeed)"), "-");
    }

    #[test]
    fn dimensions_display_numerator_over_denominator() {
        assert_eq!(Dimension::ONE.to_string(), "1");
        assert_eq!(Dimension::new(1, 1, -2).to_string(), "m kg/s^2");
        assert_eq!(Dimension::new(2, 1, 0).to_string(), "m^2 kg");
        assert_eq!(Dimension::new(-1, 0, -1).to_string(), "1/(m s)");
        assert_eq!(Dimension::new(0, 0, 1).to_string(), "s");
    }
}
