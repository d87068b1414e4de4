//! # ident-ls: equation-error least squares of longitudinal derivatives from flight data
//!
//! The estimation of Zhao et al. (2013, Section 3, eqs. 3-8), done as flight-test centres do it
//! (NASA SIDPAC, DLR FVSysID): for each equation, the output `z` and the regressor matrix `H`
//! are built from one or several manoeuvres (rows stacked), `z = H theta + v` is solved by QR
//! (faer, never the normal equations), and each parameter gets its ordinary standard error and
//! the one corrected for coloured residuals (Morelli 1999, SIDPAC `r_colores`), the honest one
//! on real data. Diagnostics per equation: R^2, residual RMS, the condition number of the
//! column-scaled `H`, the regressor correlation matrix and the VIFs; near-collinear regressors
//! (closed-loop data) give warnings with the numbers, exactly collinear ones an error naming them.
//!
//! * [`units`]: canonical [`Signal`]s, [`Unit`]s and their conversion to SI.
//! * [`data`]: [`Manoeuvre`] (checked, uniform time), [`read_csv`], and [`read_record`]
//!   (CSV or MAT-file by the file).
//! * [`mat`]: MATLAB Level 5 MAT-files (v5, v7 compressed; not v7.3) as records ([`mat::read_mat`]).
//! * [`lagsum`]: the FFT lag sums under the coloured-residual standard errors.
//! * [`diff`]: the smoothed differentiator for `qdot`, `alphadot`, `Vdot` ([`Differentiation`]).
//! * [`expr`]: the expression language of the open model structure ([`expr::Expr`] parsed,
//!   printed and compiled to a column [`expr::Program`]).
//! * [`solve`]: [`least_squares`] / [`least_squares_segments`] returning [`LsSolution`]; its
//!   QR solve and its statistics tail (covariance from `R^-1`, ordinary and coloured-residual
//!   standard errors, the negative-variance fallback, R^2) are shared by every estimator.
//! * [`model`]: [`EquationSpec`]s (dimensional `az/V0`, `alphadot`, `qdot`, `axk`, `vdot`, and
//!   coefficient `CZ`, `CX`, `Cm` forms), [`build_regression`] and [`estimate`].
//! * [`linear`]: [`Estimates::to_linear_model`] assembles the identified
//!   [`aero_model::LinearModel`].
//! * [`output_error`](mod@output_error): output-error maximum likelihood
//!   ([`output_error()`]), a folder by operation (problem, integration, sensitivities,
//!   Gauss-Newton, noise, state form).
//! * [`ftr`]: Fourier-transform regression; [`iv`]: instrumental variables on a signal of the
//!   manoeuvre (the loaded excitation, [`Signal::Loaded`], by default).
//! * [`quality`]: data and result checks every method runs (spikes and dropouts, time units,
//!   undetermined parameters, poor fits), as warnings.
//! * [`structure`]: model-structure determination, stepwise regression and multivariate
//!   orthogonal functions ([`structure::select`], [`structure::expand_candidates`]).
//! * [`dimension`]: the SI unit of every parameter ([`Estimates::parameter_unit`]), the
//!   output's dimension over the regressor's.
//! * [`compat`]: [`check_kinematics`], the kinematic consistency of a record (alpha-vane lever
//!   arm, rate and specific-force biases) before any derivative is estimated.
//!
//! Parameter names are the equation name, `_` and the regressor's short name (`Z_alpha`,
//! `M_q`, `M_de`, `Z_0`, `Cm_qhat`); values are SI per rad whatever the input units.
//!
//! ```
//! use ident_ls::{estimate, EquationSpec, EstimationSpec, Manoeuvre, OutputKind, Regressor, Signal};
//! use std::collections::BTreeMap;
//!
//! // A pitch equation qdot = M_alpha alpha + M_q q + M_de de + M_0, noise-free.
//! let n = 200;
//! let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.02).collect();
//! let alpha: Vec<f64> = t.iter().map(|t| 0.03 + 0.01 * (1.3 * t).sin()).collect();
//! let q: Vec<f64> = t.iter().map(|t| 0.02 * (2.1 * t).cos()).collect();
//! let de: Vec<f64> = t.iter().map(|t| 0.05 * (0.7 * t).sin() - 0.02).collect();
//! let qdot: Vec<f64> = (0..n)
//!     .map(|i| -4.0 * alpha[i] - 1.5 * q[i] - 6.0 * de[i] + 0.1)
//!     .collect();
//! let signals = BTreeMap::from([
//!     (Signal::Alpha, alpha), (Signal::Q, q), (Signal::Elevator, de), (Signal::Qdot, qdot),
//! ]);
//! let m = Manoeuvre::new("synthetic", t, signals)?;
//! let spec = EstimationSpec {
//!     equations: vec![EquationSpec {
//!         name: "M".into(),
//!         output: OutputKind::Qdot,
//!         regressors: vec![Regressor::Alpha, Regressor::Q, Regressor::Elevator, Regressor::Bias],
//!     }],
//!     airspeed_ref_mps: None,
//!     aircraft: None,
//!     differentiation: Default::default(),
//!     ..Default::default()
//! };
//! let est = estimate(&[m], &spec)?;
//! assert!((est.get("M_alpha").unwrap().estimate + 4.0).abs() < 1e-9);
//! assert!((est.get("M_de").unwrap().estimate + 6.0).abs() < 1e-9);
//! # Ok::<(), ident_ls::IdentError>(())
//! ```
#![deny(missing_docs)]

pub mod compat;
pub mod data;
pub mod diff;
pub mod dimension;
pub mod error;
pub mod expr;
pub mod ftr;
pub mod iv;
pub mod lagsum;
pub mod linear;
pub mod mat;
pub mod model;
pub mod output_error;
pub mod quality;
mod record;
pub mod scatter;
pub mod solve;
pub mod structure;
pub mod units;

/// faer, whose matrix types appear in this crate's signatures ([`least_squares`],
/// [`Regression::h`]).
pub use faer;

pub use compat::{check_kinematics, refer_alpha, KinematicCheck};
pub use data::{
    read_csv, read_csv_bytes, read_record, with_derived, ColumnSpec, Manoeuvre, MIN_SAMPLES,
    TIME_STEP_TOLERANCE,
};
pub use diff::Differentiation;
pub use dimension::{parameter_unit, Dimension};
pub use error::{IdentError, Location};
pub use linear::ReferenceCondition;
pub use model::{
    build_regression, estimate, reference_airspeed, EquationFit, EquationSpec, Estimates,
    EstimationSpec, ExprRegressor, MassGeometry, MethodSettings, NamedExpr, OutputFit, OutputKind,
    Parameter, ParameterSettings, Regression, Regressor,
};
pub use output_error::{
    estimate_output_error, output_error, InitialState, InputInterpolation, NoiseCovariance,
    OutputErrorFit, OutputErrorOptions, Sensitivities, Stabilise,
};
pub use solve::{
    least_squares, least_squares_segments, Diagnostics, LsSolution, COLLINEAR_CONDITION, MAX_LAG,
    WARN_CONDITION, WARN_VIF,
};
pub use units::{Quantity, Signal, Unit};

/// The lock of one of the crate's process-wide caches (the FFT planner, the differentiator's
/// weights and cut-offs). A panic while one was held leaves only whole entries (each is
/// stored complete), so a poisoned cache stays usable.
pub(crate) fn lock_cache<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
