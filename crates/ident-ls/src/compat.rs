//! Kinematic consistency of a longitudinal record: do alpha, q, theta, the airspeed and the
//! accelerometers obey the rigid-body kinematics together? A data-compatibility check in the
//! spirit of flight-path reconstruction (SIDPAC's and FVSysID's compatibility checks), done
//! before estimating derivatives, because an identification method silently absorbs whatever
//! the sensors get wrong into the derivatives.
//!
//! Wings level, flat earth, body-axis specific forces `f_x`, `f_z`. Three regressions, each by
//! QR with ordinary and coloured-residual standard errors ([`crate::least_squares_segments`]),
//! manoeuvres stacked:
//!
//! ```text
//! alphadot - q - f_zw / V - g cos(theta - alpha) / V = -x_alpha qdot / V + b_alpha
//! thetadot - q                                       =  b_q
//! Vdot - f_xw + g sin(theta - alpha)                 =  b_V
//! f_zw = -f_x sin(alpha) + f_z cos(alpha),   f_xw = f_x cos(alpha) + f_z sin(alpha)
//! ```
//!
//! `x_alpha` is how far ahead of the accelerometers' reference point the angle of attack is
//! sensed (a nose-boom vane ahead of the c.g. has `x_alpha > 0`; an accelerometer aft of the
//! vane gives the same signature); `b_alpha` a rate bias of the alpha equation (a bias of q or
//! of `f_z / V`); `b_q` a pitch-rate bias; `b_V` an along-track specific-force bias. The
//! derivatives `alphadot`, `thetadot`, `Vdot` come from the same smoothed differentiator the
//! estimators use; `qdot` from the record if it has one, else differentiated.
//!
//! A lever arm matters for identification: with `qdot = M_alpha alpha + M_q q + M_de de + ...`,
//! the Z derivatives identified from `alphadot` are shifted by `-(x_alpha / V0)` times their M
//! counterparts (the ATTAS records, docs/methods.md); [`refer_alpha`] moves alpha to the
//! reference point.

use crate::data::Manoeuvre;
use crate::diff::Differentiation;
use crate::error::IdentError;
use crate::solve::least_squares_segments;
use crate::units::Signal;
use faer::Mat;

/// Standard gravity, m/s^2.
const G_MPS2: f64 = 9.80665;

/// A parameter of a consistency equation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CompatParameter {
    /// `x_alpha_m`, `b_alpha_rad_s`, `b_q_rad_s` or `b_v_mps2`.
    pub name: String,
    /// Estimate, in the unit of its name.
    pub estimate: f64,
    /// Ordinary standard error.
    pub std_error: f64,
    /// Standard error corrected for coloured residuals (the one to judge significance by).
    pub std_error_colored: f64,
}

/// One kinematic equation of the check.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CompatEquation {
    /// `"alpha"`, `"theta"` or `"airspeed"`.
    pub name: String,
    /// The equation, as text.
    pub equation: String,
    /// Its parameters.
    pub parameters: Vec<CompatParameter>,
    /// RMS of the kinematic residual (left-hand side) before the fit, in the equation's unit.
    pub rms_before: f64,
    /// RMS after removing the fitted parameters.
    pub rms_after: f64,
    /// The equation's unit (`rad/s` or `m/s^2`).
    pub unit: String,
    /// Samples used.
    pub samples: usize,
}

/// The time shift of alpha against the other channels that makes the alpha equation most
/// consistent (SIDPAC `estlag`'s question), and how it compares with a lever arm.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TimeShift {
    /// How late alpha is recorded against q and the accelerometers, s (positive: alpha lags;
    /// a whole number of samples within [`MAX_TIME_SHIFT_S`]).
    pub alpha_lag_s: f64,
    /// RMS of the alpha equation's residual with that shift and a bias only, rad/s.
    pub rms_shifted: f64,
    /// RMS of the alpha equation's residual without a shift, with the lever arm and the bias
    /// (the equation's `rms_after`), rad/s.
    pub rms_lever_arm: f64,
    /// True when the shift explains the record better than a lever arm (its RMS is lower by
    /// more than 10 %).
    pub preferred: bool,
}

/// The largest time shift of alpha the check tries, s.
pub const MAX_TIME_SHIFT_S: f64 = 0.5;

/// The result of [`check_kinematics`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct KinematicCheck {
    /// The three equations (alpha, theta, airspeed).
    pub equations: Vec<CompatEquation>,
    /// The best time shift of alpha, and whether it fits better than a lever arm.
    pub time_shift: Option<TimeShift>,
    /// Findings that matter for identification, each with its numbers.
    pub warnings: Vec<String>,
}

