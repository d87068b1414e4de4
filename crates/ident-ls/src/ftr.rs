//! Fourier-transform regression: equation error in the frequency domain (Morelli's method,
//! NASA SIDPAC `fdlsq` / real-time FTR).
//!
//! Each signal of a manoeuvre is transformed at chosen frequencies `omega` by the finite
//! Fourier transform `X(omega) = int_0^T x(t) e^(-j omega t) dt`, evaluated with the
//! trapezoidal rule over the whole record (`t` from the manoeuvre's first sample). The
//! equation `z = H theta + b` becomes `Z(omega) = H(omega) theta` for every frequency; real
//! and imaginary parts of all frequencies of all manoeuvres are stacked into one real least
//! squares solved by QR ([`crate::least_squares_segments`]).
//!
//! * Time-derivative outputs (`alphadot`, `qdot`, `vdot`) are never differentiated: by parts,
//!   `Xdot(omega) = j omega X(omega) + x(T) e^(-j omega T) - x(0)`, the boundary term making
//!   the relation exact for records that do not end where they started (SIDPAC drops it,
//!   which is only right for periodic records). `alphadot` regresses `alphadot - q`, as in the
//!   time domain. Other outputs (`az/V0`, `axk`, `CZ`, `CX`, `Cm`) are transformed as built by
//!   [`crate::build_regression`].
//! * Biases live at zero frequency: every signal's record mean (trapezoidal; for a derivative
//!   `(x(T) - x(0)) / T`) is removed before the transform, so the bias drops out at every
//!   frequency, harmonic or not; a `bias` regressor is then recovered as
//!   `mean(z) - mean(H) theta` (duration-weighted over manoeuvres). Its standard error is the
//!   approximation `sqrt(mean(H)' Cov mean(H) + sigma^2 / N)`, `sigma^2` the time-domain
//!   residual variance implied by the frequency-domain one (`E|V|^2 = N dt^2 sigma^2` for
//!   white noise).
//! * Frequencies ([`FtrOptions`]): given, or a uniform grid of `n_frequencies` from `f_min_hz`
//!   (default 0.1 Hz, at least 2 cycles per record) to `f_max_hz` (default twice the highest
//!   excited frequency of the elevator, the frequency below which 90 % of its de-meaned
//!   energy lies, capped at half the Nyquist frequency).
//! * Standard errors: `s^2 (H'H)^-1` with `s^2` the residual variance of the stacked real and
//!   imaginary parts (the complex residual variance per component). Frequency-domain
//!   residuals at distinct frequencies are nearly uncorrelated, so `std_error_colored` equals
//!   `std_error`.
//!
//! For periodic band-limited records sampled over whole periods (first and last sample
//! equal) at harmonic frequencies, the transforms are exact and FTR recovers a noise-free
//! model to rounding.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::data::Manoeuvre;
use crate::error::IdentError;
use crate::model::{
    build_regression, EquationFit, EquationSpec, Estimates, EstimationSpec, OutputKind, Parameter,
    Regressor,
};
use crate::solve::{solve_with, ResidualModel};
use crate::units::Signal;
use faer::Mat;
use std::f64::consts::PI;

/// Options of [`estimate_ftr`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FtrOptions {
    /// Frequencies to use, Hz (overrides the grid below).
    pub frequencies_hz: Option<Vec<f64>>,
    /// Lowest grid frequency, Hz (default 0.1, raised to 2 cycles per shortest record).
    pub f_min_hz: Option<f64>,
    /// Highest grid frequency, Hz (default: twice the highest excited elevator frequency).
    pub f_max_hz: Option<f64>,
    /// Number of grid frequencies.
    pub n_frequencies: usize,
}

impl Default for FtrOptions {
    fn default() -> Self {
        FtrOptions {
            frequencies_hz: None,
            f_min_hz: None,
            f_max_hz: None,
            n_frequencies: 60,
        }
    }
}

