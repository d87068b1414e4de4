//! A manoeuvre as an [`aero_model::FlightRecord`], the form the objective tests of
//! `ccar60-validate` read a measured flight in.
//!
//! The load factor is the body-axis specific force along -z in g: `nz = -az / g0`. Channels
//! the manoeuvre does not have are zero, except those the tests need (alpha, q, elevator).

use crate::{IdentError, Manoeuvre, Signal};
use aero_model::{FlightRecord, G0_MPS2};

impl Manoeuvre {
    /// The manoeuvre as a flight record: alpha, q and the elevator are required (an error
    /// naming the missing one), the other channels are zero where absent, and the loaded
    /// elevator is the measured deflection (a flight record has no other).
    pub fn to_flight_record(&self) -> Result<FlightRecord, IdentError> {
        let n = self.len();
        let get = |s: Signal| self.signal(s).map(|v| v.to_vec());
        let need = |s: Signal, what: &str| {
            get(s).ok_or_else(|| {
                IdentError::Spec(format!(
                    "{}: the record needs a `{what}` signal for validation",
                    self.name
                ))
            })
        };
        let alpha = need(Signal::Alpha, "alpha")?;
        let q = need(Signal::Q, "q")?;
        let de = need(Signal::Elevator, "elevator")?;
        let zeros = vec![0.0; n];
        let or_zero = |s: Signal| get(s).unwrap_or_else(|| zeros.clone());
        let az = or_zero(Signal::Az);
        Ok(FlightRecord {
            t_s: self.t_s.clone(),
            airspeed_mps: or_zero(Signal::Airspeed),
            nz_g: az.iter().map(|a| -a / G0_MPS2).collect(),
            alpha_rad: alpha,
            q_rad_s: q,
            theta_rad: or_zero(Signal::Theta),
            altitude_m: or_zero(Signal::Altitude),
            ax_mps2: or_zero(Signal::Ax),
            az_mps2: az,
            axk_mps2: or_zero(Signal::Axk),
            de_loaded_rad: de.clone(),
            de_rad: de,
            qdot_rad_s2: or_zero(Signal::Qdot),
            alphadot_rad_s: or_zero(Signal::Alphadot),
        })
    }
}
