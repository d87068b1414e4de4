//! The objective tests end to end: self-comparison, the research airliner against its own
//! nonlinear airframe, and models that must fail.

use aero_model::{linearise, modes, simulate_open_loop, LinearModel, Trim};
use ccar60_validate::{
    compare, simulate_model_tests, validate_against_airframe, validate_against_record,
    ElevatorInput, TestPlan, ToleranceSet, Validation, ValidationError,
};

fn airliner() -> (Trim, LinearModel) {
    let t = aero_model::research_trim().unwrap();
    let l = linearise(&t).unwrap();
    (t, l)
}

/// The default plan at 20 Hz (keeps the tests quick; the physics is the same).
fn plan() -> TestPlan {
    TestPlan {
        dt_s: 0.05,
        ..TestPlan::default()
    }
}

fn check<'a>(v: &'a Validation, quantity: &str) -> &'a ccar60_validate::Check {
    v.checks
        .iter()
        .find(|c| c.quantity == quantity)
        .unwrap_or_else(|| panic!("no check `{quantity}` in {v:#?}"))
}

fn group_passed(v: &Validation, subject: &str) -> bool {
    let rows: Vec<_> = v.checks.iter().filter(|c| c.subject == subject).collect();
    assert!(!rows.is_empty());
    // Rows without an alternative must pass; a pair passes when its deciding row passes.
    rows.iter().all(|c| match &c.decided_by {
        None => c.passed,
        Some(q) => rows.iter().any(|o| &o.quantity == q && o.passed),
    })
}

#[test]
fn identical_responses_give_exactly_zero_error() {
    let (_, l) = airliner();
    let p = plan();
    let a = simulate_model_tests(&l, &p).unwrap();
    let b = simulate_model_tests(&l, &p).unwrap();
    let v = compare(&a, &b, &ToleranceSet::ccar60(), &p).unwrap();
    assert!(v.passed);
    assert_eq!(v.checks.len(), 6);
    for c in &v.checks {
        assert_eq!(c.error, Some(0.0), "{c:?}");
        assert_eq!(Some(c.reference), c.model);
        assert!(c.passed);
    }
}

#[test]
fn linearisation_passes_against_the_nonlinear_airframe() {
    let (t, l) = airliner();
    let tol = ToleranceSet::ccar60();
    let v = validate_against_airframe(&l, &t, &tol, &plan()).unwrap();
    assert!(v.passed, "{}", v.render_text());
    // Nonlinearity only: every row inside the band with a margin (the 14 deg doublet puts
    // the normal acceleration at about 60 % of its band).
    for c in &v.checks {
        assert!(c.error.unwrap() < 0.75 * c.tolerance, "{c:?}");
    }
    // The model's fit agrees with the model's own eigenvalues (the cross-check), to the
    // accuracy of a fit of a 4-state response with a single mode.
    let p = v.phugoid.as_ref().unwrap();
    let eig = p.model_eigen.unwrap();
    let fit = p.model_fit.as_ref().unwrap();
    assert!((fit.period_s / eig.period_s.unwrap() - 1.0).abs() < 2e-3);
    assert!((fit.damping_ratio - eig.damping_ratio).abs() < 1e-3);
    // Same grid and content as the brief's Table 2.
    let quantities: Vec<&str> = v.checks.iter().map(|c| c.quantity.as_str()).collect();
    assert_eq!(
        quantities,
        [
            "period",
            "time to half amplitude",
            "damping ratio",
            "pitch angle",
            "pitch rate",
            "normal acceleration"
        ]
    );
    assert!(check(&v, "pitch angle").decided_by.is_some());
    assert_eq!(
        check(&v, "pitch angle").decided_by,
        check(&v, "pitch rate").decided_by
    );
    assert!(check(&v, "normal acceleration").decided_by.is_none());
    // Traces for the overlay plots carry the tolerance band.
    let q = v
        .traces
        .iter()
        .find(|t| t.name == "short period pitch rate")
        .unwrap();
    assert_eq!(q.tolerance, tol.short_period.pitch_rate_deg_s);
    assert_eq!(q.t_s.len(), q.reference.len());
    // JSON: the documented keys, no traces.
    let j = serde_json::to_value(&v).unwrap();
    for key in ["tolerances", "passed", "checks", "channels"] {
        assert!(j.get(key).is_some(), "{key}");
    }
    assert!(j.get("traces").is_none());
    for key in [
        "subject",
        "quantity",
        "reference",
        "model",
        "error",
        "unit",
        "tolerance",
        "passed",
        "decided_by",
    ] {
        assert!(j["checks"][0].get(key).is_some(), "{key}");
    }
    // The renderings hold every row.
    let text = v.render_text();
    let md = v.render_markdown();
    for q in quantities {
        assert!(text.contains(q) && md.contains(q));
    }
    assert!(text.contains("PASSED") && md.starts_with("**Validation against CCAR-60"));
}