/// Trapezoidal finite Fourier transform of `x` (uniform step `dt_s`, time from the first
/// sample) at angular frequency `omega` (rad/s): `(re, im)`.
pub(crate) fn finite_fourier(x: &[f64], dt_s: f64, omega: f64) -> (f64, f64) {
    let n = x.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    // Rotating phasor e^{-j omega k dt}, renormalised periodically against drift.
    let (s1, c1) = (omega * dt_s).sin_cos();
    let (mut c, mut s) = (1.0f64, 0.0f64);
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let w = if k == 0 || k == n - 1 { 0.5 } else { 1.0 };
        re += w * v * c;
        im -= w * v * s;
        let (cn, sn) = (c * c1 - s * s1, s * c1 + c * s1);
        if k % 64 == 63 {
            let (ss, cc) = (omega * dt_s * (k + 1) as f64).sin_cos();
            c = cc;
            s = ss;
        } else {
            c = cn;
            s = sn;
        }
    }
    (re * dt_s, im * dt_s)
}

/// Trapezoidal record mean `(1/T) int x dt`.
fn trap_mean(x: &[f64], dt_s: f64) -> f64 {
    let n = x.len();
    let s: f64 = x.iter().sum::<f64>() - 0.5 * (x[0] + x[n - 1]);
    s * dt_s / (dt_s * (n - 1) as f64)
}

/// The frequencies (Hz) [`estimate_ftr`] uses for `manoeuvres` with `opts`.
pub fn ftr_frequencies(
    manoeuvres: &[Manoeuvre],
    opts: &FtrOptions,
) -> Result<Vec<f64>, IdentError> {
    if manoeuvres.is_empty() {
        return Err(IdentError::Spec("no manoeuvres to estimate from".into()));
    }
    let nyq = manoeuvres
        .iter()
        .map(|m| 0.5 / m.dt_s())
        .fold(f64::INFINITY, f64::min);
    let t_min = manoeuvres
        .iter()
        .map(|m| m.t_s[m.len() - 1] - m.t_s[0])
        .fold(f64::INFINITY, f64::min);
    if let Some(f) = &opts.frequencies_hz {
        if f.is_empty() {
            return Err(IdentError::Spec("FTR: the frequency list is empty".into()));
        }
        for v in f {
            if !(v.is_finite() && *v > 0.0 && *v < nyq) {
                return Err(IdentError::Spec(format!(
                    "FTR: frequency {v} Hz must be positive and below the Nyquist frequency {nyq} Hz"
                )));
            }
        }
        return Ok(f.clone());
    }
    if opts.n_frequencies < 2 {
        return Err(IdentError::Spec(format!(
            "FTR: n_frequencies = {} must be at least 2",
            opts.n_frequencies
        )));
    }
    let f_min = opts.f_min_hz.unwrap_or(0.1).max(2.0 / t_min);
    let f_max = match opts.f_max_hz {
        Some(f) => f,
        None => {
            let mut fx: f64 = 0.0;
            for m in manoeuvres {
                if let Some(de) = m.signal(Signal::Elevator) {
                    fx = fx.max(highest_excited_hz(de, m.dt_s()));
                }
            }
            if fx > 0.0 {
                (2.0 * fx).min(0.5 * nyq)
            } else {
                0.5 * nyq
            }
        }
    };
    if !(f_max.is_finite() && f_max > f_min && f_max < nyq) {
        return Err(IdentError::Spec(format!(
            "FTR: frequency band {f_min} .. {f_max} Hz is empty or reaches the Nyquist frequency {nyq} Hz"
        )));
    }
    let n = opts.n_frequencies;
    Ok((0..n)
        .map(|i| f_min + (f_max - f_min) * i as f64 / (n - 1) as f64)
        .collect())
}

