//! Assembling the identified [`aero_model::LinearModel`] from the estimates.

use crate::error::IdentError;
use crate::model::{Estimates, MassGeometry, OutputKind, Regressor};
use crate::units::G0_MPS2;
use aero_model::{LinearModel, Output, NX, NY};

/// The reference (trim) condition the linear model is built around.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceCondition {
    /// Reference airspeed V0, m/s.
    pub airspeed_mps: f64,
    /// Flight-path angle gamma0, rad.
    pub flight_path_rad: f64,
    /// Angle of attack alpha0, rad.
    pub alpha_rad: f64,
    /// Body-z specific force at the reference, m/s^2 (about -g in level flight).
    pub az_mps2: f64,
    /// Flight-path specific force at the reference, m/s^2.
    pub axk_mps2: f64,
    /// Mean chord (for `qhat` terms), m; else taken from `mass`.
    pub mean_chord_m: Option<f64>,
    /// Dynamic pressure (for the coefficient forms), Pa.
    pub qbar_pa: Option<f64>,
    /// Mass and geometry (for the coefficient forms).
    pub mass: Option<MassGeometry>,
    /// Elevator deflection at the reference, rad (for expression terms in the elevator);
    /// `None` leaves such terms out, with a note.
    pub elevator_rad: Option<f64>,
}

/// The partial derivatives of expression `expr` with respect to `[V, alpha, q, theta]` and
/// the elevator at the reference values `x0` (`[V0, alpha0, 0, theta0, de0]`), by central
/// differences with steps `1e-6 max(1, |x|)` (truncation `h^2 f''' / 6`, below 1e-12 of the
/// derivative for the polynomial and spline terms of a model; at the knot of a spline
/// `max(x - k, 0)` it gives the mean of the two slopes). `Err` names what stops it: a signal
/// that is not a state or the elevator, the elevator without its reference value, or a
/// derivative operator.
fn linearise_expr(
    expr: &crate::expr::Expr,
    x0: [Option<f64>; NX + 1],
) -> Result<([f64; NX], f64), String> {
    use crate::units::Signal;
    if expr.uses_deriv() {
        return Err("it differentiates a signal".into());
    }
    const SLOTS: [Signal; NX + 1] = [
        Signal::Airspeed,
        Signal::Alpha,
        Signal::Q,
        Signal::Theta,
        Signal::Elevator,
    ];
    for name in expr.names() {
        match SLOTS
            .iter()
            .position(|s| Signal::parse(name).ok() == Some(*s))
        {
            None => return Err(format!("`{name}` is not one of its states or inputs")),
            Some(k) if x0[k].is_none() => {
                return Err(format!("the reference value of `{name}` is not known"))
            }
            Some(_) => {}
        }
    }
    let program = expr
        .compile(|name| {
            SLOTS
                .iter()
                .position(|s| Signal::parse(name).ok() == Some(*s))
        })
        .map_err(|e| e.to_string())?;
    let base: Vec<f64> = x0.iter().map(|v| v.unwrap_or(0.0)).collect();
    let used: Vec<bool> = SLOTS
        .iter()
        .map(|s| {
            expr.names()
                .iter()
                .any(|n| Signal::parse(n).ok() == Some(*s))
        })
        .collect();
    let mut grad = [0.0; NX + 1];
    for k in 0..=NX {
        if !used[k] {
            continue;
        }
        let h = 1e-6 * base[k].abs().max(1.0);
        let mut up = base.clone();
        let mut down = base.clone();
        up[k] += h;
        down[k] -= h;
        grad[k] = (program.eval_scalar(&up) - program.eval_scalar(&down)) / (2.0 * h);
    }
    if grad.iter().any(|g| !g.is_finite()) {
        return Err("its derivative at the reference is not finite".into());
    }
    Ok(([grad[0], grad[1], grad[2], grad[3]], grad[4]))
}

#[derive(Clone, Copy, PartialEq)]
enum Row {
    X,
    Z,
    M,
}

