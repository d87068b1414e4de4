//! The golden test of the project: output error on the real ATTAS elevator 3-2-1-1 records
//! reproduces the published output-error estimates (Jategaonkar 2015, test case 11, copied in
//! tests/data/attas/README.md) within 0.5 % for every parameter.

use ident_ls::{
    output_error, EstimationSpec, InitialState, InputInterpolation, NoiseCovariance,
    OutputErrorOptions, OutputKind, Sensitivities,
};

use crate::support::{attas_manoeuvres as manoeuvres, published_oe};

fn spec() -> EstimationSpec {
    EstimationSpec::short_period(OutputKind::Alphadot)
}

fn run(opts: &OutputErrorOptions) -> ident_ls::OutputErrorFit {
    let fit = output_error(&manoeuvres(), &spec(), opts).unwrap();
    eprintln!(
        "{opts:?}: {} iterations, converged {}, det R {:.6e}",
        fit.iterations, fit.converged, fit.det_r
    );
    for (name, published) in published_oe() {
        let p = fit.estimates.get(&name).unwrap();
        eprintln!(
            "{name:8} OE {:>10.5} +- {:.5} (coloured {:.5})   published {published:>9.5}   {:+.3} %",
            p.estimate,
            p.std_error,
            p.std_error_colored,
            100.0 * (p.estimate / published - 1.0)
        );
    }
    fit
}

#[test]
fn attas_output_error_reproduces_published_estimates() {
    let opts = OutputErrorOptions {
        join_manoeuvres: true,
        initial_state: InitialState::FirstSample,
        ..Default::default()
    };
    let fit = run(&opts);
    assert!(fit.converged);
    for (name, published) in published_oe() {
        let p = fit.estimates.get(&name).unwrap();
        let rel = (p.estimate / published - 1.0).abs();
        assert!(
            rel < 0.005,
            "{name}: {} vs published {published} ({:.3} %)",
            p.estimate,
            100.0 * rel
        );
        assert!(p.std_error > 0.0 && p.std_error.is_finite());
        assert!(p.std_error_colored >= p.std_error * 0.5);
    }
    assert_eq!(fit.initial_states.len(), 1);
}

/// The README: each manoeuvre started from its own first sample gives M_alpha about -4.935
/// and M_de about -7.227.
#[test]
fn attas_output_error_separate_records() {
    let fit = run(&OutputErrorOptions::default());
    assert!(fit.converged);
    assert_eq!(fit.initial_states.len(), 2);
    for (name, readme) in [("M_alpha", -4.935), ("M_de", -7.227)] {
        let v = fit.estimates.get(name).unwrap().estimate;
        assert!(
            (v / readme - 1.0).abs() < 1e-3,
            "{name}: {v} vs README {readme}"
        );
    }
}

/// Central differences, estimated initial states and analytic sensitivities agree.
#[test]
fn attas_sensitivity_methods_agree() {
    let base = OutputErrorOptions {
        join_manoeuvres: true,
        ..Default::default()
    };
    let a = run(&base);
    let fd = run(&OutputErrorOptions {
        sensitivities: Sensitivities::CentralDifference,
        ..base.clone()
    });
    for (p, q) in a.estimates.parameters.iter().zip(&fd.estimates.parameters) {
        assert!(
            (p.estimate - q.estimate).abs() < 1e-3 * p.std_error,
            "{}",
            p.name
        );
        assert!((p.std_error / q.std_error - 1.0).abs() < 1e-4, "{}", p.name);
    }
    let est = run(&OutputErrorOptions {
        initial_state: InitialState::Estimated,
        ..base
    });
    assert_eq!(est.initial_state_std_errors.len(), 1);
    // Estimating x0 can only lower the cost.
    assert!(est.det_r <= a.det_r * (1.0 + 1e-9));
}

/// Prints the table of docs/methods.md (run with --nocapture).
#[test]
fn attas_output_error_variants() {
    for join in [true, false] {
        for cov in [NoiseCovariance::Full, NoiseCovariance::Diagonal] {
            for interp in [InputInterpolation::StepAverage, InputInterpolation::Linear] {
                run(&OutputErrorOptions {
                    join_manoeuvres: join,
                    noise_covariance: cov,
                    input_interpolation: interp,
                    ..Default::default()
                });
            }
        }
    }
}

/// LS, FTR and output error side by side (the table of docs/methods.md; --nocapture).
/// FTR and LS agree with output error in sign for every derivative.
#[test]
fn attas_methods_side_by_side() {
    let m = manoeuvres();
    let ls = ident_ls::estimate(&m, &spec()).unwrap();
    let ftr = ident_ls::ftr::estimate_ftr(&m, &spec(), &Default::default()).unwrap();
    let band = ident_ls::ftr::ftr_frequencies(&m, &Default::default()).unwrap();
    let joined = run(&OutputErrorOptions {
        join_manoeuvres: true,
        ..Default::default()
    });
    let separate = run(&OutputErrorOptions::default());
    let x0 = run(&OutputErrorOptions {
        initial_state: InitialState::Estimated,
        ..Default::default()
    });
    eprintln!("FTR band {:.3} .. {:.3} Hz", band[0], band[band.len() - 1]);
    eprintln!("| parameter | published OE | OE joined | OE separate | OE separate, x0 estimated | LS | FTR |");
    for (name, published) in published_oe() {
        let g = |e: &ident_ls::Estimates| {
            let p = e.get(&name).unwrap();
            format!("{:.5} ({:.5})", p.estimate, p.std_error_colored)
        };
        eprintln!(
            "| {name} | {published:.5} | {} | {} | {} | {} | {} |",
            g(&joined.estimates),
            g(&separate.estimates),
            g(&x0.estimates),
            g(&ls),
            g(&ftr)
        );
        if name.ends_with("_0") {
            continue;
        }
        for e in [&ls, &ftr] {
            assert_eq!(
                e.get(&name).unwrap().estimate.signum(),
                published.signum(),
                "{name}"
            );
        }
    }
}
