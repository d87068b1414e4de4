//! Nonlinear longitudinal rigid-body equations of motion (flat earth, wind axes).
//!
//! ```text
//! m Vdot       =  T cos(a + e) - D - m g sin(gamma)
//! m V alphadot = -T sin(a + e) - L + m g cos(gamma) + m V q
//! Iyy qdot     =  qbar S c Cm + T z_T
//! thetadot     =  q,   hdot = V sin(gamma),   gamma = theta - a
//! ```
//! `L` contains the `alphadot_hat` term, so the alpha equation is solved for `alphadot`
//! explicitly before `Cm` is formed. Accelerations are the specific force an
//! accelerometer at the c.g. reads (body axes: `az` is about `-g` in level flight).

use crate::aircraft::Aircraft;
use crate::atmosphere::{density, G0_MPS2};
use crate::fastmath;

/// Number of states of the nonlinear model.
pub const N_STATES: usize = 5;

/// Nonlinear model state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// True airspeed, m/s.
    pub airspeed_mps: f64,
    /// Angle of attack, rad.
    pub alpha_rad: f64,
    /// Pitch rate, rad/s.
    pub q_rad_s: f64,
    /// Pitch attitude, rad.
    pub theta_rad: f64,
    /// Altitude, m.
    pub altitude_m: f64,
}

impl State {
    /// As an array `[V, alpha, q, theta, h]`.
    pub fn to_array(&self) -> [f64; N_STATES] {
        [
            self.airspeed_mps,
            self.alpha_rad,
            self.q_rad_s,
            self.theta_rad,
            self.altitude_m,
        ]
    }
    /// From an array `[V, alpha, q, theta, h]`.
    pub fn from_array(x: [f64; N_STATES]) -> Self {
        State {
            airspeed_mps: x[0],
            alpha_rad: x[1],
            q_rad_s: x[2],
            theta_rad: x[3],
            altitude_m: x[4],
        }
    }
    /// Flight-path angle `theta - alpha`, rad.
    pub fn flight_path_rad(&self) -> f64 {
        self.theta_rad - self.alpha_rad
    }
    /// True when every state is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// Thrust law of a fixed throttle: `T = thrust_trim_n (V / airspeed_trim_mps)^n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustSetting {
    /// Thrust at the trim airspeed, N.
    pub thrust_trim_n: f64,
    /// Trim airspeed, m/s.
    pub airspeed_trim_mps: f64,
}

/// State derivative and the measurable quantities at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Evaluation {
    /// `[Vdot, alphadot, qdot, thetadot, hdot]`.
    pub xdot: [f64; N_STATES],
    /// Body-x specific force, m/s^2.
    pub ax_mps2: f64,
    /// Body-z specific force, m/s^2 (about -g in level flight).
    pub az_mps2: f64,
    /// Specific force along the flight path (wind x axis), m/s^2.
    pub axk_mps2: f64,
    /// Thrust, N.
    pub thrust_n: f64,
    /// Dynamic pressure, Pa.
    pub qbar_pa: f64,
}

impl Evaluation {
    /// Load factor `-az / g`.
    pub fn nz_g(&self) -> f64 {
        -self.az_mps2 / G0_MPS2
    }
}

/// An aircraft flying with a fixed throttle: the nonlinear model to integrate.
#[derive(Debug, Clone, PartialEq)]
pub struct Airframe {
    /// The aircraft data.
    pub aircraft: Aircraft,
    /// The throttle setting (from trim).
    pub thrust: ThrustSetting,
    /// sin and cos of the thrust angle (fixed; kept to spare them in every evaluation).
    thrust_angle_sin_cos: (f64, f64),
    /// The thrust law's exponent, classified once (kept to spare the test in every evaluation).
    thrust_power: ThrustPower,
    /// Constants of [`Airframe::evaluate`], computed once.
    hoisted: Hoisted,
}

/// The constant factors of the fast evaluation ([`Airframe::evaluate`]), from the aircraft
/// and throttle given to [`Airframe::new`] (like the thrust angle's sine and cosine: an
/// airframe is built by `new`, its public fields are not changed afterwards).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hoisted {
    m: f64,
    inv_m: f64,
    mg: f64,
    s: f64,
    half_c: f64,
    c_over_iyy: f64,
    offset_over_iyy: f64,
    inv_v_trim: f64,
}