/// How many coloured standard errors a tangent may differ from its parameter before
/// [`Estimates::tangent_warnings`] says so.
pub const TANGENT_SHIFT_SE: f64 = 2.0;

impl Estimates {
    /// Warnings for the parameters whose tangent at `reference` ([`Self::tangent_parameters`])
    /// differs from the parameter itself by more than [`TANGENT_SHIFT_SE`] of its coloured
    /// standard errors: the equation's expression terms bend its slope there, so the
    /// parameter alone is not the derivative at the reference condition (the linear model
    /// and a comparison with a linearisation use the tangent). Silent otherwise: a selected
    /// `alpha^2` in absolute alpha can move `M_alpha` at trim far more than its scatter.
    pub fn tangent_warnings(&self, reference: &ReferenceCondition) -> Vec<String> {
        let mut out = Vec::new();
        for (name, tangent) in self.tangent_parameters(reference) {
            let Some(p) = self.get(&name) else { continue };
            let se = p.std_error_colored;
            let shift = (tangent - p.estimate).abs();
            if se.is_finite() && shift.is_finite() && shift > TANGENT_SHIFT_SE * se {
                let n_se = if se > 0.0 {
                    format!("{:.1} standard errors", shift / se)
                } else {
                    "its standard error is zero".to_string()
                };
                out.push(format!(
                    "{name}: the equation's expression terms move its slope at the reference condition from {:.4e} (the parameter) to {tangent:.4e} ({n_se}); the linear model uses the slope, and the parameter alone is not the derivative at the reference",
                    p.estimate
                ));
            }
        }
        out
    }

    /// The tangent of each equation at `reference`, by the names of its state and input
    /// parameters (`M_alpha`, `Z_de`, ...): the parameter plus the partial derivatives of the
    /// equation's expression regressors there times their parameters (`M_alpha + 2 M_alpha^2
    /// alpha0` for `alpha^2`), in the equation's own units. Only equations with an expression
    /// term that can be linearised appear (for the others the parameters are the tangent).
    /// This is what the assembled linear model uses and what compares with a linearisation.
    ///
    /// The standard errors stay those of the parameters: the tangent's would need the
    /// parameters' covariance, and a term selected by structure determination is correlated
    /// with the linear one it bends.
    pub fn tangent_parameters(
        &self,
        reference: &ReferenceCondition,
    ) -> std::collections::BTreeMap<String, f64> {
        let x0 = [
            Some(reference.airspeed_mps),
            Some(reference.alpha_rad),
            Some(0.0),
            Some(reference.flight_path_rad + reference.alpha_rad),
            reference.elevator_rad,
        ];
        let slots = [
            Regressor::Airspeed,
            Regressor::Alpha,
            Regressor::Q,
            Regressor::Theta,
            Regressor::Elevator,
        ];
        let mut out = std::collections::BTreeMap::new();
        for eq in &self.equations {
            let mut grad = [0.0; NX + 1];
            let mut any = false;
            for term in &eq.terms {
                let Regressor::Expr(e) = term else { continue };
                let Some(p) = self.get(&format!("{}_{}", eq.name, e.label)) else {
                    continue;
                };
                if let Ok((dr, du)) = linearise_expr(&e.expr, x0) {
                    for j in 0..NX {
                        grad[j] += p.estimate * dr[j];
                    }
                    grad[NX] += p.estimate * du;
                    any = true;
                }
            }
            if !any {
                continue;
            }
            for (k, slot) in slots.iter().enumerate() {
                let name = format!("{}_{}", eq.name, slot.short_name());
                let own = self.get(&name).map(|p| p.estimate);
                if own.is_some() || grad[k] != 0.0 {
                    out.insert(name, own.unwrap_or(0.0) + grad[k]);
                }
            }
        }
        out
    }