#[test]
fn doubled_m_alpha_fails_the_short_period() {
    let (t, mut l) = airliner();
    l.a[2][1] *= 2.0;
    let v = validate_against_airframe(&l, &t, &ToleranceSet::ccar60(), &plan()).unwrap();
    assert!(!v.passed);
    assert!(!group_passed(&v, "short period"), "{}", v.render_text());
    // Pitch angle far off; pitch rate inside its wide band (so the pitch pair passes by the
    // less restrictive tolerance); normal acceleration fails.
    assert!(check(&v, "pitch angle").error.unwrap() > 2.0 * check(&v, "pitch angle").tolerance);
    assert!(!check(&v, "normal acceleration").passed);
}

/// Changes `X_V` until the phugoid damping ratio (eigenvalues) moves by exactly `dz`.
fn phugoid_damping_shifted(l: &LinearModel, dz: f64) -> LinearModel {
    let z0 = modes(&l.a).unwrap().phugoid.damping;
    let target = z0 + dz;
    let zeta = |xv: f64| {
        let mut m = l.clone();
        m.a[0][0] = xv;
        modes(&m.a).unwrap().phugoid.damping
    };
    // Secant iteration; the phugoid damping is about -X_V / (2 omega_p).
    let w = modes(&l.a).unwrap().phugoid.omega_rad_s;
    let (mut x0, mut x1) = (l.a[0][0], l.a[0][0] - 2.0 * w * dz);
    let (mut f0, mut f1) = (zeta(x0) - target, zeta(x1) - target);
    for _ in 0..50 {
        if f1.abs() < 1e-12 {
            break;
        }
        let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
        (x0, f0) = (x1, f1);
        x1 = x2;
        f1 = zeta(x1) - target;
    }
    let mut m = l.clone();
    m.a[0][0] = x1;
    m
}

#[test]
fn phugoid_damping_changed_by_five_hundredths_fails_the_phugoid() {
    let (t, l) = airliner();
    let z0 = modes(&l.a).unwrap().phugoid.damping;
    for dz in [0.05, -0.05] {
        let m = phugoid_damping_shifted(&l, dz);
        let z1 = modes(&m.a).unwrap().phugoid.damping;
        assert!((z1 - z0 - dz).abs() < 1e-9, "{z0} -> {z1}");
        let v = validate_against_airframe(&m, &t, &ToleranceSet::ccar60(), &plan()).unwrap();
        assert!(!v.passed);
        assert!(!group_passed(&v, "phugoid"), "{}", v.render_text());
        let d = check(&v, "damping ratio");
        assert!(!d.passed);
        // The measured change is the eigenvalue change (within the reference's own 0.002).
        assert!((d.error.unwrap() - 0.05).abs() < 0.005, "{d:?}");
        if dz < 0.0 {
            // Unstable model phugoid against a stable reference.
            let p = v.phugoid.as_ref().unwrap();
            assert!(p.model_fit.unwrap().sigma_per_s > 0.0);
            assert!(check(&v, "time to half amplitude").error.unwrap() > 100.0);
        }
    }
}

