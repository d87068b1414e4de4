//! Identification method names (`ls`, `output-error`, `ftr`, `iv`) and their dispatch.
//!
//! * `ls`: equation-error least squares ([`ident_ls::estimate`]).
//! * `output-error`: output-error maximum likelihood ([`ident_ls::output_error()`]) with the
//!   FVSysID conventions (diagonal noise covariance, RK4 with the step-averaged input at
//!   mid-step, analytic sensitivities, initial state from the first measured sample).
//!   Manoeuvres that are contiguous in time (each starting one sample after the previous
//!   one ends, as a record split into files) are joined into one record started once;
//!   otherwise each is its own record.
//!   A model beyond the linear one (`[[state]]` equations, observations, expressions, fixed
//!   parameters, bounds: [`needs_nonlinear`]) runs the nonlinear output error
//!   ([`ident_ls::output_error::nonlinear::estimate_nonlinear`]).
//! * `ftr`: Fourier-transform regression ([`ident_ls::ftr::estimate_ftr`]; the excited band,
//!   or `[ftr] band_rad_s`).
//! * `filter-error`: filter error ([`ident_ls::output_error::filter_error::filter_error`]):
//!   output error with process noise (turbulence), a steady-state Kalman filter inside the
//!   maximum-likelihood cost, the process-noise distribution estimated (FVSysID `ml_fem`); the
//!   linear model only, accelerometer equations in state form as for output error.
//! * `iv`: instrumental variables ([`ident_ls::iv::estimate_iv`]) on the signals of
//!   `[iv] instruments`, else the loaded excitation (signal [`ident_ls::Signal::Loaded`],
//!   which one campaign manoeuvre carries).

use ident_ls::{Estimates, EstimationSpec, Manoeuvre};
use std::fmt;
use std::str::FromStr;

/// An identification method, with its name in files and on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
#[non_exhaustive]
pub enum Method {
    /// `ls`: equation-error least squares.
    #[default]
    Ls,
    /// `output-error`: output-error maximum likelihood.
    OutputError,
    /// `ftr`: Fourier-transform regression.
    Ftr,
    /// `iv`: instrumental variables.
    Iv,
    /// `filter-error`: filter error (process noise), a steady-state Kalman filter inside the
    /// maximum-likelihood cost.
    FilterError,
}

impl Method {
    /// Every method, in the order the reports list them.
    pub const ALL: [Method; 5] = [
        Method::Ls,
        Method::OutputError,
        Method::Ftr,
        Method::Iv,
        Method::FilterError,
    ];

    /// The name in files and on the command line (`ls`, `output-error`, `ftr`, `iv`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Ls => "ls",
            Method::OutputError => "output-error",
            Method::Ftr => "ftr",
            Method::Iv => "iv",
            Method::FilterError => "filter-error",
        }
    }

    /// A one-line description (for report headers).
    pub fn describe(self) -> &'static str {
        match self {
            Method::Ls => "equation-error least squares",
            Method::OutputError => "output-error maximum likelihood",
            Method::Ftr => "Fourier-transform regression",
            Method::Iv => "instrumental variables with the loaded excitation",
            Method::FilterError => "filter error (process noise: steady-state Kalman filter)",
        }
    }

    /// Parses a method name; the error text lists the known ones.
    pub fn parse(name: &str) -> Result<Method, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
                format!(
                    "unknown identification method `{name}`{} (methods: {})",
                    crate::tomlutil::hint(name, names.iter().copied()),
                    names.join(", ")
                )
            })
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Method::parse(s)
    }
}

