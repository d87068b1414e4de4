//! # fcs-law: control laws, elevator actuator and the closed-loop virtual flight test
//!
//! The paper's point (Zhao et al. 2013, Sections 2-3) is that a fly-by-wire airliner's law
//! cannot be switched off in flight and that its high-gain feedback reshapes whatever
//! excitation is loaded onto the elevator. This crate provides the laws of the paper's
//! Fig. 1 (simple alpha/q feedback) and Fig. 2 (a C*-type normal-acceleration law with
//! integral action and inner q, alpha and Nz loops), open loop, an elevator actuator
//! (first-order lag, rate and position limits), and the closed-loop simulation that loads the
//! excitation onto the elevator module (added to the law's command) and records both the
//! loaded signal and the final deflection. [`simulate_closed_loop_batch`] flies several such
//! flights of one airframe and law at once (four integrated side by side), each bit for bit
//! the flight flown alone.
//!
//! ```
//! use aero_model::{research_airliner, trim, NoiseModel, TrimCondition};
//! use fcs_law::{simulate_closed_loop, ControlLaw, FbwGains};
//!
//! let t = aero_model::research_trim()?;
//! // a 2 deg, 1 s doublet loaded onto the elevator module, 10 s at 100 Hz
//! let loaded: Vec<f64> = (0..1000)
//!     .map(|k| match k { 100..=199 => 2f64.to_radians(), 200..=299 => -2f64.to_radians(), _ => 0.0 })
//!     .collect();
//! let run = simulate_closed_loop(&t, &ControlLaw::Fbw(FbwGains::default()), &loaded, 0.01, &NoiseModel::none())?;
//! assert_eq!(run.measured.len(), 1000);
//! // the feedback changes the deflection: it is not the loaded signal
//! let k = 150;
//! assert!((run.truth.de_rad[k] - t.elevator_rad - loaded[k]).abs() > 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod actuator;
pub mod error;
pub mod law;
pub mod linear;
pub mod sim;

pub use actuator::Actuator;
pub use error::FcsError;
pub use law::{ControlLaw, FbwGains, Feedback, LawState, SimpleGains, MAX_GAIN};
pub use linear::{ClosedLoopLinear, NCL};
pub use sim::{
    simulate_closed_loop, simulate_closed_loop_batch, simulate_closed_loop_batch_keeping,
    ClosedLoopRun, Truth,
};