/// The frequency (Hz) below which 90 % of the energy of the de-meaned `x` lies (scanned on
/// 400 frequencies up to Nyquist); 0 for a constant signal.
pub(crate) fn highest_excited_hz(x: &[f64], dt_s: f64) -> f64 {
    let m = trap_mean(x, dt_s);
    let xc: Vec<f64> = x.iter().map(|v| v - m).collect();
    let nyq = 0.5 / dt_s;
    let n = 400;
    let p: Vec<f64> = (1..=n)
        .map(|i| {
            let f = nyq * i as f64 / n as f64;
            let (re, im) = finite_fourier(&xc, dt_s, 2.0 * PI * f);
            re * re + im * im
        })
        .collect();
    let total: f64 = p.iter().sum();
    if !(total > 0.0) {
        return 0.0;
    }
    let mut acc = 0.0;
    for (i, v) in p.iter().enumerate() {
        acc += v;
        if acc >= 0.9 * total {
            return nyq * (i + 1) as f64 / n as f64;
        }
    }
    nyq
}

fn derivative_state(o: &OutputKind) -> Option<Signal> {
    match o {
        OutputKind::Alphadot => Some(Signal::Alpha),
        OutputKind::Qdot => Some(Signal::Q),
        OutputKind::Vdot => Some(Signal::Airspeed),
        _ => None,
    }
}

/// Fourier-transform regression of every equation of `spec` (see the module documentation).
pub fn estimate_ftr(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    opts: &FtrOptions,
) -> Result<Estimates, IdentError> {
    crate::model::check_spec(spec)?;
    let manoeuvres = &*crate::data::with_derived(manoeuvres, &spec.derived, &spec.differentiation)?;
    let freqs = ftr_frequencies(manoeuvres, opts)?;
    let omegas: Vec<f64> = freqs.iter().map(|f| 2.0 * PI * f).collect();
    let nf = omegas.len();
    let v0 = crate::model::reference_airspeed(manoeuvres, spec);
    let mut parameters = Vec::new();
    let mut equations = Vec::new();
    let mut warnings = Vec::new();
    let mut solutions = Vec::new();
    for eq in &spec.equations {
        let (fit, params, w) = ftr_equation(manoeuvres, spec, eq, &omegas, nf)?;
        parameters.extend(params);
        warnings.extend(w);
        equations.push(fit.0);
        solutions.push(fit.1);
    }
    Ok(Estimates {
        parameters,
        equations,
        warnings,
        airspeed_ref_mps: v0.unwrap_or(f64::NAN),
        solutions,
        band_rad_s: Some([
            omegas.iter().copied().fold(f64::INFINITY, f64::min),
            omegas.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ]),
        eigenvalues: Vec::new(),
        structure: Vec::new(),
        derivatives: Vec::new(),
        output_fits: Vec::new(),
    })
}

type EqResult = (
    (EquationFit, crate::solve::LsSolution),
    Vec<Parameter>,
    Vec<String>,
);

