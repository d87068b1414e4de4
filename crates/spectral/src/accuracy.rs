//! Predicted accuracy of an excitation before flight: the Cramér-Rao bounds of the
//! derivatives from the linear closed-loop model and the sensor noise (Morelli & Klein,
//! *Aircraft System Identification*, 2006, sec. 6.3 and ch. 9: input design by the Fisher
//! information).
//!
//! The closed loop of [`fcs_law::ClosedLoopLinear`] is driven by the candidate input (RK4, the
//! input held over a step); the measured outputs are alpha and q with white noise of standard
//! deviations `sigma_alpha`, `sigma_q`. For the parameters `theta` = `Z_alpha`, `M_alpha`,
//! `M_q`, `Z_de`, `M_de` (entries of the open-loop `A` and `B`; the `az`/`nz` rows the law
//! feeds back follow `Z_alpha` and `Z_de`), the output sensitivities `S_k = dy_k / dtheta` are
//! central differences of the simulation (exact to rounding: the model is linear in its
//! state). The Fisher information is `M = sum_k S_k' R^-1 S_k`; the bounds are
//! `sqrt(diag M^-1)`, computed from the QR factor of the whitened sensitivity stack
//! (`M^-1 = R^-1 R^-T`), not by inverting `M`.
//!
//! These are the bounds of an output-error fit of the closed-loop response to the measured
//! alpha and q: the best any unbiased estimator can do with that input and noise, for the
//! linear model. They rank inputs; they are not the errors equation error reaches on the
//! nonlinear airplane.

use crate::error::SpectralError;
use aero_model::{LinearModel, Output, G0_MPS2};
use fcs_law::{ClosedLoopLinear, ControlLaw};

/// The derivatives whose bounds are predicted, in order.
pub const PARAMETERS: [&str; 5] = ["Z_alpha", "M_alpha", "M_q", "Z_de", "M_de"];

/// The predicted accuracy of one input.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Prediction {
    /// Cramér-Rao bound of each of [`PARAMETERS`], SI per rad.
    pub std_error: Vec<(String, f64)>,
    /// The same relative to the derivative's value, %.
    pub relative_std_error_pct: Vec<(String, f64)>,
    /// Largest `|dalpha|` of the closed-loop response, deg.
    pub alpha_excursion_deg: f64,
}

fn perturbed(model: &LinearModel, j: usize, delta: f64) -> LinearModel {
    let mut m = model.clone();
    let v0 = model.airspeed_ref_mps;
    let (az, nz) = (Output::Az.index(), Output::Nz.index());
    match j {
        0 => {
            m.a[1][1] += delta;
            m.c[az][1] += v0 * delta;
            m.c[nz][1] -= v0 * delta / G0_MPS2;
        }
        1 => m.a[2][1] += delta,
        2 => m.a[2][2] += delta,
        3 => {
            m.b[1] += delta;
            m.d[az] += v0 * delta;
            m.d[nz] -= v0 * delta / G0_MPS2;
        }
        _ => m.b[2] += delta,
    }
    m
}

fn value(model: &LinearModel, j: usize) -> f64 {
    match j {
        0 => model.a[1][1],
        1 => model.a[2][1],
        2 => model.a[2][2],
        3 => model.b[1],
        _ => model.b[2],
    }
}

/// alpha and q of the closed loop driven by `input` (held over each step `dt_s`).
fn simulate(cl: &ClosedLoopLinear, input: &[f64], dt_s: f64) -> Vec<[f64; 2]> {
    let n = cl.b.len();
    let f = |x: &[f64], u: f64| -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| cl.a[i][j] * x[j]).sum::<f64>() + cl.b[i] * u)
            .collect()
    };
    let mut x = vec![0.0; n];
    let mut out = Vec::with_capacity(input.len());
    for &u in input {
        out.push([x[1], x[2]]);
        let k1 = f(&x, u);
        let x2: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * dt_s * k1[i]).collect();
        let k2 = f(&x2, u);
        let x3: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * dt_s * k2[i]).collect();
        let k3 = f(&x3, u);
        let x4: Vec<f64> = (0..n).map(|i| x[i] + dt_s * k3[i]).collect();
        let k4 = f(&x4, u);
        for i in 0..n {
            x[i] += dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    out
}