#[test]
fn a_model_whose_phugoid_does_not_oscillate_fails_the_phugoid_checks() {
    // A speed damping X_V of -1 /s makes the phugoid pair real (two aperiodic roots): the
    // model's free airspeed response has no cycle to fit. That is a failed test of the model,
    // reported row by row, not an error of the validation.
    let (t, l) = airliner();
    let mut m = l.clone();
    m.a[0][0] = -1.0;
    assert!(modes(&m.a).unwrap().phugoid.period_s().is_none());
    let tol = ToleranceSet::ccar60();
    let v = validate_against_airframe(&m, &t, &tol, &plan()).unwrap();
    assert!(!v.passed);
    assert!(!group_passed(&v, "phugoid"));
    let rows: Vec<_> = v.checks.iter().filter(|c| c.subject == "phugoid").collect();
    assert_eq!(rows.len(), 3);
    for c in rows {
        assert!(!c.passed && c.model.is_none() && c.error.is_none(), "{c:?}");
        assert!(c.reference.is_finite());
    }
    assert!(v.phugoid.as_ref().unwrap().model_fit.is_none());
    assert!(
        v.notes.iter().any(|n| n.contains("does not oscillate")),
        "{:?}",
        v.notes
    );
    // The report names the missing values and stays valid JSON.
    assert!(v.render_text().contains("none"));
    let json = serde_json::to_value(&v).unwrap();
    assert!(json["checks"][0]["model"].is_null());
}

#[test]
fn a_smaller_damping_change_passes_by_the_damping_ratio() {
    // 0.01 moves the time to half amplitude by about 25 % (fails 10 %) but the damping ratio
    // stays within 0.02: the less restrictive tolerance decides.
    let (t, l) = airliner();
    let m = phugoid_damping_shifted(&l, 0.01);
    let v = validate_against_airframe(&m, &t, &ToleranceSet::ccar60(), &plan()).unwrap();
    let th = check(&v, "time to half amplitude");
    assert!(!th.passed, "{th:?}");
    assert_eq!(th.decided_by.as_deref(), Some("damping ratio"));
    assert!(check(&v, "damping ratio").passed);
    assert!(group_passed(&v, "phugoid"));
    assert!(v.passed, "{}", v.render_text());
}