fn ftr_equation(
    manoeuvres: &[Manoeuvre],
    spec: &EstimationSpec,
    eq: &EquationSpec,
    omegas: &[f64],
    nf: usize,
) -> Result<EqResult, IdentError> {
    // Time-domain regressors (and, for non-derivative outputs, the output).
    let deriv = derivative_state(&eq.output);
    let one = EstimationSpec {
        equations: vec![eq.clone()],
        ..spec.clone()
    };
    let names_all = eq.parameter_names();
    let fixed_value = |j: usize| spec.parameters.fixed.get(&names_all[j]).copied();
    let cols: Vec<usize> = eq
        .regressors
        .iter()
        .enumerate()
        .filter(|(j, r)| **r != Regressor::Bias && fixed_value(*j).is_none())
        .map(|(j, _)| j)
        .collect();
    // Fixed non-bias terms move to the output (their transforms and means subtracted).
    let fixed_cols: Vec<(usize, f64)> = eq
        .regressors
        .iter()
        .enumerate()
        .filter(|(_, r)| **r != Regressor::Bias)
        .filter_map(|(j, _)| fixed_value(j).map(|v| (j, v)))
        .collect();
    let names: Vec<String> = cols.iter().map(|&j| names_all[j].clone()).collect();
    let p = cols.len();
    if p == 0 {
        return Err(IdentError::Spec(format!(
            "FTR: equation `{}` has only a bias; the bias lives at zero frequency",
            eq.name
        )));
    }
    let rows = 2 * nf * manoeuvres.len();
    let mut h = Mat::<f64>::zeros(rows, p);
    let mut z = vec![0.0; rows];
    let mut mean_z = 0.0;
    let mut mean_h = vec![0.0; p];
    let mut total_t = 0.0;
    let mut n_total = 0usize;
    let mut dt_sq_n = 0.0;
    // Whether each regressor varies in some manoeuvre (a constant one has no frequency
    // content: FTR cannot estimate it).
    let mut moving = vec![false; p];
    for (mi, m) in manoeuvres.iter().enumerate() {
        let dt = m.dt_s();
        let n = m.len();
        let t_len = dt * (n - 1) as f64;
        // The regression in time (differentiating only for non-derivative outputs that need
        // it, as build_regression does; for derivative outputs its z is not used). For a
        // derivative output, give the differentiator a placeholder so no derivative is needed.
        let reg = match deriv {
            Some(s) => {
                let mut mm = m.clone();
                let ds = match s {
                    Signal::Alpha => Signal::Alphadot,
                    Signal::Q => Signal::Qdot,
                    _ => Signal::Vdot,
                };
                mm.signals.insert(ds, vec![0.0; n]);
                if s == Signal::Alpha && mm.signal(Signal::Q).is_none() {
                    return Err(IdentError::MissingSignal {
                        equation: eq.name.clone(),
                        manoeuvre: m.name.clone(),
                        signal: "q".into(),
                        needed_for: "output alphadot".into(),
                    });
                }
                build_regression(std::slice::from_ref(&mm), &one, eq)?
            }
            None => build_regression(std::slice::from_ref(m), &one, eq)?,
        };
        // Output transform (de-meaned).
        let (zs, zmean): (Vec<(f64, f64)>, f64) = match deriv {
            Some(s) => {
                let x = m.signal(s).ok_or_else(|| IdentError::MissingSignal {
                    equation: eq.name.clone(),
                    manoeuvre: m.name.clone(),
                    signal: s.name().into(),
                    needed_for: format!("output {}", eq.output),
                })?;
                let (x0, xn) = (x[0], x[n - 1]);
                let xm = trap_mean(x, dt);
                let xc: Vec<f64> = x.iter().map(|v| v - xm).collect();
                let dmean = (xn - x0) / t_len;
                let mut out = Vec::with_capacity(nf);
                for &w in omegas {
                    let (re, im) = finite_fourier(&xc, dt, w);
                    // j w X + x(T) e^{-jwT} - x(0) (x de-meaned: the boundary term is unchanged).
                    let (sn, cs) = (w * t_len).sin_cos();
                    let mut dre = -w * im + (xn - xm) * cs - (x0 - xm);
                    let mut dim = w * re - (xn - xm) * sn;
                    // Remove the derivative's mean: dmean * K(w), K the transform of 1.
                    let (kre, kim) = finite_fourier(&vec![1.0; n], dt, w);
                    dre -= dmean * kre;
                    dim -= dmean * kim;
                    out.push((dre, dim));
                }
                let mut zmean = dmean;
                if s == Signal::Alpha {
                    // alphadot - q.
                    let q = m.signal(Signal::Q).unwrap_or(&[]);
                    let qm = trap_mean(q, dt);
                    let qc: Vec<f64> = q.iter().map(|v| v - qm).collect();
                    for (k, &w) in omegas.iter().enumerate() {
                        let (re, im) = finite_fourier(&qc, dt, w);
                        out[k].0 -= re;
                        out[k].1 -= im;
                    }
                    zmean -= qm;
                }
                (out, zmean)
            }
            None => {
                let zm = trap_mean(&reg.z, dt);
                let zc: Vec<f64> = reg.z.iter().map(|v| v - zm).collect();
                (
                    omegas.iter().map(|&w| finite_fourier(&zc, dt, w)).collect(),
                    zm,
                )
            }
        };
        let base = 2 * nf * mi;
        for (k, (re, im)) in zs.iter().enumerate() {
            z[base + 2 * k] = *re;
            z[base + 2 * k + 1] = *im;
        }
        let mut zmean = zmean;
        for &(j, v) in &fixed_cols {
            let col: Vec<f64> = (0..n).map(|i| reg.h[(i, j)]).collect();
            let cm = trap_mean(&col, dt);
            zmean -= v * cm;
            let cc: Vec<f64> = col.iter().map(|x| x - cm).collect();
            for (k, &w) in omegas.iter().enumerate() {
                let (re, im) = finite_fourier(&cc, dt, w);
                z[base + 2 * k] -= v * re;
                z[base + 2 * k + 1] -= v * im;
            }
        }
        mean_z += zmean * t_len;
        for (c, &j) in cols.iter().enumerate() {
            let col: Vec<f64> = (0..n).map(|i| reg.h[(i, j)]).collect();
            let cm = trap_mean(&col, dt);
            mean_h[c] += cm * t_len;
            let cc: Vec<f64> = col.iter().map(|v| v - cm).collect();
            let spread = cc.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if spread > 1e-12 * cm.abs() {
                moving[c] = true;
            }
            for (k, &w) in omegas.iter().enumerate() {
                let (re, im) = finite_fourier(&cc, dt, w);
                h[(base + 2 * k, c)] = re;
                h[(base + 2 * k + 1, c)] = im;
            }
        }
        total_t += t_len;
        n_total += n;
        dt_sq_n += dt * dt * n as f64;
    }
    if let Some(c) = moving.iter().position(|m| !m) {
        return Err(IdentError::Collinear {
            equation: eq.name.clone(),
            regressors: vec![format!(
                "{} (constant over every manoeuvre: no frequency content for Fourier-transform regression)",
                names[c]
            )],
            condition_number: f64::INFINITY,
        });
    }
    mean_z /= total_t;
    for v in mean_h.iter_mut() {
        *v /= total_t;
    }
    let sol = solve_with(
        h.as_ref(),
        &z,
        &names,
        &[rows],
        &eq.name,
        ResidualModel::White,
    )?;
    let mut params = Vec::new();
    let mut c = 0;
    for (j, r) in eq.regressors.iter().enumerate() {
        if let Some(v) = fixed_value(j) {
            params.push(Parameter {
                name: names_all[j].clone(),
                equation: eq.name.clone(),
                estimate: v,
                std_error: f64::NAN,
                std_error_colored: f64::NAN,
                fixed: true,
            });
        } else if *r == Regressor::Bias {
            let b = mean_z
                - mean_h
                    .iter()
                    .zip(&sol.theta)
                    .map(|(a, t)| a * t)
                    .sum::<f64>();
            // Time-domain noise variance implied by the frequency-domain residuals.
            let n_avg = n_total as f64 / manoeuvres.len() as f64;
            let dt2 = dt_sq_n / n_total as f64;
            let sigma2 = 2.0 * sol.residual_variance / (n_avg * dt2);
            let mut var = sigma2 / n_total as f64;
            for a in 0..p {
                for bb in 0..p {
                    var += mean_h[a] * sol.covariance[a][bb] * mean_h[bb];
                }
            }
            let se = var.max(0.0).sqrt();
            params.push(Parameter {
                name: names_all[j].clone(),
                equation: eq.name.clone(),
                estimate: b,
                std_error: se,
                std_error_colored: se,
                fixed: false,
            });
        } else {
            params.push(Parameter {
                name: names_all[j].clone(),
                equation: eq.name.clone(),
                estimate: sol.theta[c],
                std_error: sol.std_error[c],
                std_error_colored: sol.std_error_colored[c],
                fixed: false,
            });
            c += 1;
        }
    }
    let warnings = sol.collinearity_warnings(&eq.name);
    let fit = EquationFit::from_solution(eq, &sol, rows, 0);
    Ok(((fit, sol), params, warnings))
}