/// How `r^n` of the thrust law is computed; each arm gives the bits `r.powi(n)` (compiler-rt's
/// `__powidf2`: `r` for 1, `r * r` for 2, `1 / r` for -1, `1` for 0) or `r.powf(n)` would.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ThrustPower {
    Zero,
    One,
    Two,
    MinusOne,
    Int(i32),
    Real(f64),
}

impl ThrustPower {
    fn of(n: f64) -> Self {
        // integer exponents (the usual -1, 0, 1, 2) by multiplication: 5x cheaper than powf
        if n == n.trunc() && n.abs() <= 8.0 {
            match n as i32 {
                0 => ThrustPower::Zero,
                1 => ThrustPower::One,
                2 => ThrustPower::Two,
                -1 => ThrustPower::MinusOne,
                i => ThrustPower::Int(i),
            }
        } else {
            ThrustPower::Real(n)
        }
    }

    #[inline]
    fn apply(self, r: f64) -> f64 {
        match self {
            ThrustPower::Zero => 1.0,
            ThrustPower::One => r,
            ThrustPower::Two => r * r,
            ThrustPower::MinusOne => 1.0 / r,
            ThrustPower::Int(i) => r.powi(i),
            ThrustPower::Real(n) => r.powf(n),
        }
    }
}

impl Airframe {
    /// Creates the model of `aircraft` with throttle `thrust`.
    pub fn new(aircraft: Aircraft, thrust: ThrustSetting) -> Self {
        let thrust_angle_sin_cos = aircraft.propulsion.thrust_angle_rad.sin_cos();
        let thrust_power = ThrustPower::of(aircraft.propulsion.thrust_speed_exponent);
        let m = aircraft.mass.mass_kg;
        let iyy = aircraft.mass.iyy_kg_m2;
        let hoisted = Hoisted {
            m,
            inv_m: 1.0 / m,
            mg: m * G0_MPS2,
            s: aircraft.geometry.wing_area_m2,
            half_c: 0.5 * aircraft.geometry.mean_chord_m,
            c_over_iyy: aircraft.geometry.mean_chord_m / iyy,
            offset_over_iyy: aircraft.propulsion.thrust_offset_m / iyy,
            inv_v_trim: 1.0 / thrust.airspeed_trim_mps,
        };
        Airframe {
            aircraft,
            thrust,
            thrust_angle_sin_cos,
            thrust_power,
            hoisted,
        }
    }

    /// Thrust at airspeed `v`, N (the libm form's; [`Airframe::evaluate`] multiplies by
    /// `1/V_trim` instead of dividing by `V_trim`).
    #[inline]
    pub fn thrust_n(&self, airspeed_mps: f64) -> f64 {
        let r = (airspeed_mps / self.thrust.airspeed_trim_mps).max(1e-6);
        self.thrust.thrust_trim_n * self.thrust_power.apply(r)
    }

    /// Evaluates the equations of motion at state `x` and elevator `de_rad`.
    ///
    /// The same equations as [`Airframe::evaluate_libm`], in the form issue 19 made cheap:
    /// the sines and cosines and the density come from [`fastmath`] (polynomials within 1 and
    /// 10 ulp of libm on the flight envelope, libm outside it); the constants `1/m`, `m g`,
    /// `c/2`, `c/Iyy`, `z_T/Iyy`, `1/V_trim` are computed once per airframe, so an evaluation
    /// divides twice (`1/V` and `alphadot`) instead of eight times. Each change moves a result
    /// by rounding only: the test `fastmath::fast_evaluation_agrees_with_the_libm_one` bounds
    /// the difference to the libm form at 1e-13 relative. Trim's residual uses the libm form.
    #[inline]
    pub fn evaluate(&self, x: &State, de_rad: f64) -> Evaluation {
        self.evaluate_fast::<true>(x, de_rad)
    }

    /// The state derivative `[Vdot, alphadot, qdot, thetadot, hdot]` of
    /// [`Airframe::evaluate`], without the accelerations (what an RK4 stage needs).
    #[inline]
    pub fn derivative(&self, x: &State, de_rad: f64) -> [f64; N_STATES] {
        self.evaluate_fast::<false>(x, de_rad).xdot
    }

