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

/// The states of `L` lanes of a batch: `x[i][l]` is state `i` (in the order of
/// [`State::to_array`]) of lane `l`.
pub type StateLanes<const L: usize> = [[f64; L]; N_STATES];

/// [`Evaluation`]s of `L` lanes ([`Airframe::evaluate_lanes`]), field by field.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct EvaluationLanes<const L: usize> {
    /// `xdot[i][l]`: derivative `i` of lane `l`.
    pub xdot: StateLanes<L>,
    pub ax_mps2: [f64; L],
    pub az_mps2: [f64; L],
    pub axk_mps2: [f64; L],
    pub thrust_n: [f64; L],
    pub qbar_pa: [f64; L],
}

impl<const L: usize> EvaluationLanes<L> {
    fn zero() -> Self {
        EvaluationLanes {
            xdot: [[0.0; L]; N_STATES],
            ax_mps2: [0.0; L],
            az_mps2: [0.0; L],
            axk_mps2: [0.0; L],
            thrust_n: [0.0; L],
            qbar_pa: [0.0; L],
        }
    }

    /// The evaluation of lane `l` (panics when `l >= L`).
    #[inline]
    pub fn lane(&self, l: usize) -> Evaluation {
        Evaluation {
            xdot: self.xdot.map(|d| d[l]),
            ax_mps2: self.ax_mps2[l],
            az_mps2: self.az_mps2[l],
            axk_mps2: self.axk_mps2[l],
            thrust_n: self.thrust_n[l],
            qbar_pa: self.qbar_pa[l],
        }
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

    /// [`ThrustPower::apply`] of each lane (one match for all of them).
    #[inline(always)]
    fn apply_lanes<const L: usize>(self, r: [f64; L]) -> [f64; L] {
        match self {
            ThrustPower::Zero => [1.0; L],
            ThrustPower::One => r,
            ThrustPower::Two => r.map(|r| r * r),
            ThrustPower::MinusOne => r.map(|r| 1.0 / r),
            ThrustPower::Int(i) => r.map(|r| r.powi(i)),
            ThrustPower::Real(n) => r.map(|r| r.powf(n)),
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
    /// left zero (not computed). The one-lane case of [`Airframe::evaluate_lanes`], so a lane of
    /// a batch is bit for bit this evaluation.
    #[inline(always)]
    fn evaluate_fast<const FULL: bool>(&self, x: &State, de_rad: f64) -> Evaluation {
        let x = x.to_array().map(|v| [v]);
        self.evaluate_lanes_impl::<FULL, 1>(&x, &[de_rad]).lane(0)
    }

    /// [`Airframe::evaluate`] of `L` states at once (`x[i][l]`: state `i` of lane `l`, in the
    /// order of [`State::to_array`]), for a batch of simulations of the same airframe: the
    /// same operations lane by lane, so each lane's result is bit for bit that of
    /// [`Airframe::evaluate`] of its state. The lanes are written over arrays so that the
    /// compiler runs them in vector instructions; a simulation step is a chain of dependent
    /// evaluations (RK4), so lanes run side by side for about the time of one (issue 19).
    ///
    /// ```
    /// use aero_model::research_trim;
    /// let t = research_trim()?;
    /// let a = t.state;
    /// let mut b = t.state;
    /// b.alpha_rad += 0.01;
    /// let x = [0, 1, 2, 3, 4].map(|i| [a.to_array()[i], b.to_array()[i]]);
    /// let e = t.airframe.evaluate_lanes(&x, &[t.elevator_rad; 2]);
    /// assert_eq!(e.lane(0), t.airframe.evaluate(&a, t.elevator_rad));
    /// assert_eq!(e.lane(1), t.airframe.evaluate(&b, t.elevator_rad));
    /// # Ok::<(), aero_model::AeroError>(())
    /// ```
    #[inline]
    pub fn evaluate_lanes<const L: usize>(
        &self,
        x: &StateLanes<L>,
        de_rad: &[f64; L],
    ) -> EvaluationLanes<L> {
        self.evaluate_lanes_impl::<true, L>(x, de_rad)
    }

    /// The state derivatives of [`Airframe::evaluate_lanes`] (what an RK4 stage needs):
    /// lane by lane, bit for bit [`Airframe::derivative`].
    #[inline]
    pub fn derivative_lanes<const L: usize>(
        &self,
        x: &StateLanes<L>,
        de_rad: &[f64; L],
    ) -> StateLanes<L> {
        self.evaluate_lanes_impl::<false, L>(x, de_rad).xdot
    }

    /// The equations of the module docs for `L` lanes (see [`Airframe::evaluate`] for the
    /// fast forms of the transcendental functions and the hoisted constants).
    #[inline(always)]
    fn evaluate_lanes_impl<const FULL: bool, const L: usize>(
        &self,
        x: &StateLanes<L>,
        de_rad: &[f64; L],
    ) -> EvaluationLanes<L> {
        let h = &self.hoisted;
        let a = &self.aircraft.aero;
        let [v, alpha, q, theta, altitude] = x;
        let mut r = [0.0; L];
        for l in 0..L {
            r[l] = (v[l] * h.inv_v_trim).max(1e-6);
        }
        let power = self.thrust_power.apply_lanes(r);
        let (sin_e, cos_e) = self.thrust_angle_sin_cos;
        let rho = fastmath::density_lanes(*altitude);
        let (sin_a, cos_a) = fastmath::sin_cos_lanes(*alpha);
        let mut gamma = [0.0; L];
        for l in 0..L {
            gamma[l] = theta[l] - alpha[l];
        }
        let (sin_g, cos_g) = fastmath::sin_cos_lanes(gamma);
        let mut e = EvaluationLanes::<L>::zero();
        for l in 0..L {
            let (v, alpha, q, de_rad) = (v[l], alpha[l], q[l], de_rad[l]);
            let (sin_a, cos_a, sin_g, cos_g) = (sin_a[l], cos_a[l], sin_g[l], cos_g[l]);
            let thrust_n = self.thrust.thrust_trim_n * power[l];
            let qbar = 0.5 * rho[l] * v * v;
            let qs = qbar * h.s;
            let k_hat = h.half_c * (1.0 / v);
            let q_hat = q * k_hat;
            let (sin_ae, cos_ae) = (sin_a * cos_e + cos_a * sin_e, cos_a * cos_e - sin_a * sin_e);
            let cl_static =
                a.cl0 + a.cl_alpha * alpha + a.cl_alpha2 * alpha * alpha + a.cl_de * de_rad;
            let cd = a.cd0 + a.cd_k * cl_static * cl_static;
            let drag = qs * cd;
            let cl_no_ad = cl_static + a.cl_q * q_hat;
            let rhs = -thrust_n * sin_ae - qs * cl_no_ad + h.mg * cos_g + h.m * v * q;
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
            if FULL {
                let lift = qs * (cl_no_ad + a.cl_alphadot * ad_hat);
                e.ax_mps2[l] = (thrust_n * cos_e - drag * cos_a + lift * sin_a) * h.inv_m;
                e.az_mps2[l] = (-thrust_n * sin_e - drag * sin_a - lift * cos_a) * h.inv_m;
                e.axk_mps2[l] = axk;
            }
            e.xdot[0][l] = vdot;
            e.xdot[1][l] = alphadot;
            e.xdot[2][l] = qdot;
            e.xdot[3][l] = q;
            e.xdot[4][l] = v * sin_g;
            e.thrust_n[l] = thrust_n;
            e.qbar_pa[l] = qbar;
        }
        e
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
    /// The one-lane case of [`Airframe::rk4_step_from_lanes`].
    #[inline]
    pub fn rk4_step_from(&self, x: &State, de_rad: f64, dt_s: f64, k1: &[f64; N_STATES]) -> State {
        let x0 = x.to_array().map(|v| [v]);
        let k1 = k1.map(|v| [v]);
        State::from_array(
            self.rk4_step_from_lanes(&x0, &[de_rad], dt_s, &k1)
                .map(|v| v[0]),
        )
    }

    /// [`Airframe::rk4_step_from`] of `L` lanes at once (see [`Airframe::evaluate_lanes`]):
    /// lane by lane, bit for bit the one-lane step.
    #[inline]
    pub fn rk4_step_from_lanes<const L: usize>(
        &self,
        x0: &StateLanes<L>,
        de_rad: &[f64; L],
        dt_s: f64,
        k1: &StateLanes<L>,
    ) -> StateLanes<L> {
        let k2 = self.derivative_lanes(&axpy(x0, 0.5 * dt_s, k1), de_rad);
        let k3 = self.derivative_lanes(&axpy(x0, 0.5 * dt_s, &k2), de_rad);
        let k4 = self.derivative_lanes(&axpy(x0, dt_s, &k3), de_rad);
        let mut out = [[0.0; L]; N_STATES];
        for i in 0..N_STATES {
            for l in 0..L {
                out[i][l] =
                    x0[i][l] + dt_s / 6.0 * (k1[i][l] + 2.0 * k2[i][l] + 2.0 * k3[i][l] + k4[i][l]);
            }
        }
        out
    }
}

#[inline(always)]
fn axpy<const L: usize>(x: &StateLanes<L>, a: f64, y: &StateLanes<L>) -> StateLanes<L> {
    let mut o = [[0.0; L]; N_STATES];
    for i in 0..N_STATES {
        for l in 0..L {
            o[i][l] = x[i][l] + a * y[i][l];
        }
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
