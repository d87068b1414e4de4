//! Closed-loop simulation: the virtual flight test.
//!
//! Each sample `k`: the sensors read the state (with the deflection `de_k` the actuator holds
//! over the step), noise is added, the law computes its command from the *measured*
//! deviations (so sensor noise reaches the elevator, as in flight), the loaded excitation is
//! added to that command, the actuator advances to `de_{k+1}`, and the airframe is integrated
//! over `[t_k, t_k+1)` by RK4 with `de_k` held.

use crate::actuator::Actuator;
use crate::error::FcsError;
use crate::law::{ControlLaw, Feedback, LawState};
use aero_model::{check_state, sample_from, FlightRecord, NoiseModel, NoiseSource, Trim};

/// The result of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopRun {
    /// What the sensors recorded (noise added; equals `truth` without noise).
    pub measured: FlightRecord,
    /// The noise-free time history of the same flight.
    pub truth: FlightRecord,
    /// Samples on which the actuator's rate limit was active.
    pub rate_limited_steps: usize,
    /// Samples on which the actuator's position limit was active.
    pub position_limited_steps: usize,
}

/// Simulates the trimmed airframe under `law` with `loaded_rad[k]` (deviation, rad) added to
/// the elevator command at sample `k`; `noise` is applied to the sensors.
///
/// ```
/// use aero_model::{research_trim, NoiseModel};
/// use fcs_law::{simulate_closed_loop, ControlLaw, FbwGains};
///
/// let t = research_trim()?;
/// // nothing loaded: the law holds the trim
/// let run = simulate_closed_loop(&t, &ControlLaw::Fbw(FbwGains::default()), &[0.0; 200], 0.01, &NoiseModel::none())?;
/// assert_eq!(run.truth.len(), 200);
/// assert!(run.truth.alpha_rad.iter().all(|a| (a - t.state.alpha_rad).abs() < 1e-6));
/// assert_eq!(run.rate_limited_steps + run.position_limited_steps, 0);
/// # Ok::<(), fcs_law::FcsError>(())
/// ```
pub fn simulate_closed_loop(
    trim: &Trim,
    law: &ControlLaw,
    loaded_rad: &[f64],
    dt_s: f64,
    noise: &NoiseModel,
) -> Result<ClosedLoopRun, FcsError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(FcsError::InvalidStep(dt_s));
    }
    law.validate()?;
    let airframe = &trim.airframe;
    let de_trim = trim.elevator_rad;
    let alpha_trim = trim.state.alpha_rad;
    let nz_trim = trim.nz_g();
    let mut actuator = Actuator::new(airframe.aircraft.actuator, de_trim, dt_s);
    let mut sensors = NoiseSource::new(*noise);
    let mut law_state = LawState::default();
    let n = loaded_rad.len();
    let mut measured = FlightRecord::with_capacity(n);
    let mut truth = FlightRecord::with_capacity(n);
    let rate_hz = 1.0 / dt_s;
    let mut x = trim.state;
    for (k, &loaded) in loaded_rad.iter().enumerate() {
        let t = k as f64 / rate_hz;
        check_state(t, &x)?;
        let de = actuator.position_rad();
        let e = airframe.evaluate(&x, de);
        let s_true = sample_from(t, &x, de, loaded, &e);
        let s_meas = sensors.measure(&s_true);
        truth.push(&s_true);
        measured.push(&s_meas);
        let fb = Feedback {
            dalpha_rad: s_meas.alpha_rad - alpha_trim,
            q_rad_s: s_meas.q_rad_s,
            dnz_g: s_meas.nz_g - nz_trim,
        };
        let cmd = de_trim + law.command(&mut law_state, &fb, 0.0, dt_s) + loaded;
        actuator.step(cmd);
        x = airframe.rk4_step_from(&x, de, dt_s, &e.xdot);
    }
    Ok(ClosedLoopRun {
        measured,
        truth,
        rate_limited_steps: actuator.rate_limited_steps,
        position_limited_steps: actuator.position_limited_steps,
    })
}