impl KinematicCheck {
    /// The parameter `name` of any equation.
    pub fn get(&self, name: &str) -> Option<&CompatParameter> {
        self.equations
            .iter()
            .flat_map(|e| &e.parameters)
            .find(|p| p.name == name)
    }
}

/// A parameter is reported as significant beyond this many coloured standard errors.
pub const SIGNIFICANCE: f64 = 3.0;
/// Lever arms shorter than this are not reported: installations differ by that much, and the
/// differentiator alone leaves about 0.1 m on a noise-free record with step inputs.
pub const MIN_LEVER_ARM_M: f64 = 0.5;
/// Rate biases smaller than this (0.01 deg/s, a rate gyro's resolution) are not reported.
pub const MIN_RATE_BIAS_RAD_S: f64 = 0.01 * std::f64::consts::PI / 180.0;
/// Specific-force biases smaller than this (0.005 m/s^2, about 0.5 milli-g) are not reported.
pub const MIN_FORCE_BIAS_MPS2: f64 = 0.005;

/// Signal `s` of `m`, or an error saying that `purpose` needs it.
fn signal<'a>(m: &'a Manoeuvre, s: Signal, purpose: &str) -> Result<&'a [f64], IdentError> {
    m.signal(s).ok_or_else(|| {
        IdentError::Spec(format!(
            "{purpose} needs `{}` (manoeuvre `{}` has none)",
            s.name(),
            m.name
        ))
    })
}

const CHECK: &str = "the kinematic check";

