//! Open-loop simulation of the nonlinear model: fixed-step RK4, zero-order-hold elevator.

use crate::dynamics::{Airframe, Evaluation, State};
use crate::error::AeroError;
use crate::record::{FlightRecord, Sample, SampleBlock};
use crate::sensors::NoiseSource;

/// The sample of the record at state `x` with elevator `de` (truth, no noise).
#[inline]
pub fn sample_at(
    airframe: &Airframe,
    t_s: f64,
    x: &State,
    de_rad: f64,
    de_loaded_rad: f64,
) -> Sample {
    sample_from(t_s, x, de_rad, de_loaded_rad, &airframe.evaluate(x, de_rad))
}

/// The sample of the record at state `x` from its evaluation `e` (truth, no noise).
#[inline]
pub fn sample_from(t_s: f64, x: &State, de_rad: f64, de_loaded_rad: f64, e: &Evaluation) -> Sample {
    Sample {
        t_s,
        airspeed_mps: x.airspeed_mps,
        alpha_rad: x.alpha_rad,
        q_rad_s: x.q_rad_s,
        theta_rad: x.theta_rad,
        altitude_m: x.altitude_m,
        ax_mps2: e.ax_mps2,
        az_mps2: e.az_mps2,
        axk_mps2: e.axk_mps2,
        nz_g: e.nz_g(),
        de_rad,
        de_loaded_rad,
        qdot_rad_s2: e.xdot[2],
        alphadot_rad_s: e.xdot[1],
    }
}

/// Checks that the state stays in the model's range.
#[inline]
pub fn check_state(t_s: f64, x: &State) -> Result<(), AeroError> {
    if !x.is_finite() {
        return Err(AeroError::Diverged {
            t_s,
            reason: "non-finite state".into(),
        });
    }
    if x.airspeed_mps < 1.0 {
        return Err(AeroError::Diverged {
            t_s,
            reason: format!("airspeed fell to {:.2} m/s", x.airspeed_mps),
        });
    }
    if x.alpha_rad.abs() > 1.0 {
        return Err(AeroError::Diverged {
            t_s,
            reason: format!(
                "angle of attack reached {:.1} deg",
                x.alpha_rad.to_degrees()
            ),
        });
    }
    Ok(())
}

/// Simulates `airframe` from `x0` with the absolute elevator `de_rad[k]` held over sample `k`.
/// The loaded column of the record repeats the deflection. `noise`, when given, is added to
/// the recorded measurements.
pub fn simulate_open_loop(
    airframe: &Airframe,
    x0: State,
    de_rad: &[f64],
    dt_s: f64,
    mut noise: Option<&mut NoiseSource>,
) -> Result<FlightRecord, AeroError> {
    let mut rec = FlightRecord::with_capacity(de_rad.len());
    // samples staged a block at a time (see `SampleBlock`)
    let mut block = SampleBlock::default();
    let rate_hz = 1.0 / dt_s;
    let mut x = x0;
    for (k, &de) in de_rad.iter().enumerate() {
        let t = k as f64 / rate_hz;
        check_state(t, &x)?;
        let e = airframe.evaluate(&x, de);
        let truth = sample_from(t, &x, de, de, &e);
        let s = match noise.as_deref_mut() {
            Some(n) => n.measure(&truth),
            None => truth,
        };
        block.push(&s);
        if block.is_full() {
            rec.append_block(&block);
            block.clear();
        }
        x = airframe.rk4_step_from(&x, de, dt_s, &e.xdot);
    }
    rec.append_block(&block);
    Ok(rec)
}
