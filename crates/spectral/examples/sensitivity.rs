//! Sensitivity of eqs. 10-13 to the reading of eq. 10 (k, dB or linear, reference), for
//! docs/design.md: `cargo run -p spectral --example sensitivity`.
use aero_model::linearise;
use spectral::{fall_from, log_grid, term_responses, FallReference, FallScale};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let t = aero_model::research_trim()?;
    let lin = linearise(&t)?;
    let grid = log_grid(0.1, 10.0, 601)?;
    let r = term_responses(&lin, &grid)?;
    println!("| reading | k | M_V | M_alpha | M_q | M | X | Z | upper |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (scale, reference, label) in [
        (FallScale::Decibel, FallReference::Peak, "dB from peak"),
        (
            FallScale::Decibel,
            FallReference::LowEnd,
            "dB from 0.1 rad/s",
        ),
        (FallScale::Linear, FallReference::Peak, "linear from peak"),
    ] {
        for k in [0.6, 0.65, 0.7] {
            let mut by_name = std::collections::BTreeMap::new();
            for term in &r.terms {
                let f = fall_from(&grid, &term.amplitude, k, scale, reference)?;
                by_name.insert(term.name.clone(), f.omega_high_rad_s);
            }
            let eq = |p: &str| {
                by_name
                    .iter()
                    .filter(|(n, _)| n.starts_with(p))
                    .filter_map(|(_, v)| *v)
                    .fold(f64::INFINITY, f64::min)
            };
            let (m, x, z) = (eq("M_"), eq("X_"), eq("Z_"));
            let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
            println!(
                "| {label} | {k} | {} | {} | {} | {m:.2} | {x:.2} | {z:.2} | {:.2} |",
                f(by_name["M_V"]),
                f(by_name["M_alpha"]),
                f(by_name["M_q"]),
                m.min(x).min(z)
            );
        }
    }
    println!();
    for term in &r.terms {
        let f = fall_from(
            &grid,
            &term.amplitude,
            0.65,
            FallScale::Decibel,
            FallReference::Peak,
        )?;
        println!(
            "{:8} coef {:+.4e} peak {:.3} rad/s |A2| {:.1} dB omega_high {:?}",
            term.name, term.coefficient, f.peak_rad_s, f.max_fall, f.omega_high_rad_s
        );
    }
    Ok(())
}
