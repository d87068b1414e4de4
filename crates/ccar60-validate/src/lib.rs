//! # ccar60-validate: objective tests of an identified longitudinal model
//!
//! Section 5 of Zhao et al. (2013): before an identified model is used it must pass the
//! objective tests of the flight-simulator rules, CCAR-60 (China), harmonised with FAA
//! 14 CFR Part 60 Appendix A Table A2A: test 2.c.9 (phugoid: period +-10 %, time to half or
//! double amplitude +-10 % OR damping ratio +-0.02) and test 2.c.10 (short period: pitch
//! angle +-1.5 deg OR pitch rate +-2 deg/s, normal acceleration +-0.10 g). The reference and
//! the model are driven with the same elevator deflection history, the flight-control law
//! cut off.
//!
//! - [`fit_damped_sinusoid`]: the one estimator of period, damping ratio and time to half or
//!   double amplitude, used for both time histories (variable projection, QR by faer).
//! - [`ToleranceSet`]: tolerances as data (`configs/tolerances/*.toml`).
//! - [`validate_against_airframe`] (virtual flight test against the nonlinear airframe),
//!   [`validate_against_record`] (proof of match against a measured record) and [`compare`]
//!   (two sets of responses to a [`TestPlan`]); for many models against one reference (a
//!   campaign), [`TestResponses::with_phugoid_fit`] prepares the reference once and
//!   [`sample_models`] / [`validate_against_responses_sampled`] compute the models' phugoid
//!   samples four at a time.
//! - [`Validation`]: the Table 2 rows ([`Check`]), overlays for plots ([`Trace`]),
//!   per-channel statistics ([`ChannelStats`]), rendered by
//!   [`Validation::render_text`] / [`Validation::render_markdown`] or serialised with serde
//!   (cargo feature `serde`, off by default; it also derives `Deserialize` on the tolerances).
//!
//! This crate takes a model, never an estimator: identify first, then hand the
//! [`aero_model::LinearModel`] over.
//!
//! ```
//! use aero_model::{linearise, research_airliner, trim, TrimCondition};
//! use ccar60_validate::{validate_against_airframe, TestPlan, ToleranceSet};
//!
//! let t = aero_model::research_trim()?;
//! let model = linearise(&t)?; // in practice: the identified model
//! let plan = TestPlan { dt_s: 0.05, ..TestPlan::default() };
//! let v = validate_against_airframe(&model, &t, &ToleranceSet::ccar60(), &plan)?;
//! assert!(v.passed);
//! assert_eq!(v.checks.len(), 6);
//! println!("{}", v.render_text());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod error;
pub mod fit;
pub mod report;
pub mod tolerance;
pub mod validate;

pub use aero_model::ModeSummary;
pub use error::ValidationError;
pub use fit::{fit_damped_sinusoid, AmplitudeChange, SinusoidFit};
pub use report::{ChannelStats, Check, PhugoidCrossCheck, Trace, Validation};
pub use tolerance::{PhugoidTolerances, RecordBands, ShortPeriodTolerances, ToleranceSet};
pub use validate::{
    compare, compare_with, sample_models, simulate_airframe_tests, simulate_model_tests,
    validate_against_airframe, validate_against_record, validate_against_responses,
    validate_against_responses_sampled, validate_against_responses_with, ElevatorInput,
    ModelSamples, Response, TestPlan, TestResponses, Traces, MAX_FIT_SAMPLES,
};