    /// [`Airframe::evaluate`]; with `FULL = false` the accelerations `ax`, `az`, `axk` are
    /// left zero (not computed).
    #[inline(always)]
    fn evaluate_fast<const FULL: bool>(&self, x: &State, de_rad: f64) -> Evaluation {
        let h = &self.hoisted;
        let a = &self.aircraft.aero;
        let v = x.airspeed_mps;
        let alpha = x.alpha_rad;
        let r = (v * h.inv_v_trim).max(1e-6);
        let thrust_n = self.thrust.thrust_trim_n * self.thrust_power.apply(r);
        let (sin_e, cos_e) = self.thrust_angle_sin_cos;
        let rho = fastmath::density(x.altitude_m);
        let qbar = 0.5 * rho * v * v;
        let qs = qbar * h.s;
        let k_hat = h.half_c * (1.0 / v);
        let q_hat = x.q_rad_s * k_hat;
        let gamma = x.theta_rad - alpha;
        let (sin_a, cos_a) = fastmath::sin_cos(alpha);
        let (sin_ae, cos_ae) = (sin_a * cos_e + cos_a * sin_e, cos_a * cos_e - sin_a * sin_e);
        let cl_static = a.cl0 + a.cl_alpha * alpha + a.cl_alpha2 * alpha * alpha + a.cl_de * de_rad;
        let cd = a.cd0 + a.cd_k * cl_static * cl_static;
        let drag = qs * cd;
        let cl_no_ad = cl_static + a.cl_q * q_hat;
        let (sin_g, cos_g) = fastmath::sin_cos(gamma);
        let rhs = -thrust_n * sin_ae - qs * cl_no_ad + h.mg * cos_g + h.m * v * x.q_rad_s;
        let alphadot = rhs / (h.m * v + qs * a.cl_alphadot * k_hat);
        let ad_hat = alphadot * k_hat;
        let cm = a.cm0
            + a.cm_alpha * alpha
            + a.cm_alpha2 * alpha * alpha
            + a.cm_q * q_hat
            + a.cm_alphadot * ad_hat
            + a.cm_de * de_rad;
        let qdot = qs * cm * h.c_over_iyy + thrust_n * h.offset_over_iyy;
        let axk = (thrust_n * cos_ae - drag) * h.inv_m;
        let vdot = axk - G0_MPS2 * sin_g;
        let (ax, az) = if FULL {
            let lift = qs * (cl_no_ad + a.cl_alphadot * ad_hat);
            (
                (thrust_n * cos_e - drag * cos_a + lift * sin_a) * h.inv_m,
                (-thrust_n * sin_e - drag * sin_a - lift * cos_a) * h.inv_m,
            )
        } else {
            (0.0, 0.0)
        };
        Evaluation {
            xdot: [vdot, alphadot, qdot, x.q_rad_s, v * sin_g],
            ax_mps2: ax,
            az_mps2: az,
            axk_mps2: if FULL { axk } else { 0.0 },
            thrust_n,
            qbar_pa: qbar,
        }
    }

    /// [`Airframe::evaluate`] with libm's `sin_cos` and `pow` (the reference the fast
    /// evaluation is tested against).
    pub fn evaluate_libm(&self, x: &State, de_rad: f64) -> Evaluation {
        let thrust = self.thrust_n(x.airspeed_mps);
        evaluate_core(&self.aircraft, x, de_rad, thrust, self.thrust_angle_sin_cos)
    }

    /// One fixed-step 4th-order Runge-Kutta step with the elevator held (zero-order hold).
    #[inline]
    pub fn rk4_step(&self, x: &State, de_rad: f64, dt_s: f64) -> State {
        let k1 = self.derivative(x, de_rad);
        self.rk4_step_from(x, de_rad, dt_s, &k1)
    }

