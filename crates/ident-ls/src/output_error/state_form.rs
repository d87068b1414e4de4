//! How the campaign and the identification files prepare output error: accelerometer
//! equations restated as state derivatives (Jategaonkar 2015, sec. 4.2: the integrated model
//! is in state form) and the test whether several manoeuvres are one record split in pieces.

use crate::data::Manoeuvre;
use crate::model::{EstimationSpec, OutputKind, Regressor};

/// True when every manoeuvre starts one sample interval after the previous one ends (within
/// 1 % of the interval) and all share the interval: one record split into several.
pub fn contiguous(manoeuvres: &[Manoeuvre]) -> bool {
    if manoeuvres.len() < 2 {
        return false;
    }
    let dt = manoeuvres[0].dt_s();
    manoeuvres.windows(2).all(|w| {
        let (a, b) = (&w[0], &w[1]);
        let gap = b.t_s[0] - a.t_s[a.len() - 1];
        (b.dt_s() - dt).abs() <= 0.01 * dt && (gap - dt).abs() <= 0.01 * dt
    })
}

/// Output error integrates state derivatives, so accelerometer equations are restated in
/// state form: an `az/V0` equation becomes `alphadot` (same regressors; its parameters are then
/// directly the alpha row of `A`), an `axk` equation becomes `vdot` with `theta` added as a
/// regressor (gravity along the flight path, which `axk` does not contain). Each change is
/// returned as a note for the report.
pub fn state_form(spec: &EstimationSpec) -> (EstimationSpec, Vec<String>) {
    let mut out = spec.clone();
    let mut notes = Vec::new();
    for eq in &mut out.equations {
        match eq.output {
            OutputKind::AzOverV0 => {
                eq.output = OutputKind::Alphadot;
                notes.push(format!(
                    "output error: equation `{}` (az/V0) integrated as alphadot",
                    eq.name
                ));
            }
            OutputKind::Axk => {
                eq.output = OutputKind::Vdot;
                if !eq.regressors.contains(&Regressor::Theta) {
                    eq.regressors
                        .insert(eq.regressors.len().saturating_sub(1), Regressor::Theta);
                }
                notes.push(format!("output error: equation `{}` (axk) integrated as vdot, with theta as a regressor", eq.name));
            }
            _ => {}
        }
    }
    (out, notes)
}
