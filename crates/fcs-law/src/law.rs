//! The longitudinal control laws: open loop, the simple law of the paper's Fig. 1, and the
//! fly-by-wire normal-acceleration (C*-type) law of Fig. 2.
//!
//! Sign convention: elevator positive trailing edge down (nose-down moment). All feedbacks
//! use deviations from trim; the law's output is an elevator command deviation that is added
//! to the trim deflection, together with the loaded excitation.
//!
//! FBW law (Fig. 2), with `C* = dNz + K_q1 q` and pilot normal-acceleration command `nz_cmd`:
//! ```text
//! de_cmd = -FN nz_cmd + K_q q + K_alpha dalpha + K_Nz dNz + K_Nz1 * integral(C* - nz_cmd) dt + loaded
//! ```

use crate::error::FcsError;

/// Largest accepted control-law gain, in the gain's SI unit (rad/rad, rad/(rad/s), rad/g,
/// g/(rad/s)): 100 rad of elevator per rad of angle of attack (or per g) is already far
/// beyond any elevator's travel, so a larger gain is a typo or a unit mistake. The defaults
/// are at most 6 (`FbwGains::default`).
pub const MAX_GAIN: f64 = 100.0;

/// Gains of the simple law of Fig. 1 (angle of attack and pitch rate feedback).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimpleGains {
    /// Elevator per angle of attack, rad/rad.
    pub k_alpha: f64,
    /// Elevator per pitch rate, rad/(rad/s).
    pub k_q: f64,
}

impl Default for SimpleGains {
    /// Low gains: a light augmentation that leaves a loaded signal almost unchanged (Fig. 3).
    fn default() -> Self {
        SimpleGains {
            k_alpha: 0.05,
            k_q: 0.05,
        }
    }
}

/// Gains of the fly-by-wire law of Fig. 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FbwGains {
    /// Feed-forward of the pilot's normal-acceleration command, rad/g.
    pub k_fn: f64,
    /// Integral gain on the C* error, rad/(g s).
    pub k_nz1: f64,
    /// Pitch-rate blend in C* (`C* = dNz + K_q1 q`), g/(rad/s).
    pub k_q1: f64,
    /// Pitch-rate feedback, rad/(rad/s).
    pub k_q: f64,
    /// Angle-of-attack feedback, rad/rad.
    pub k_alpha: f64,
    /// Normal-acceleration feedback, rad/g.
    pub k_nz: f64,
}

impl Default for FbwGains {
    /// High gains for the relaxed-static-stability research airliner (see
    /// `docs/research-airliner.md`): closed-loop short period well damped, a loaded 3211
    /// strongly reshaped.
    fn default() -> Self {
        FbwGains {
            k_fn: 0.3,
            k_nz1: 0.5,
            k_q1: 1.0,
            k_q: 6.0,
            k_alpha: 3.0,
            k_nz: 1.0,
        }
    }
}

/// A longitudinal control law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlLaw {
    /// No feedback: the deflection is the loaded signal.
    OpenLoop,
    /// The simple law of Fig. 1.
    Simple(SimpleGains),
    /// The fly-by-wire law of Fig. 2.
    Fbw(FbwGains),
}

impl ControlLaw {
    /// Name as campaign files spell it: `open-loop`, `simple`, `fbw`.
    pub fn name(&self) -> &'static str {
        match self {
            ControlLaw::OpenLoop => "open-loop",
            ControlLaw::Simple(_) => "simple",
            ControlLaw::Fbw(_) => "fbw",
        }
    }

    /// Checks the gains (finite, in `0..=`[`MAX_GAIN`]).
    pub fn validate(&self) -> Result<(), FcsError> {
        let check = |key: &'static str, v: f64| {
            if v.is_finite() && (0.0..=MAX_GAIN).contains(&v) {
                Ok(())
            } else {
                Err(FcsError::InvalidGain { key, value: v })
            }
        };
        match self {
            ControlLaw::OpenLoop => Ok(()),
            ControlLaw::Simple(g) => {
                check("k_alpha", g.k_alpha)?;
                check("k_q", g.k_q)
            }
            ControlLaw::Fbw(g) => {
                check("k_fn", g.k_fn)?;
                check("k_nz1", g.k_nz1)?;
                check("k_q1", g.k_q1)?;
                check("k_q", g.k_q)?;
                check("k_alpha", g.k_alpha)?;
                check("k_nz", g.k_nz)
            }
        }
    }
}

/// Measured deviations from trim that the law feeds back.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Feedback {
    /// Angle-of-attack deviation, rad.
    pub dalpha_rad: f64,
    /// Pitch rate, rad/s.
    pub q_rad_s: f64,
    /// Load-factor deviation, g.
    pub dnz_g: f64,
}

/// The law's internal state (the C* integrator).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LawState {
    /// Integral of the C* error, g s.
    pub integrator: f64,
}

impl ControlLaw {
    /// Elevator command deviation (without the loaded signal) for one sample; advances the
    /// integrator by forward Euler over `dt_s`.
    #[inline]
    pub fn command(&self, state: &mut LawState, fb: &Feedback, nz_cmd_g: f64, dt_s: f64) -> f64 {
        match self {
            ControlLaw::OpenLoop => 0.0,
            ControlLaw::Simple(g) => g.k_alpha * fb.dalpha_rad + g.k_q * fb.q_rad_s,
            ControlLaw::Fbw(g) => {
                let cstar = fb.dnz_g + g.k_q1 * fb.q_rad_s;
                let u = -g.k_fn * nz_cmd_g
                    + g.k_q * fb.q_rad_s
                    + g.k_alpha * fb.dalpha_rad
                    + g.k_nz * fb.dnz_g
                    + g.k_nz1 * state.integrator;
                state.integrator += (cstar - nz_cmd_g) * dt_s;
                u
            }
        }
    }
}