/// Checks the kinematic consistency of `manoeuvres` (see the module documentation). Needs the
/// signals alpha, q, theta, airspeed, ax and az; uses qdot when given. Errors name a missing
/// signal; a record too short to differentiate, or non-finite data, is an error of the
/// differentiator or of the regression.
pub fn check_kinematics(
    manoeuvres: &[Manoeuvre],
    diff: &Differentiation,
) -> Result<KinematicCheck, IdentError> {
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to check".into()));
    }
    let n: usize = manoeuvres.iter().map(|m| m.len()).sum();
    let segments: Vec<usize> = manoeuvres.iter().map(|m| m.len()).collect();
    let (mut za, mut qv) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let (mut zt, mut zv) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for m in manoeuvres {
        let dt = m.dt_s();
        let alpha = signal(m, Signal::Alpha, CHECK)?;
        let q = signal(m, Signal::Q, CHECK)?;
        let theta = signal(m, Signal::Theta, CHECK)?;
        let v = signal(m, Signal::Airspeed, CHECK)?;
        let fx = signal(m, Signal::Ax, CHECK)?;
        let fz = signal(m, Signal::Az, CHECK)?;
        let qdot = match m.signal(Signal::Qdot) {
            Some(qd) => qd.to_vec(),
            None => diff.differentiate(q, dt)?,
        };
        let alphadot = diff.differentiate(alpha, dt)?;
        let thetadot = diff.differentiate(theta, dt)?;
        let vdot = diff.differentiate(v, dt)?;
        for k in 0..m.len() {
            let (sa, ca) = alpha[k].sin_cos();
            let f_zw = -fx[k] * sa + fz[k] * ca;
            let f_xw = fx[k] * ca + fz[k] * sa;
            let gamma = theta[k] - alpha[k];
            za.push(alphadot[k] - q[k] - f_zw / v[k] - G_MPS2 * gamma.cos() / v[k]);
            qv.push(qdot[k] / v[k]);
            zt.push(thetadot[k] - q[k]);
            zv.push(vdot[k] - f_xw + G_MPS2 * gamma.sin());
        }
    }
    let fit = |name: &str,
               equation: &str,
               unit: &str,
               z: &[f64],
               columns: &[(&str, &[f64], f64)]|
     -> Result<CompatEquation, IdentError> {
        let h = Mat::<f64>::from_fn(n, columns.len(), |i, j| columns[j].1[i]);
        let names: Vec<String> = columns.iter().map(|c| c.0.to_string()).collect();
        let sol = least_squares_segments(h.as_ref(), z, &names, &segments, name)?;
        let rms = (z.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        Ok(CompatEquation {
            name: name.into(),
            equation: equation.into(),
            parameters: columns
                .iter()
                .enumerate()
                .map(|(j, c)| CompatParameter {
                    name: c.0.into(),
                    estimate: c.2 * sol.theta[j],
                    std_error: sol.std_error[j],
                    std_error_colored: sol.std_error_colored[j],
                })
                .collect(),
            rms_before: rms,
            rms_after: sol.residual_rms,
            unit: unit.into(),
            samples: n,
        })
    };
    let ones = vec![1.0; n];
    // The lever arm enters with a minus sign: its column is qdot / V, its parameter -x.
    let alpha_eq = fit(
        "alpha",
        "alphadot - q - f_zw/V - g cos(theta - alpha)/V = -x_alpha qdot/V + b_alpha",
        "rad/s",
        &za,
        &[("x_alpha_m", &qv, -1.0), ("b_alpha_rad_s", &ones, 1.0)],
    )?;
    let theta_eq = fit(
        "theta",
        "thetadot - q = b_q",
        "rad/s",
        &zt,
        &[("b_q_rad_s", &ones, 1.0)],
    )?;
    let v_eq = fit(
        "airspeed",
        "Vdot - f_xw + g sin(theta - alpha) = b_V",
        "m/s^2",
        &zv,
        &[("b_v_mps2", &ones, 1.0)],
    )?;
    let rms_lever = alpha_eq.rms_after;
    let time_shift = alpha_time_shift(manoeuvres, diff)?.map(|(lag, rms)| TimeShift {
        alpha_lag_s: lag,
        rms_shifted: rms,
        rms_lever_arm: rms_lever,
        preferred: lag != 0.0 && rms < 0.9 * rms_lever,
    });
    let mut check = KinematicCheck {
        equations: vec![alpha_eq, theta_eq, v_eq],
        time_shift,
        warnings: Vec::new(),
    };
    if let Some(t) = check.time_shift.as_ref().filter(|t| t.preferred) {
        check.warnings.push(format!(
            "alpha is recorded {:.3} s {} q and the accelerometers: with that time shift the alpha equation's residual is {:.3e} rad/s, against {:.3e} with a lever arm; correct the time shift (a lever arm would be a wrong explanation: do not refer alpha by it)",
            t.alpha_lag_s.abs(),
            if t.alpha_lag_s > 0.0 { "later than" } else { "earlier than" },
            t.rms_shifted,
            t.rms_lever_arm
        ));
    }
    let shift_preferred = check.time_shift.as_ref().is_some_and(|t| t.preferred);
    let significant = |p: &CompatParameter| p.estimate.abs() > SIGNIFICANCE * p.std_error_colored;
    if let Some(x) = check.get("x_alpha_m") {
        if significant(x) && x.estimate.abs() >= MIN_LEVER_ARM_M && !shift_preferred {
            check.warnings.push(format!(
                "alpha and the accelerometers do not refer to the same point: alpha is sensed {:.2} m {} of it (+- {:.2} m); Z derivatives from alphadot are then shifted by {:+.4} s times their M counterparts (refer alpha with `alpha_vane_ahead_m`)",
                x.estimate.abs(),
                if x.estimate > 0.0 { "ahead" } else { "aft" },
                x.std_error_colored,
                -x.estimate / mean(manoeuvres, Signal::Airspeed),
            ));
        }
    }
    // Each equation's offset, and the sensor bias that would give it: the estimates are the
    // left-hand side's mean, so a sensor reading `+b` too high shows as `-b`.
    let deg = 1f64.to_degrees();
    let v0 = mean(manoeuvres, Signal::Airspeed);
    if let Some(p) = check.get("b_q_rad_s") {
        if significant(p) && p.estimate.abs() >= MIN_RATE_BIAS_RAD_S {
            check.warnings.push(format!(
                "pitch-rate bias: q reads {:+.4} deg/s against thetadot (+- {:.4}); a bias regressor in each equation absorbs it",
                -deg * p.estimate,
                deg * p.std_error_colored
            ));
        }
    }
    if let Some(p) = check.get("b_alpha_rad_s") {
        if significant(p) && p.estimate.abs() >= MIN_RATE_BIAS_RAD_S {
            check.warnings.push(format!(
                "alpha-equation offset {:+.4} deg/s (+- {:.4}): what q reading {:+.4} deg/s too high, or a_z {:+.4} m/s^2, would give; a bias regressor absorbs it",
                deg * p.estimate,
                deg * p.std_error_colored,
                -deg * p.estimate,
                -v0 * p.estimate
            ));
        }
    }
    if let Some(p) = check.get("b_v_mps2") {
        if significant(p) && p.estimate.abs() >= MIN_FORCE_BIAS_MPS2 {
            check.warnings.push(format!(
                "along-track specific-force bias: f_xw reads {:+.4} m/s^2 against Vdot + g sin(gamma) (+- {:.4}); a bias regressor absorbs it",
                -p.estimate,
                p.std_error_colored
            ));
        }
    }
    Ok(check)
}