/// The predicted accuracy of `input` (the loaded excitation, rad, one value per step `dt_s`)
/// flown under `law` with an actuator of time constant `tau_s`, alpha and q measured with
/// noise standard deviations `noise_std_rad = [sigma_alpha, sigma_q]` (see the module
/// documentation).
///
/// # Errors
/// A non-finite input, a noise that is not positive, fewer than 10 samples, a closed-loop
/// response that diverges, or an input that does not make the parameters separable (the
/// sensitivities rank-deficient: no bound exists).
pub fn predict(
    model: &LinearModel,
    law: &ControlLaw,
    tau_s: f64,
    input: &[f64],
    dt_s: f64,
    noise_std_rad: [f64; 2],
) -> Result<Prediction, SpectralError> {
    if input.len() < 10 {
        return Err(SpectralError::TooShort {
            name: "input",
            len: input.len(),
            min: 10,
        });
    }
    if let Some(index) = input.iter().position(|v| !v.is_finite()) {
        return Err(SpectralError::NonFinite {
            name: "input",
            index,
        });
    }
    for (key, v) in [
        ("noise alpha", noise_std_rad[0]),
        ("noise q", noise_std_rad[1]),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(SpectralError::InvalidParameter {
                key: if key == "noise alpha" {
                    "noise_alpha"
                } else {
                    "noise_q"
                },
                value: v,
                reason: "the Cramer-Rao bound needs a positive sensor noise",
            });
        }
    }
    let base = simulate(&ClosedLoopLinear::new(model, law, tau_s), input, dt_s);
    if base.iter().any(|y| !(y[0].is_finite() && y[1].is_finite())) {
        return Err(SpectralError::Design {
            step: "predicted accuracy",
            reason: "the closed-loop response diverges".into(),
        });
    }
    let alpha_excursion_deg = base
        .iter()
        .fold(0.0f64, |a, y| a.max(y[0].abs()))
        .to_degrees();
    let p = PARAMETERS.len();
    let rows = 2 * input.len();
    // Whitened sensitivity columns.
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(p);
    for j in 0..p {
        let h = 1e-6 * value(model, j).abs().max(1e-3);
        let up = simulate(
            &ClosedLoopLinear::new(&perturbed(model, j, h), law, tau_s),
            input,
            dt_s,
        );
        let dn = simulate(
            &ClosedLoopLinear::new(&perturbed(model, j, -h), law, tau_s),
            input,
            dt_s,
        );
        let mut c = Vec::with_capacity(rows);
        for (u, d) in up.iter().zip(&dn) {
            c.push((u[0] - d[0]) / (2.0 * h) / noise_std_rad[0]);
            c.push((u[1] - d[1]) / (2.0 * h) / noise_std_rad[1]);
        }
        cols.push(c);
    }
    let r = qr_r(&mut cols).ok_or_else(|| SpectralError::Design {
        step: "predicted accuracy",
        reason: "the input does not separate the derivatives (rank-deficient sensitivities)".into(),
    })?;
    let r_inv = upper_inverse(&r);
    let std: Vec<f64> = (0..p)
        .map(|i| {
            (i..p)
                .map(|k| r_inv[i][k] * r_inv[i][k])
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    Ok(Prediction {
        std_error: PARAMETERS
            .iter()
            .zip(&std)
            .map(|(n, s)| (n.to_string(), *s))
            .collect(),
        relative_std_error_pct: PARAMETERS
            .iter()
            .enumerate()
            .map(|(j, n)| (n.to_string(), 100.0 * std[j] / value(model, j).abs()))
            .collect(),
        alpha_excursion_deg,
    })
}

/// The `R` of a QR factorisation of the columns (modified Gram-Schmidt, reorthogonalised
/// once); `None` when a column is (numerically) dependent on the earlier ones.
fn qr_r(cols: &mut [Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let p = cols.len();
    let mut r = vec![vec![0.0; p]; p];
    for j in 0..p {
        let norm0 = cols[j].iter().map(|v| v * v).sum::<f64>().sqrt();
        for _pass in 0..2 {
            for k in 0..j {
                let (done, rest) = cols.split_at_mut(j);
                let dot: f64 = done[k].iter().zip(&rest[0]).map(|(a, b)| a * b).sum();
                r[k][j] += dot;
                rest[0]
                    .iter_mut()
                    .zip(&done[k])
                    .for_each(|(v, q)| *v -= dot * q);
            }
        }
        let norm = cols[j].iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= 1e-10 * norm0 {
            return None;
        }
        r[j][j] = norm;
        cols[j].iter_mut().for_each(|v| *v /= norm);
    }
    Some(r)
}

/// The inverse of an upper-triangular matrix by back substitution.
fn upper_inverse(r: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let p = r.len();
    let mut inv = vec![vec![0.0; p]; p];
    for c in 0..p {
        for i in (0..=c).rev() {
            let e = if i == c { 1.0 } else { 0.0 };
            let s: f64 = (i + 1..=c).map(|k| r[i][k] * inv[k][c]).sum();
            inv[i][c] = (e - s) / r[i][i];
        }
    }
    inv
}