impl serde::Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The output-error options `estimate` uses for `manoeuvres` and `spec` (its
/// `[output_error]` stabilisation).
pub fn output_error_options(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> ident_ls::OutputErrorOptions {
    ident_ls::OutputErrorOptions {
        join_manoeuvres: ident_ls::output_error::contiguous(manoeuvres),
        stabilise: spec.settings.stabilise,
        feedback_gain_per_s: spec.settings.feedback_gain_per_s,
        ..Default::default()
    }
}

/// True when output error needs the nonlinear engine: `[[state]]` equations, observations,
/// matched outputs, expression regressors or outputs, derived signals, fixed parameters,
/// bounds or estimated initial states (the linear engine takes today's closed model only).
pub fn needs_nonlinear(spec: &EstimationSpec) -> bool {
    !spec.is_canonical()
        || !spec.settings.outputs.is_empty()
        || spec.settings.estimate_initial_states
}

/// Runs the identification method on `manoeuvres`. `iv` needs the known loaded excitation
/// of the (single) manoeuvre as its signal [`ident_ls::Signal::Loaded`] (rad); the others
/// ignore it.
pub fn estimate(
    method: Method,
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> crate::Result<Estimates> {
    let (chosen, structure, notes) = if spec.structure.is_empty() {
        (None, Vec::new(), Vec::new())
    } else {
        let (s, st, w) = ident_ls::structure::determine(manoeuvres, spec)
            .map_err(crate::CampaignError::Ident)?;
        (Some(s), st, w)
    };
    let spec = chosen.as_ref().unwrap_or(spec);
    let mut est = dispatch(method, manoeuvres, spec)?;
    est.structure = structure;
    est.derivatives =
        ident_ls::diff::used(manoeuvres, spec, matches!(method, Method::Ls | Method::Iv));
    est.warnings.extend(notes);
    if let Some(p) = est.parameters.iter().find(|p| !p.estimate.is_finite()) {
        return Err(crate::CampaignError::Ident(ident_ls::IdentError::Numerical(format!(
            "method `{method}`: the estimate of {} is not a finite number ({}); the data or the model is unusable (check units and scales)",
            p.name, p.estimate
        ))));
    }
    est.warnings
        .extend(ident_ls::quality::record_warnings(manoeuvres));
    est.warnings
        .extend(ident_ls::quality::estimate_warnings(&est));
    Ok(est)
}

/// One method, without the common checks of [`estimate`].
fn dispatch(
    method: Method,
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
) -> crate::Result<Estimates> {
    let e = crate::CampaignError::Ident;
    match method {
        Method::Ls => ident_ls::estimate(manoeuvres, spec).map_err(e),
        Method::OutputError if needs_nonlinear(spec) => {
            if spec.settings.stabilise != ident_ls::output_error::Stabilise::Auto {
                return Err(crate::error::input(
                    "[output_error] stabilise applies to the linear output error; this model ([[state]] equations, expressions, fixed parameters or bounds) runs the nonlinear output error, which integrates the model as written",
                ));
            }
            ident_ls::output_error::nonlinear::estimate_nonlinear(manoeuvres, spec)
                .map(|(est, _)| est)
                .map_err(e)
        }
        Method::OutputError => {
            let (state_spec, notes) = ident_ls::output_error::state_form(spec);
            let mut est = ident_ls::estimate_output_error(
                manoeuvres,
                &state_spec,
                &output_error_options(manoeuvres, spec),
            )
            .map_err(e)?;
            est.warnings.extend(notes);
            Ok(est)
        }
        Method::Ftr => {
            let mut opts = ident_ls::ftr::FtrOptions::default();
            if let Some([lo, hi]) = spec.settings.ftr_band_rad_s {
                opts.f_min_hz = Some(lo / std::f64::consts::TAU);
                opts.f_max_hz = Some(hi / std::f64::consts::TAU);
            }
            ident_ls::ftr::estimate_ftr(manoeuvres, spec, &opts).map_err(e)
        }
        Method::FilterError => {
            if needs_nonlinear(spec) {
                return Err(crate::error::input(
                    "method `filter-error` takes the linear model (canonical regressors, alphadot/qdot/vdot or az/V0/axk outputs, nothing fixed or bounded); this model needs the nonlinear output error",
                ));
            }
            let (state_spec, mut notes) = ident_ls::output_error::state_form(spec);
            let fit = ident_ls::output_error::filter_error::filter_error(
                manoeuvres,
                &state_spec,
                &Default::default(),
            )
            .map_err(e)?;
            let mut est = fit.estimates;
            notes.append(&mut est.warnings);
            est.warnings = notes;
            Ok(est)
        }
        Method::Iv if !spec.settings.instruments.is_empty() => {
            let opts = ident_ls::iv::IvOptions {
                instruments: spec.settings.instruments.clone(),
                ..Default::default()
            };
            ident_ls::iv::estimate_iv(manoeuvres, spec, &opts).map_err(e)
        }
        Method::Iv => {
            if !manoeuvres
                .iter()
                .all(|m| m.signal(ident_ls::Signal::Loaded).is_some())
            {
                return Err(crate::error::input(
                    "method `iv` needs the loaded excitation (the injected signal), which this input does not give: name an instrument signal in [iv] instruments (e.g. the pilot input), or run it from a campaign",
                ));
            }
            if manoeuvres.len() != 1 {
                return Err(crate::error::input(format!(
                    "method `iv` takes one manoeuvre with its loaded excitation, got {} manoeuvres",
                    manoeuvres.len()
                )));
            }
            ident_ls::iv::estimate_iv(manoeuvres, spec, &Default::default()).map_err(e)
        }
    }
}