/// The alpha equation's residual RMS (bias removed, per manoeuvre) with alpha shifted by `k`
/// samples, over the samples away from the ends; the best `k` within [`MAX_TIME_SHIFT_S`] as
/// `(lag_s, rms)` (`None` when the records are too short to try a shift).
fn alpha_time_shift(
    manoeuvres: &[Manoeuvre],
    diff: &Differentiation,
) -> Result<Option<(f64, f64)>, IdentError> {
    let dt = manoeuvres[0].dt_s();
    let kmax = ((MAX_TIME_SHIFT_S / dt).round() as i64).max(1);
    if manoeuvres.iter().any(|m| m.len() as i64 <= 4 * kmax + 10) {
        return Ok(None);
    }
    let mut best: Option<(i64, f64)> = None;
    for k in -kmax..=kmax {
        let (mut ss, mut count) = (0.0, 0usize);
        for m in manoeuvres {
            let n = m.len();
            let alpha = signal(m, Signal::Alpha, CHECK)?;
            let q = signal(m, Signal::Q, CHECK)?;
            let theta = signal(m, Signal::Theta, CHECK)?;
            let v = signal(m, Signal::Airspeed, CHECK)?;
            let fx = signal(m, Signal::Ax, CHECK)?;
            let fz = signal(m, Signal::Az, CHECK)?;
            // alpha recorded k samples late: the true alpha at i is the recorded one at i + k.
            let shifted: Vec<f64> = (0..n as i64)
                .map(|i| alpha[(i + k).clamp(0, n as i64 - 1) as usize])
                .collect();
            let ad = diff.differentiate(&shifted, m.dt_s())?;
            let lo = (kmax + 5) as usize;
            let hi = n - lo;
            let z: Vec<f64> = (lo..hi)
                .map(|i| {
                    let (sa, ca) = shifted[i].sin_cos();
                    let f_zw = -fx[i] * sa + fz[i] * ca;
                    let gamma = theta[i] - shifted[i];
                    ad[i] - q[i] - f_zw / v[i] - G_MPS2 * gamma.cos() / v[i]
                })
                .collect();
            let mean = z.iter().sum::<f64>() / z.len() as f64;
            ss += z.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>();
            count += z.len();
        }
        let rms = (ss / count as f64).sqrt();
        if best.is_none_or(|(_, r)| rms < r) {
            best = Some((k, rms));
        }
    }
    Ok(best.map(|(k, rms)| (k as f64 * dt, rms)))
}

/// The manoeuvre with its angle of attack referred from a vane `vane_ahead_m` ahead of the
/// reference point (the c.g., or the accelerometers' point) to that point:
/// `alpha_ref = alpha_vane + x q / V`, the kinematic correction of a rigid body in pitch (the
/// flow at the vane turns by `x q / V`). Needs alpha, q and the airspeed; every other signal is
/// kept. `x` must be finite and within 100 m; [`check_kinematics`] measures it.
pub fn refer_alpha(m: &Manoeuvre, vane_ahead_m: f64) -> Result<Manoeuvre, IdentError> {
    if !(vane_ahead_m.is_finite() && vane_ahead_m.abs() <= 100.0) {
        return Err(IdentError::Spec(format!(
            "the alpha vane position {vane_ahead_m} m must be finite and within +-100 m"
        )));
    }
    const REFER: &str = "referring alpha from its vane";
    let q = signal(m, Signal::Q, REFER)?;
    let v = signal(m, Signal::Airspeed, REFER)?;
    let alpha: Vec<f64> = signal(m, Signal::Alpha, REFER)?
        .iter()
        .zip(q.iter().zip(v))
        .map(|(a, (q, v))| a + vane_ahead_m * q / v)
        .collect();
    let mut signals = m.signals.clone();
    signals.insert(Signal::Alpha, alpha);
    Manoeuvre::new(m.name.clone(), m.t_s.clone(), signals)
}

fn mean(manoeuvres: &[Manoeuvre], s: Signal) -> f64 {
    let (sum, n) = manoeuvres
        .iter()
        .filter_map(|m| m.signal(s))
        .fold((0.0, 0usize), |(a, n), v| {
            (a + v.iter().sum::<f64>(), n + v.len())
        });
    sum / n.max(1) as f64
}
