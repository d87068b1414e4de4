//! Trim: steady straight flight at a given airspeed, altitude and flight-path angle.

use crate::aircraft::Aircraft;
use crate::atmosphere::{density, G0_MPS2, MAX_ALTITUDE_M};
use crate::dynamics::{evaluate_with_thrust, Airframe, Evaluation, State, ThrustSetting};
use crate::error::AeroError;

/// The flight condition to trim at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimCondition {
    /// True airspeed, m/s.
    pub airspeed_mps: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Flight-path angle, rad (positive climbing).
    pub flight_path_rad: f64,
}

/// A trimmed flight condition.
#[derive(Debug, Clone, PartialEq)]
pub struct Trim {
    /// The condition that was asked for.
    pub condition: TrimCondition,
    /// Trimmed state (`q = 0`, `theta = gamma + alpha`).
    pub state: State,
    /// Trim elevator, rad.
    pub elevator_rad: f64,
    /// Trim thrust, N.
    pub thrust_n: f64,
    /// The equations evaluated at trim (accelerometer readings, dynamic pressure).
    pub evaluation: Evaluation,
    /// The trimmed airframe (aircraft with its throttle fixed at the trim thrust).
    pub airframe: Airframe,
}

impl Trim {
    /// Load factor at trim, g.
    pub fn nz_g(&self) -> f64 {
        self.evaluation.nz_g()
    }
}

fn residual(ac: &Aircraft, cond: &TrimCondition, u: [f64; 3]) -> ([f64; 3], State) {
    let [alpha, de, thrust] = u;
    let x = State {
        airspeed_mps: cond.airspeed_mps,
        alpha_rad: alpha,
        q_rad_s: 0.0,
        theta_rad: cond.flight_path_rad + alpha,
        altitude_m: cond.altitude_m,
    };
    let e = evaluate_with_thrust(ac, &x, de, thrust);
    // Scale the residuals to comparable size: Vdot in m/s^2, alphadot and qdot in rad/s(^2) x V.
    (
        [e.xdot[0], e.xdot[1] * cond.airspeed_mps, e.xdot[2] * 10.0],
        x,
    )
}