    /// [`Airframe::rk4_step`] with the first stage `k1 = f(x, de)` given (a simulation that has
    /// just evaluated the state for its record passes it on instead of evaluating it twice).
    #[inline]
    pub fn rk4_step_from(&self, x: &State, de_rad: f64, dt_s: f64, k1: &[f64; N_STATES]) -> State {
        let x0 = x.to_array();
        let f = |s: &[f64; N_STATES]| self.derivative(&State::from_array(*s), de_rad);
        let k1 = *k1;
        let k2 = f(&axpy(&x0, 0.5 * dt_s, &k1));
        let k3 = f(&axpy(&x0, 0.5 * dt_s, &k2));
        let k4 = f(&axpy(&x0, dt_s, &k3));
        let mut out = [0.0; N_STATES];
        for i in 0..N_STATES {
            out[i] = x0[i] + dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        State::from_array(out)
    }
}

#[inline]
fn axpy(x: &[f64; N_STATES], a: f64, y: &[f64; N_STATES]) -> [f64; N_STATES] {
    let mut o = [0.0; N_STATES];
    for i in 0..N_STATES {
        o[i] = x[i] + a * y[i];
    }
    o
}

/// Evaluates the equations of motion with a given thrust (used by trim, where thrust is
/// an unknown, and by [`Airframe::evaluate`]).
#[inline]
pub(crate) fn evaluate_with_thrust(
    ac: &Aircraft,
    x: &State,
    de_rad: f64,
    thrust_n: f64,
) -> Evaluation {
    evaluate_core(
        ac,
        x,
        de_rad,
        thrust_n,
        ac.propulsion.thrust_angle_rad.sin_cos(),
    )
}

/// The equations of motion as written in the module docs, with libm's `sin_cos` and `pow`
/// (trim's residual and [`Airframe::evaluate_libm`]).
#[inline]
fn evaluate_core(
    ac: &Aircraft,
    x: &State,
    de_rad: f64,
    thrust_n: f64,
    (sin_e, cos_e): (f64, f64),
) -> Evaluation {
    let m = ac.mass.mass_kg;
    let s = ac.geometry.wing_area_m2;
    let c = ac.geometry.mean_chord_m;
    let a = &ac.aero;
    let v = x.airspeed_mps;
    let alpha = x.alpha_rad;
    let rho = density(x.altitude_m);
    let qbar = 0.5 * rho * v * v;
    let qs = qbar * s;
    let k_hat = c / (2.0 * v);
    let q_hat = x.q_rad_s * k_hat;
    let gamma = x.theta_rad - alpha;
    let (sin_a, cos_a) = alpha.sin_cos();
    // sin/cos of alpha + eps from those of alpha and of the (constant) thrust angle
    let (sin_ae, cos_ae) = (sin_a * cos_e + cos_a * sin_e, cos_a * cos_e - sin_a * sin_e);

    let cl_static = a.cl0 + a.cl_alpha * alpha + a.cl_alpha2 * alpha * alpha + a.cl_de * de_rad;
    let cd = a.cd0 + a.cd_k * cl_static * cl_static;
    let drag = qs * cd;
    let cl_no_ad = cl_static + a.cl_q * q_hat;
    // m V alphadot (1 + qS cl_ad k_hat / (m V)) = -T sin - qS cl_no_ad + m g cos(gamma) + m V q
    let (sin_g, cos_g) = gamma.sin_cos();
    let rhs = -thrust_n * sin_ae - qs * cl_no_ad + m * G0_MPS2 * cos_g + m * v * x.q_rad_s;
    let alphadot = rhs / (m * v + qs * a.cl_alphadot * k_hat);
    let ad_hat = alphadot * k_hat;
    let lift = qs * (cl_no_ad + a.cl_alphadot * ad_hat);
    let cm = a.cm0
        + a.cm_alpha * alpha
        + a.cm_alpha2 * alpha * alpha
        + a.cm_q * q_hat
        + a.cm_alphadot * ad_hat
        + a.cm_de * de_rad;
    let qdot = (qs * c * cm + thrust_n * ac.propulsion.thrust_offset_m) / ac.mass.iyy_kg_m2;
    let vdot = (thrust_n * cos_ae - drag) / m - G0_MPS2 * sin_g;
    let ax = (thrust_n * cos_e - drag * cos_a + lift * sin_a) / m;
    let az = (-thrust_n * sin_e - drag * sin_a - lift * cos_a) / m;
    let axk = (thrust_n * cos_ae - drag) / m;
    Evaluation {
        xdot: [vdot, alphadot, qdot, x.q_rad_s, v * sin_g],
        ax_mps2: ax,
        az_mps2: az,
        axk_mps2: axk,
        thrust_n,
        qbar_pa: qbar,
    }
}
