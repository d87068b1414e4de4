//! The per-case cost of the CCAR-60 validation in a campaign: the damped-sinusoid fit of a
//! phugoid and the whole validation of one identified model against the airframe's responses
//! (computed once per campaign, outside the timing); the model's phugoid samples of one and of
//! four models (the four side by side, as a campaign's batch computes them).
use aero_model::linearise;
use ccar60_validate::{
    fit_damped_sinusoid, sample_models, simulate_airframe_tests, simulate_model_tests,
    validate_against_responses, validate_against_responses_with, TestPlan, ToleranceSet, Traces,
};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let trim = aero_model::research_trim().unwrap();
    let linear = linearise(&trim).unwrap();
    let plan = TestPlan::default();
    let tol = ToleranceSet::ccar60();
    let airframe = simulate_airframe_tests(&trim, &plan)
        .unwrap()
        .with_phugoid_fit(&plan)
        .unwrap();
    // The model's free phugoid as the campaign fits it: 400 samples of the airspeed from 15 s.
    let model = simulate_model_tests(&linear, &plan).unwrap();
    let k0 = model.phugoid.t_s.partition_point(|&t| t < 15.0);
    let step = (model.phugoid.t_s.len() - k0).div_ceil(400);
    let t: Vec<f64> = model.phugoid.t_s[k0..]
        .iter()
        .step_by(step)
        .copied()
        .collect();
    let v: Vec<f64> = model.phugoid.airspeed_mps[k0..]
        .iter()
        .step_by(step)
        .copied()
        .collect();
    c.bench_function("phugoid_fit_400_samples", |b| {
        b.iter(|| fit_damped_sinusoid(std::hint::black_box(&t), &v).unwrap())
    });
    // A response without a cycle (two real modes), on the same grid: rejected by the fit.
    let flat: Vec<f64> = t
        .iter()
        .map(|&x| 0.8 * (-(x - t[0]) / 20.0).exp() - 0.5 * (-(x - t[0]) / 65.0).exp())
        .collect();
    c.bench_function("no_oscillation_fit_400_samples", |b| {
        b.iter(|| fit_damped_sinusoid(std::hint::black_box(&t), &flat).unwrap_err())
    });
    // four different models (their phugoid damping and period apart)
    let models: Vec<aero_model::LinearModel> = (0..4)
        .map(|k| {
            let mut m = linear.clone();
            m.a[0][0] *= 1.0 + 0.1 * k as f64;
            m
        })
        .collect();
    let refs: Vec<&aero_model::LinearModel> = models.iter().collect();
    c.bench_function("phugoid_samples_of_1_model", |b| {
        b.iter(|| sample_models(std::hint::black_box(&refs[..1]), &plan))
    });
    c.bench_function("phugoid_samples_of_4_models", |b| {
        b.iter(|| sample_models(std::hint::black_box(&refs), &plan))
    });
    c.bench_function("validate_one_model_without_overlays", |b| {
        b.iter(|| {
            validate_against_responses_with(
                std::hint::black_box(&linear),
                &airframe,
                Some(&linear),
                &tol,
                &plan,
                Traces::Skip,
            )
            .unwrap()
        })
    });
    c.bench_function("validate_one_model_against_airframe_responses", |b| {
        b.iter(|| {
            validate_against_responses(
                std::hint::black_box(&linear),
                &airframe,
                Some(&linear),
                &tol,
                &plan,
            )
            .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