fn solve3(j: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    // Gaussian elimination with partial pivoting on a 3x3 system.
    let mut m = [[0.0; 4]; 3];
    for i in 0..3 {
        m[i][..3].copy_from_slice(&j[i]);
        m[i][3] = r[i];
    }
    for col in 0..3 {
        let p = (col..3).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[p][col].abs() < 1e-300 {
            return None;
        }
        m.swap(col, p);
        for row in col + 1..3 {
            let f = m[row][col] / m[col][col];
            for k in col..4 {
                m[row][k] -= f * m[col][k];
            }
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let mut s = m[i][3];
        for k in i + 1..3 {
            s -= m[i][k] * x[k];
        }
        x[i] = s / m[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Trims `aircraft` at `cond` by Newton iteration on (alpha, elevator, thrust).
///
/// Fails with [`AeroError::NoTrim`] when the required angle of attack exceeds the stall
/// limit (too slow), the elevator exceeds its position limit, the thrust would be
/// negative (descent too steep for idle), or the iteration does not converge.
///
/// ```
/// use aero_model::{research_airliner, trim, AeroError, TrimCondition};
///
/// let ac = research_airliner();
/// let cond = TrimCondition { airspeed_mps: 68.0, altitude_m: 1000.0, flight_path_rad: 0.0 };
/// let t = trim(&ac, cond)?;
/// // level flight: no pitch rate, pitch attitude = angle of attack, positive thrust
/// assert_eq!(t.state.q_rad_s, 0.0);
/// assert!((t.state.theta_rad - t.state.alpha_rad).abs() < 1e-9);
/// assert!(t.thrust_n > 0.0);
/// // too slow to trim: an error, not a panic
/// let slow = TrimCondition { airspeed_mps: 35.0, ..cond };
/// assert!(matches!(trim(&ac, slow), Err(AeroError::NoTrim { .. })));
/// # Ok::<(), AeroError>(())
/// ```
pub fn trim(aircraft: &Aircraft, cond: TrimCondition) -> Result<Trim, AeroError> {
    aircraft.validate()?;
    let fail = |reason: String| AeroError::NoTrim {
        airspeed_mps: cond.airspeed_mps,
        altitude_m: cond.altitude_m,
        flight_path_deg: cond.flight_path_rad.to_degrees(),
        reason,
    };
    if !cond.airspeed_mps.is_finite() || cond.airspeed_mps <= 1.0 {
        return Err(AeroError::InvalidParameter {
            key: "trim.airspeed_mps",
            value: cond.airspeed_mps,
            reason: "must be a finite speed above 1 m/s",
        });
    }
    if !cond.altitude_m.is_finite() || !(-500.0..=MAX_ALTITUDE_M).contains(&cond.altitude_m) {
        return Err(AeroError::InvalidParameter {
            key: "trim.altitude_m",
            value: cond.altitude_m,
            reason: "must lie within -500..20000 m",
        });
    }
    if !cond.flight_path_rad.is_finite() || cond.flight_path_rad.abs() > 0.35 {
        return Err(AeroError::InvalidParameter {
            key: "trim.flight_path_deg",
            value: cond.flight_path_rad.to_degrees(),
            reason: "must lie within +-20 deg",
        });
    }
    let a = &aircraft.aero;
    let w = aircraft.mass.mass_kg * G0_MPS2;
    let qs =
        0.5 * density(cond.altitude_m) * cond.airspeed_mps.powi(2) * aircraft.geometry.wing_area_m2;
    let cl_req = w * cond.flight_path_rad.cos() / qs;
    let alpha_max = aircraft.limits.alpha_max_rad;
    // Lift available at the stall angle of attack with neutral elevator.
    let cl_max = a.cl0 + a.cl_alpha * alpha_max + a.cl_alpha2 * alpha_max * alpha_max;
    if cl_req > cl_max * 1.05 {
        return Err(fail(format!(
            "too slow: the weight needs CL = {cl_req:.3}, more than CL = {cl_max:.3} at the stall angle of attack {:.1} deg",
            alpha_max.to_degrees()
        )));
    }
    let alpha0 = (cl_req - a.cl0) / a.cl_alpha;
    let de0 = -(a.cm0 + a.cm_alpha * alpha0) / a.cm_de;
    let t0 = qs * (a.cd0 + a.cd_k * cl_req * cl_req) + w * cond.flight_path_rad.sin();
    let mut u = [alpha0, de0, t0.max(0.01 * w)];
    let scale = [1e-4, 1e-4, 1e-4 * w];
    let mut converged = false;
    for _ in 0..60 {
        let (r, _) = residual(aircraft, &cond, u);
        let norm = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if norm < 1e-12 {
            converged = true;
            break;
        }
        let mut jac = [[0.0; 3]; 3];
        for k in 0..3 {
            let mut up = u;
            let mut um = u;
            up[k] += scale[k];
            um[k] -= scale[k];
            let (rp, _) = residual(aircraft, &cond, up);
            let (rm, _) = residual(aircraft, &cond, um);
            for i in 0..3 {
                jac[i][k] = (rp[i] - rm[i]) / (2.0 * scale[k]);
            }
        }
        let Some(step) = solve3(jac, r) else {
            return Err(fail(
                "singular trim Jacobian (the elevator has no pitch authority?)".into(),
            ));
        };
        for k in 0..3 {
            u[k] -= step[k];
        }
        if !u.iter().all(|v| v.is_finite()) || u[0].abs() > 1.0 {
            return Err(fail(
                "the trim iteration left the range of the aerodynamic data".into(),
            ));
        }
    }
    if !converged {
        let (r, _) = residual(aircraft, &cond, u);
        if r.iter().map(|v| v.abs()).fold(0.0, f64::max) > 1e-8 {
            return Err(fail("the trim iteration did not converge".into()));
        }
    }
    let [alpha, de, thrust] = u;
    if alpha > alpha_max {
        return Err(fail(format!(
            "too slow: trim angle of attack {:.2} deg exceeds the stall limit {:.2} deg",
            alpha.to_degrees(),
            alpha_max.to_degrees()
        )));
    }
    let lim = aircraft.actuator.position_limit_rad;
    if de.abs() > lim {
        return Err(fail(format!(
            "trim elevator {:.2} deg exceeds the position limit +-{:.2} deg",
            de.to_degrees(),
            lim.to_degrees()
        )));
    }
    if thrust < 0.0 {
        return Err(fail(format!(
            "trim thrust {thrust:.0} N is negative: the descent is too steep"
        )));
    }
    let (_, state) = residual(aircraft, &cond, u);
    let airframe = Airframe::new(
        aircraft.clone(),
        ThrustSetting {
            thrust_trim_n: thrust,
            airspeed_trim_mps: cond.airspeed_mps,
        },
    );
    let evaluation = airframe.evaluate(&state, de);
    Ok(Trim {
        condition: cond,
        state,
        elevator_rad: de,
        thrust_n: thrust,
        evaluation,
        airframe,
    })
}