#[test]
fn plan_errors_name_the_field() {
    let (t, l) = airliner();
    let tol = ToleranceSet::ccar60();
    let mut p = plan();
    p.dt_s = 0.0;
    match validate_against_airframe(&l, &t, &tol, &p) {
        Err(ValidationError::InvalidPlan { key, .. }) => assert_eq!(key, "dt_s"),
        other => panic!("{other:?}"),
    }
    let mut p = plan();
    p.phugoid_record_s = 10.0;
    match validate_against_airframe(&l, &t, &tol, &p) {
        Err(ValidationError::InvalidPlan { key, .. }) => assert_eq!(key, "phugoid_record_s"),
        other => panic!("{other:?}"),
    }
    let mut p = plan();
    p.short_period_input = ElevatorInput::Doublet {
        amplitude_rad: f64::NAN,
        start_s: 1.0,
        step_s: 2.0,
    };
    match validate_against_airframe(&l, &t, &tol, &p) {
        Err(ValidationError::InvalidPlan { key, .. }) => {
            assert_eq!(key, "short_period_input.amplitude_rad")
        }
        other => panic!("{other:?}"),
    }
    let mut bad = tol.clone();
    bad.short_period.pitch_rate_deg_s = -1.0;
    match validate_against_airframe(&l, &t, &bad, &plan()) {
        Err(ValidationError::InvalidTolerance { key, .. }) => {
            assert_eq!(key, "short_period.pitch_rate_deg_s")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn elevator_inputs_have_the_documented_shape() {
    let d = ElevatorInput::Doublet {
        amplitude_rad: 0.1,
        start_s: 1.0,
        step_s: 2.0,
    };
    assert_eq!(d.value_at(0.5), 0.0);
    assert_eq!(d.value_at(1.0), 0.1);
    assert_eq!(d.value_at(2.9), 0.1);
    assert_eq!(d.value_at(3.0), -0.1);
    assert_eq!(d.value_at(4.9), -0.1);
    assert_eq!(d.value_at(5.0), 0.0);
    assert_eq!(d.end_s(), 5.0);
    let s: f64 = d.samples(0.01, 700).iter().sum();
    assert!(s.abs() < 1e-9, "a doublet has zero mean");
    let p = ElevatorInput::Pulse {
        amplitude_rad: -0.05,
        start_s: 2.0,
        width_s: 3.0,
    };
    assert_eq!(p.value_at(1.99), 0.0);
    assert_eq!(p.value_at(2.0), -0.05);
    assert_eq!(p.value_at(5.0), 0.0);
    assert_eq!(p.end_s(), 5.0);
}

fn record_of(t: &Trim, input: &ElevatorInput, len_s: f64, dt: f64) -> aero_model::FlightRecord {
    let n = (len_s / dt).round() as usize + 1;
    let de: Vec<f64> = input
        .samples(dt, n)
        .iter()
        .map(|d| t.elevator_rad + d)
        .collect();
    simulate_open_loop(&t.airframe, t.state, &de, dt, None).unwrap()
}

#[test]
fn record_validation_with_a_free_phugoid() {
    let (t, l) = airliner();
    let plan = TestPlan::default();
    let rec = record_of(&t, &plan.phugoid_input, 150.0, 0.05);
    let v = validate_against_record(&l, &rec, &ToleranceSet::ccar60()).unwrap();
    assert!(v.passed, "{}", v.render_text());
    assert_eq!(v.checks.len(), 6);
    let names: Vec<&str> = v.channels.iter().map(|c| c.channel.as_str()).collect();
    assert_eq!(
        names,
        [
            "pitch angle",
            "pitch rate",
            "normal acceleration",
            "angle of attack",
            "airspeed"
        ]
    );
    for c in &v.channels {
        assert!(c.theil_u >= 0.0 && c.theil_u < 0.2, "{c:?}");
        assert!((0.0..=1.0).contains(&c.fraction_out_of_band));
        assert_eq!(c.max_exceedance, 0.0, "{c:?}");
        assert!(c.rms_error.is_finite());
    }
    // The phugoid of the record is measured from the end of the input.
    let p = v.phugoid.as_ref().unwrap();
    assert!(p.fit_start_s > plan.phugoid_input.end_s());
}

#[test]
fn record_validation_of_itself_is_exact() {
    // A record made by the linear model itself (absolute values = y_ref + deviations) matches
    // exactly: Theil U = 0, no exceedance, zero short-period errors.
    let (t, l) = airliner();
    let dt = 0.05;
    let n = 400;
    let du = TestPlan::default().short_period_input.samples(dt, n);
    let r = l.simulate(dt, [0.0; 4], &du);
    let mut rec = aero_model::FlightRecord::with_capacity(n);
    for (k, (y, d)) in r.outputs.iter().zip(&du).enumerate() {
        let s = aero_model::Sample {
            t_s: k as f64 * dt,
            airspeed_mps: l.y_ref[0] + y[0],
            alpha_rad: l.y_ref[1] + y[1],
            q_rad_s: l.y_ref[2] + y[2],
            theta_rad: l.y_ref[3] + y[3],
            nz_g: l.y_ref[7] + y[7],
            de_rad: t.elevator_rad + d,
            ..Default::default()
        };
        rec.push(&s);
    }
    let v = validate_against_record(&l, &rec, &ToleranceSet::ccar60()).unwrap();
    assert!(v.passed);
    for c in v.checks.iter().filter(|c| c.subject == "short period") {
        assert!(c.error.unwrap() < 1e-9, "{c:?}");
    }
    for c in &v.channels {
        assert!(c.theil_u < 1e-9 && c.max_exceedance == 0.0, "{c:?}");
    }
}

#[test]
fn short_record_skips_the_phugoid_with_a_note() {
    let (t, l) = airliner();
    let rec = record_of(&t, &TestPlan::default().short_period_input, 20.0, 0.05);
    let v = validate_against_record(&l, &rec, &ToleranceSet::ccar60()).unwrap();
    assert!(v.phugoid.is_none());
    assert!(v.checks.iter().all(|c| c.subject == "short period"));
    assert_eq!(v.checks.len(), 3);
    assert!(
        v.notes
            .iter()
            .any(|n| n.starts_with("phugoid checks skipped")),
        "{:?}",
        v.notes
    );
    assert!(v.passed, "{}", v.render_text());
    // Never NaN: every number of the result is finite.
    for c in &v.channels {
        assert!(c.theil_u.is_finite() && c.rms_error.is_finite() && c.max_exceedance.is_finite());
    }
    serde_json::to_string(&v).unwrap();
    for c in &v.checks {
        assert!(
            c.error.unwrap().is_finite() && c.reference.is_finite() && c.model.unwrap().is_finite()
        );
    }
}

#[test]
fn record_errors_name_the_column_and_row() {
    let (t, l) = airliner();
    let tol = ToleranceSet::ccar60();
    let mut rec = record_of(&t, &TestPlan::default().short_period_input, 10.0, 0.05);
    rec.t_s[57] += 0.01;
    match validate_against_record(&l, &rec, &tol) {
        Err(ValidationError::BadData { what, reason }) => {
            assert!(
                what.contains("t_s") && reason.contains("row 57"),
                "{what}: {reason}"
            )
        }
        other => panic!("{other:?}"),
    }
    let mut rec = record_of(&t, &TestPlan::default().short_period_input, 10.0, 0.05);
    rec.q_rad_s[12] = f64::NAN;
    match validate_against_record(&l, &rec, &tol) {
        Err(ValidationError::BadData { what, reason }) => {
            assert!(
                what.contains("q_rad_s") && reason.contains("row 12"),
                "{what}: {reason}"
            )
        }
        other => panic!("{other:?}"),
    }
    let mut rec = record_of(&t, &TestPlan::default().short_period_input, 10.0, 0.05);
    rec.nz_g.pop();
    assert!(matches!(
        validate_against_record(&l, &rec, &tol),
        Err(ValidationError::BadData { .. })
    ));
    // Optional columns: without airspeed and alpha the record still validates.
    let mut rec = record_of(&t, &TestPlan::default().short_period_input, 10.0, 0.05);
    rec.airspeed_mps.clear();
    rec.alpha_rad.clear();
    let v = validate_against_record(&l, &rec, &tol).unwrap();
    assert_eq!(v.channels.len(), 3);
    assert!(v.notes.iter().any(|n| n.contains("no usable airspeed")));
}

/// Without overlays the model's phugoid response is streamed (only the samples its fit reads
/// are kept); the validation must be the one with overlays, less the overlays, bit for bit,
/// and a model whose response overflows must get the full response's error. The samples of
/// several models computed side by side (`sample_models`, four lanes and a short chunk) must
/// give each model the same validation, and samples of another model must not be used.
#[test]
fn a_validation_without_overlays_is_the_one_with_them_less_the_overlays_bit_for_bit() {
    use ccar60_validate::{
        sample_models, simulate_airframe_tests, validate_against_responses_sampled,
        validate_against_responses_with, Traces,
    };
    let (t, l) = airliner();
    let tol = ToleranceSet::ccar60();
    let mut models = vec![("linearisation", l.clone())];
    let mut m = l.clone();
    m.a[2][1] *= 2.0;
    models.push(("doubled M_alpha", m));
    models.push(("phugoid damping +0.05", phugoid_damping_shifted(&l, 0.05)));
    models.push(("phugoid damping -0.05", phugoid_damping_shifted(&l, -0.05)));
    let mut m = l.clone();
    m.a[0][0] = -1.0;
    models.push(("no phugoid cycle", m));
    // a pitch divergence of +8 /s overflows within the 150 s phugoid test
    let mut m = l.clone();
    m.a[2][2] = 8.0;
    models.push(("overflowing", m));
    // the output matrix far beyond the bound that makes a streamed response certainly finite
    let mut m = l.clone();
    m.c[0][0] = 1e305;
    models.push(("huge output row", m));
    // a model the validation refuses (non-finite entry)
    let mut m = l.clone();
    m.b[1] = f64::NAN;
    models.push(("non-finite", m));
    let plans = [
        plan(),
        TestPlan::default(),
        // 0.5 s: fewer samples after the fit start than the fit keeps (no decimation)
        TestPlan {
            dt_s: 0.5,
            ..TestPlan::default()
        },
    ];
    let mut overflow_errors = 0;
    for p in &plans {
        let unprepared = simulate_airframe_tests(&t, p).unwrap();
        let reference = unprepared.clone().with_phugoid_fit(p).unwrap();
        assert!(reference.is_prepared_for(p));
        let refs: Vec<&LinearModel> = models.iter().map(|(_, m)| m).collect();
        let samples = sample_models(&refs, p);
        assert_eq!(samples.len(), models.len());
        for (k, (name, m)) in models.iter().enumerate() {
            let keep =
                validate_against_responses_with(m, &reference, Some(&l), &tol, p, Traces::Keep);
            let skip =
                validate_against_responses_with(m, &reference, Some(&l), &tol, p, Traces::Skip);
            let sampled =
                validate_against_responses_sampled(m, &samples[k], &reference, Some(&l), &tol, p);
            // the prepared reference skips its own checks and fit: the same validation
            let plain =
                validate_against_responses_with(m, &unprepared, Some(&l), &tol, p, Traces::Skip);
            assert_eq!(
                format!("{plain:?}"),
                format!("{skip:?}"),
                "{name}, dt {}",
                p.dt_s
            );
            assert_eq!(
                format!("{sampled:?}"),
                format!("{skip:?}"),
                "{name}, dt {}",
                p.dt_s
            );
            // another model's samples: the model's own validation all the same
            let other = &samples[(k + 1) % samples.len()];
            let crossed =
                validate_against_responses_sampled(m, other, &reference, Some(&l), &tol, p);
            assert_eq!(
                format!("{crossed:?}"),
                format!("{skip:?}"),
                "{name}, dt {}",
                p.dt_s
            );
            if *name == "non-finite" {
                assert!(skip.is_err(), "{name}");
                continue;
            }
            let keep = keep.map(|mut v| {
                assert!(!v.traces.is_empty(), "{name}");
                v.traces.clear();
                v
            });
            if let Err(e) = &keep {
                overflow_errors += 1;
                assert!(e.to_string().contains("model phugoid"), "{name}: {e}");
            }
            assert_eq!(
                format!("{skip:?}"),
                format!("{keep:?}"),
                "{name}, dt {}",
                p.dt_s
            );
        }
    }
    // the overflowing model errs at every rate; nothing else does
    assert_eq!(overflow_errors, plans.len());
}

/// A reference that fails the checks of a comparison keeps no plan when prepared, and every
/// comparison with it reports the failure as it would without the preparation; a prepared
/// reference is used only with its own plan.
#[test]
fn a_reference_is_trusted_only_for_the_plan_it_was_prepared_for_and_only_when_it_passed() {
    use ccar60_validate::{simulate_airframe_tests, validate_against_responses_with, Traces};
    let (t, l) = airliner();
    let tol = ToleranceSet::ccar60();
    let p = plan();
    let good = simulate_airframe_tests(&t, &p).unwrap();
    // a non-finite pitch rate after the fit start: the fit (of the airspeed) still succeeds
    let mut bad = good.clone();
    let k = bad.phugoid.q_rad_s.len() - 3;
    bad.phugoid.q_rad_s[k] = f64::NAN;
    let prepared_bad = bad.clone().with_phugoid_fit(&p).unwrap();
    assert!(!prepared_bad.is_prepared_for(&p));
    for traces in [Traces::Skip, Traces::Keep] {
        let e = validate_against_responses_with(&l, &prepared_bad, Some(&l), &tol, &p, traces)
            .unwrap_err();
        assert!(e.to_string().contains("reference phugoid q_rad_s"), "{e}");
        assert_eq!(
            e.to_string(),
            validate_against_responses_with(&l, &bad, Some(&l), &tol, &p, traces)
                .unwrap_err()
                .to_string()
        );
    }
    // prepared for another plan (another fit start; the same fit start with another record
    // length): checked and fitted again, the same result as unprepared
    let unprepared = format!(
        "{:?}",
        validate_against_responses_with(&l, &good, Some(&l), &tol, &p, Traces::Skip)
    );
    for other in [
        TestPlan {
            phugoid_fit_delay_s: p.phugoid_fit_delay_s + 1.0,
            ..p
        },
        TestPlan {
            phugoid_record_s: p.phugoid_record_s - 10.0,
            ..p
        },
    ] {
        let for_other = simulate_airframe_tests(&t, &other)
            .unwrap()
            .with_phugoid_fit(&other)
            .unwrap();
        assert!(for_other.is_prepared_for(&other) && !for_other.is_prepared_for(&p));
        let swapped = good.clone().with_phugoid_fit(&other).unwrap();
        // the responses of `p` prepared for `other`: off `other`'s grid when the record
        // differs, so not prepared at all; otherwise prepared for `other` only
        if other.phugoid_record_s != p.phugoid_record_s {
            assert!(!swapped.is_prepared_for(&other));
        }
        assert_eq!(
            format!(
                "{:?}",
                validate_against_responses_with(&l, &swapped, Some(&l), &tol, &p, Traces::Skip)
            ),
            unprepared
        );
        // the responses of `other` compared to `p`: the grid check of the comparison fails
        let e = validate_against_responses_with(&l, &for_other, Some(&l), &tol, &p, Traces::Skip);
        if other.phugoid_record_s != p.phugoid_record_s {
            assert!(
                format!("{e:?}").contains("not on the same time grid"),
                "{e:?}"
            );
        }
    }
    // a reference that fails only the grid check keeps no plan, and reports the failure
    let mut off_grid = good.clone();
    off_grid.phugoid.t_s[5] += 1e-3;
    let off_grid = off_grid.with_phugoid_fit(&p).unwrap();
    assert!(!off_grid.is_prepared_for(&p));
    let e = validate_against_responses_with(&l, &off_grid, Some(&l), &tol, &p, Traces::Skip)
        .unwrap_err();
    assert!(e.to_string().contains("not on the same time grid"), "{e}");
    // a prepared reference changed in length afterwards is checked in full (no panic)
    let mut shortened = good.clone().with_phugoid_fit(&p).unwrap();
    shortened.short_period.theta_rad.truncate(10);
    let mut unshortened = good.clone();
    unshortened.short_period.theta_rad.truncate(10);
    for traces in [Traces::Skip, Traces::Keep] {
        let e = validate_against_responses_with(&l, &shortened, Some(&l), &tol, &p, traces)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            validate_against_responses_with(&l, &unshortened, Some(&l), &tol, &p, traces)
                .unwrap_err()
                .to_string()
        );
    }
    let mut emptied = good.clone().with_phugoid_fit(&p).unwrap();
    emptied.phugoid = Default::default();
    assert!(
        validate_against_responses_with(&l, &emptied, Some(&l), &tol, &p, Traces::Skip).is_err()
    );
}

/// Model samples are used only with the plan they were made for.
#[test]
fn model_samples_of_another_plan_are_not_used() {
    use ccar60_validate::{
        sample_models, simulate_airframe_tests, validate_against_responses_sampled,
        validate_against_responses_with, Traces,
    };
    let (t, l) = airliner();
    let tol = ToleranceSet::ccar60();
    let p = plan();
    let q = TestPlan {
        phugoid_record_s: p.phugoid_record_s - 20.0,
        ..p
    };
    let reference = simulate_airframe_tests(&t, &q)
        .unwrap()
        .with_phugoid_fit(&q)
        .unwrap();
    let of_p = sample_models(&[&l], &p);
    assert_eq!(
        format!(
            "{:?}",
            validate_against_responses_sampled(&l, &of_p[0], &reference, Some(&l), &tol, &q)
        ),
        format!(
            "{:?}",
            validate_against_responses_with(&l, &reference, Some(&l), &tol, &q, Traces::Skip)
        )
    );
}