    /// Assembles the identified linear model (see [`Estimates::to_linear_model_with_notes`]).
    pub fn to_linear_model(
        &self,
        reference: &ReferenceCondition,
    ) -> Result<LinearModel, IdentError> {
        self.to_linear_model_with_notes(reference).map(|(m, _)| m)
    }

    /// Assembles the identified `LinearModel` (`x = [dV, dalpha, q, dtheta]`, `u = de`) and
    /// notes on what was missing or approximated.
    ///
    /// * Row V from the X equation: output `axk` (`Vdot = axk - g sin(theta - alpha)`, so
    ///   `A[0][1] = X_alpha + g cos(gamma0)`, `A[0][3] = X_theta - g cos(gamma0)`); `vdot`
    ///   as is; `CX` dimensionalised by `qbar S / m` and treated as `axk` (small alpha).
    /// * Row alpha from the Z equation: `az/V0` (`alphadot = q + az/V + g cos(gamma)/V`, so
    ///   `A[1] = [Z_V, Z_alpha + g sin(gamma0)/V0, 1 + Z_q, Z_theta - g sin(gamma0)/V0]`,
    ///   `B[1] = Z_de`); `alphadot` as is (`A[1][2] = 1 + Z_q`); `CZ` dimensionalised by
    ///   `qbar S / (m V0)` and treated as `az/V0`.
    /// * Row q from the M equation: `qdot` as is; `Cm` dimensionalised by `qbar S c / Iyy`.
    /// * `qhat` coefficients become per-q coefficients times `c / (2 V0)`.
    /// * An expression regressor (`alpha^2`, `alpha*elevator`, `max(alpha - 0.15, 0)`) enters
    ///   by its partial derivatives at the reference (`V0`, `alpha0`, `q = 0`,
    ///   `theta0 = gamma0 + alpha0`, `elevator_rad`) times its parameter: the model is the
    ///   tangent of the identified one at the reference. An expression in other signals, in
    ///   the elevator without `elevator_rad`, or with a derivative is left out, with a note.
    /// * Row theta `[0, 0, 1, 0]`. A missing equation or regressor gives zero derivatives
    ///   there (the alpha row keeps its kinematic and gravity terms) and a note.
    /// * `C`, `D`: identity rows for V, alpha, q, theta; `axk` from the X equation; `az` from
    ///   the Z equation (`V0` times the `az/V0` coefficients, or from `alphadot`:
    ///   `V0 (A[1] - [0,0,1,0])` minus the gravity terms); `ax` by rotating (`axk`, `az`) by
    ///   alpha (`ax = axk cos(alpha) - az sin(alpha)`, an approximation that uses the body
    ///   `az` for the wind-axis one); `nz = -az/g`.
    /// * `y_ref = [V0, alpha0, 0, gamma0 + alpha0, axk0, az0, axk0 cos(alpha0) - az0 sin(alpha0), -az0/g]`.
    ///
    /// Bias terms (`*_0`) are trim offsets and do not enter the model. Errors: a coefficient
    /// form without `qbar_pa` / `mass`, a `qhat` term without a chord, non-positive V0.
    pub fn to_linear_model_with_notes(
        &self,
        reference: &ReferenceCondition,
    ) -> Result<(LinearModel, Vec<String>), IdentError> {
        let v0 = reference.airspeed_mps;
        if !(v0.is_finite() && v0 > 0.0) {
            return Err(IdentError::Spec(format!(
                "reference airspeed {v0} m/s must be positive"
            )));
        }
        let g = G0_MPS2;
        let gam = reference.flight_path_rad;
        let alpha0 = reference.alpha_rad;
        let chord = reference
            .mean_chord_m
            .or(reference.mass.map(|m| m.mean_chord_m));
        let mut notes = Vec::new();
        let mut chosen: [Option<usize>; 3] = [None; 3];
        for (k, eq) in self.equations.iter().enumerate() {
            let row = match eq.output {
                OutputKind::Axk | OutputKind::Vdot | OutputKind::CX => Row::X,
                OutputKind::AzOverV0 | OutputKind::Alphadot | OutputKind::CZ => Row::Z,
                OutputKind::Qdot | OutputKind::Cm => Row::M,
                OutputKind::CL | OutputKind::CD | OutputKind::Expr(_) => {
                    notes.push(format!(
                        "equation `{}` (output {}) is left out of the linear model, which reads the outputs axk, vdot, CX, az/V0, alphadot, CZ, qdot, Cm",
                        eq.name, eq.output
                    ));
                    continue;
                }
            };
            let slot = &mut chosen[row as usize];
            match slot {
                None => *slot = Some(k),
                Some(first) => notes.push(format!(
                    "equation `{}` ignored in the linear model: equation `{}` already gives that row",
                    eq.name, self.equations[*first].name
                )),
            }
        }
        // Row coefficients [V, alpha, q, theta] and de of each equation, dimensional.
        let coeffs = |k: usize, notes: &mut Vec<String>| -> Result<([f64; NX], f64), IdentError> {
            let eq = &self.equations[k];
            let scale = if eq.output.is_coefficient() {
                let qbar = reference.qbar_pa.ok_or_else(|| {
                    IdentError::Spec(format!(
                        "equation `{}` ({}) needs the reference dynamic pressure qbar_pa to be dimensionalised",
                        eq.name, eq.output
                    ))
                })?;
                let m = reference.mass.ok_or_else(|| {
                    IdentError::Spec(format!(
                        "equation `{}` ({}) needs the reference mass and geometry to be dimensionalised",
                        eq.name, eq.output
                    ))
                })?;
                match eq.output {
                    OutputKind::CZ => qbar * m.wing_area_m2 / (m.mass_kg * v0),
                    OutputKind::CX => {
                        notes.push(format!(
                            "equation `{}` (CX, body axes) is used as the flight-path X equation (small-alpha approximation)",
                            eq.name
                        ));
                        qbar * m.wing_area_m2 / m.mass_kg
                    }
                    _ => qbar * m.wing_area_m2 * m.mean_chord_m / m.iyy_kg_m2,
                }
            } else {
                1.0
            };
            let mut r = [0.0; NX];
            let mut b = 0.0;
            for term in [
                Regressor::Airspeed,
                Regressor::Alpha,
                Regressor::Q,
                Regressor::QHat,
                Regressor::Theta,
                Regressor::Elevator,
            ] {
                let name = format!("{}_{}", eq.name, term.short_name());
                let Some(p) = self.get(&name) else {
                    if term != Regressor::QHat
                        && !(term == Regressor::Q && eq.terms.contains(&Regressor::QHat))
                    {
                        notes.push(format!("{name} not estimated: zero in the linear model"));
                    }
                    continue;
                };
                let v = p.estimate * scale;
                match term {
                    Regressor::Airspeed => r[0] += v,
                    Regressor::Alpha => r[1] += v,
                    Regressor::Q => r[2] += v,
                    Regressor::QHat => {
                        let c = chord.ok_or_else(|| {
                            IdentError::Spec(format!(
                                "{name} needs the mean chord (reference mean_chord_m or mass) to become a per-q derivative"
                            ))
                        })?;
                        r[2] += v * c / (2.0 * v0);
                    }
                    Regressor::Theta => r[3] += v,
                    Regressor::Elevator => b += v,
                    Regressor::Bias | Regressor::Expr(_) => {}
                }
            }
            let x0 = [
                Some(v0),
                Some(alpha0),
                Some(0.0),
                Some(gam + alpha0),
                reference.elevator_rad,
            ];
            for term in &eq.terms {
                if let Regressor::Expr(e) = term {
                    let name = format!("{}_{}", eq.name, e.label);
                    let Some(p) = self.get(&name) else { continue };
                    match linearise_expr(&e.expr, x0) {
                        Ok((dr, du)) => {
                            for j in 0..NX {
                                r[j] += p.estimate * scale * dr[j];
                            }
                            b += p.estimate * scale * du;
                        }
                        Err(why) => notes.push(format!(
                            "{name} left out of the linear model: in regressor `{}`, {why}",
                            e.expr
                        )),
                    }
                }
            }
            Ok((r, b))
        };
        let mut a = [[0.0; NX]; NX];
        let mut bv = [0.0; NX];
        let mut c = [[0.0; NX]; NY];
        let mut d = [0.0; NY];
        for (i, row) in c.iter_mut().enumerate().take(NX) {
            row[i] = 1.0;
        }
        let (ax_i, az_i, axk_i, nz_i) = (
            Output::Ax.index(),
            Output::Az.index(),
            Output::Axk.index(),
            Output::Nz.index(),
        );
        // X row.
        match chosen[Row::X as usize] {
            Some(k) => {
                let (r, b) = coeffs(k, &mut notes)?;
                let grav = [0.0, g * gam.cos(), 0.0, -g * gam.cos()];
                if self.equations[k].output == OutputKind::Vdot {
                    a[0] = r;
                    for j in 0..NX {
                        c[axk_i][j] = r[j] - grav[j];
                    }
                } else {
                    for j in 0..NX {
                        a[0][j] = r[j] + grav[j];
                    }
                    c[axk_i] = r;
                }
                bv[0] = b;
                d[axk_i] = b;
            }
            None => notes.push(
                "no X equation (axk, vdot or CX): the V row and the axk output are zero".into(),
            ),
        }
        // Z row.
        let gs = g * gam.sin() / v0;
        match chosen[Row::Z as usize] {
            Some(k) => {
                let (r, b) = coeffs(k, &mut notes)?;
                if self.equations[k].output == OutputKind::Alphadot {
                    a[1] = [r[0], r[1], 1.0 + r[2], r[3]];
                    for j in 0..NX {
                        c[az_i][j] = v0 * r[j];
                    }
                    c[az_i][1] -= g * gam.sin();
                    c[az_i][3] += g * gam.sin();
                } else {
                    a[1] = [r[0], r[1] + gs, 1.0 + r[2], r[3] - gs];
                    for j in 0..NX {
                        c[az_i][j] = v0 * r[j];
                    }
                }
                bv[1] = b;
                d[az_i] = v0 * b;
            }
            None => {
                a[1] = [0.0, gs, 1.0, -gs];
                notes.push("no Z equation (az/V0, alphadot or CZ): the alpha row has only its kinematic terms and the az output is zero".into());
            }
        }
        // M row.
        match chosen[Row::M as usize] {
            Some(k) => {
                let (r, b) = coeffs(k, &mut notes)?;
                a[2] = r;
                bv[2] = b;
            }
            None => notes.push("no M equation (qdot or Cm): the q row is zero".into()),
        }
        a[3] = [0.0, 0.0, 1.0, 0.0];
        let (sa, ca) = alpha0.sin_cos();
        let axk0 = reference.axk_mps2;
        let az0 = reference.az_mps2;
        for j in 0..NX {
            c[ax_i][j] = ca * c[axk_i][j] - sa * c[az_i][j];
            c[nz_i][j] = -c[az_i][j] / g;
        }
        c[ax_i][1] += -axk0 * sa - az0 * ca;
        d[ax_i] = ca * d[axk_i] - sa * d[az_i];
        d[nz_i] = -d[az_i] / g;
        let mut y_ref = [0.0; NY];
        y_ref[Output::Airspeed.index()] = v0;
        y_ref[Output::Alpha.index()] = alpha0;
        y_ref[Output::Q.index()] = 0.0;
        y_ref[Output::Theta.index()] = gam + alpha0;
        y_ref[axk_i] = axk0;
        y_ref[az_i] = az0;
        y_ref[ax_i] = axk0 * ca - az0 * sa;
        y_ref[nz_i] = -az0 / g;
        Ok((
            LinearModel {
                a,
                b: bv,
                c,
                d,
                y_ref,
                airspeed_ref_mps: v0,
            },
            notes,
        ))
    }
}
