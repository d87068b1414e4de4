//! # aero-model: the nonlinear longitudinal airframe of aeroid
//!
//! A flat-earth, rigid-body longitudinal model (states airspeed, angle of attack, pitch rate,
//! pitch attitude, altitude) with an ISA atmosphere, polynomial aerodynamics in angle of
//! attack with pitch-rate, alphadot and elevator terms, and a fixed-throttle thrust law.
//! On top of it: trim, linearisation by central differences to the linear model of
//! Zhao et al. (2013, eqs. 1-5), short-period/phugoid mode extraction, fixed-step RK4
//! simulation with zero-order-hold inputs, exact discretisation of the linear model, and
//! seeded Gaussian sensor noise.
//!
//! Everything is SI and radians. This crate knows nothing of files, control laws or plots.
//! The cargo feature `serde` (off by default) derives `serde::Serialize` on [`ModeSummary`].
//!
//! ```
//! use aero_model::{research_airliner, trim, linearise, modes, TrimCondition};
//!
//! let aircraft = research_airliner();
//! let t = trim(&aircraft, TrimCondition { airspeed_mps: 68.0, altitude_m: 1000.0, flight_path_rad: 0.0 })?;
//! let lin = linearise(&t)?;
//! let d = lin.derivatives();
//! assert!(d.m_alpha < 0.0 && d.m_de < 0.0);
//! let m = modes(&lin.a)?;
//! assert!(m.short_period.omega_rad_s > m.phugoid.omega_rad_s);
//! # Ok::<(), aero_model::AeroError>(())
//! ```
#![deny(missing_docs)]

pub mod aircraft;
pub mod atmosphere;
pub mod dynamics;
pub mod error;
pub mod fastmath;
pub mod linear;
pub mod matrix;
pub mod modes;
pub mod record;
pub mod sensors;
pub mod simulate;
pub mod trim;
mod ziggurat;

pub use aircraft::{
    ActuatorData, AeroCoefficients, Aircraft, Geometry, Limits, MassProperties, Propulsion,
};
pub use atmosphere::{density, isa, Atmosphere, G0_MPS2};
pub use dynamics::{Airframe, Evaluation, EvaluationLanes, State, StateLanes, ThrustSetting};
pub use error::AeroError;
pub use linear::{
    linearise, Derivatives, DiscreteLanes, DiscreteModel, LinearModel, LinearResponse, Output, NX,
    NY,
};
pub use matrix::expm;
pub use modes::{modes, LongitudinalModes, Mode, ModeSummary};
pub use record::{FlightRecord, Sample, SampleBlock, N_FIELDS, SAMPLE_BLOCK};
pub use sensors::{Channel, NoiseModel, NoiseSource};
pub use simulate::{check_state, sample_at, sample_from, simulate_open_loop};
pub use trim::{trim, Trim, TrimCondition};

/// The default trim condition of the research airliner's campaigns (68 m/s, about the airspeed
/// of the paper's Fig. 10; 1000 m ISA; level), as in `configs/campaigns/table1.toml` (the CLI's
/// tests check that the two agree).
pub const RESEARCH_CONDITION: TrimCondition = TrimCondition {
    airspeed_mps: 68.0,
    altitude_m: 1000.0,
    flight_path_rad: 0.0,
};

/// The research airliner trimmed at [`RESEARCH_CONDITION`].
pub fn research_trim() -> Result<Trim, AeroError> {
    trim(&research_airliner(), RESEARCH_CONDITION)
}

/// The research airliner of the paper, with the same values as
/// `configs/aircraft/research-airliner.toml` (the CLI's tests check that the two agree).
/// Its derivation is in `docs/research-airliner.md`.
pub fn research_airliner() -> Aircraft {
    Aircraft {
        name: "research airliner (relaxed static stability, FBW)".into(),
        mass: MassProperties {
            mass_kg: 45_000.0,
            iyy_kg_m2: 5.0e6,
        },
        geometry: Geometry {
            wing_area_m2: 122.6,
            mean_chord_m: 4.19,
        },
        aero: AeroCoefficients {
            cl0: 1.0,
            cl_alpha: 4.6,
            cl_alpha2: -2.0,
            cl_q: 5.0,
            cl_alphadot: 1.5,
            cl_de: 0.19,
            cd0: 0.06,
            cd_k: 0.045,
            cm0: 0.09,
            cm_alpha: -0.437,
            cm_alpha2: -0.5,
            cm_q: -37.5,
            cm_alphadot: -8.0,
            cm_de: -1.02,
        },
        propulsion: Propulsion {
            thrust_angle_rad: 2f64.to_radians(),
            thrust_speed_exponent: -1.0,
            thrust_offset_m: -0.8,
        },
        actuator: ActuatorData {
            time_constant_s: 0.05,
            rate_limit_rad_s: 60f64.to_radians(),
            position_limit_rad: 30f64.to_radians(),
        },
        limits: Limits {
            alpha_max_rad: 14f64.to_radians(),
        },
    }
}
