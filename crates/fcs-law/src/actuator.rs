//! Elevator actuator: first-order lag with rate and position limits.

use aero_model::ActuatorData;

/// A discrete elevator actuator, stepped once per sample.
///
/// Over one sample the command is held; the unlimited first-order response
/// `x+ = x + (1 - exp(-dt/tau)) (cmd - x)` is computed exactly, then the change is clamped to
/// `rate_limit * dt` and the position to `+-position_limit` (absolute deflection).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    data: ActuatorData,
    k: f64,
    max_step: f64,
    /// Current absolute position, rad.
    position_rad: f64,
    /// Number of steps on which the rate limit was active.
    pub rate_limited_steps: usize,
    /// Number of steps on which the position limit was active.
    pub position_limited_steps: usize,
}

impl Actuator {
    /// An actuator at `position_rad` stepped at `dt_s`.
    pub fn new(data: ActuatorData, position_rad: f64, dt_s: f64) -> Self {
        Actuator {
            data,
            k: 1.0 - (-dt_s / data.time_constant_s).exp(),
            max_step: data.rate_limit_rad_s * dt_s,
            position_rad,
            rate_limited_steps: 0,
            position_limited_steps: 0,
        }
    }

    /// Current absolute position, rad.
    #[inline]
    pub fn position_rad(&self) -> f64 {
        self.position_rad
    }

    /// Advances one sample towards the absolute command `cmd_rad`; returns the new position.
    #[inline]
    pub fn step(&mut self, cmd_rad: f64) -> f64 {
        let mut delta = self.k * (cmd_rad - self.position_rad);
        if delta.abs() > self.max_step {
            delta = self.max_step.copysign(delta);
            self.rate_limited_steps += 1;
        }
        let mut p = self.position_rad + delta;
        let lim = self.data.position_limit_rad;
        if p.abs() > lim {
            p = lim.copysign(p);
            self.position_limited_steps += 1;
        }
        self.position_rad = p;
        p
    }
}
