//! The objective tests: virtual flight test against the nonlinear airframe, proof of match
//! against a measured record, and the response-to-response comparison both use.

use crate::error::ValidationError;
use crate::fit::{fit_damped_sinusoid, AmplitudeChange, SinusoidFit};
use crate::report::{ChannelStats, Check, PhugoidCrossCheck, Trace, Validation};
use crate::tolerance::ToleranceSet;
use aero_model::{
    modes, simulate_open_loop, DiscreteLanes, FlightRecord, LinearModel, Mode, ModeSummary, Output,
    Trim,
};

/// One knot, m/s.
const KT_MPS: f64 = 1852.0 / 3600.0;

/// An elevator deflection history (deviation from trim, rad), sampled at `k dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum ElevatorInput {
    /// `+amplitude` on `[start, start + step)`, `-amplitude` on `[start + step, start + 2 step)`.
    Doublet {
        /// Deflection of the first half, rad (positive trailing edge down).
        amplitude_rad: f64,
        /// Onset, s.
        start_s: f64,
        /// Length of each half, s.
        step_s: f64,
    },
    /// `+amplitude` on `[start, start + width)`.
    Pulse {
        /// Deflection, rad.
        amplitude_rad: f64,
        /// Onset, s.
        start_s: f64,
        /// Length, s.
        width_s: f64,
    },
}

impl ElevatorInput {
    /// Deflection deviation at time `t_s`, rad.
    pub fn value_at(&self, t_s: f64) -> f64 {
        match *self {
            ElevatorInput::Doublet {
                amplitude_rad,
                start_s,
                step_s,
            } => {
                if t_s >= start_s && t_s < start_s + step_s {
                    amplitude_rad
                } else if t_s >= start_s + step_s && t_s < start_s + 2.0 * step_s {
                    -amplitude_rad
                } else {
                    0.0
                }
            }
            ElevatorInput::Pulse {
                amplitude_rad,
                start_s,
                width_s,
            } => {
                if t_s >= start_s && t_s < start_s + width_s {
                    amplitude_rad
                } else {
                    0.0
                }
            }
        }
    }

    /// Onset, s.
    pub fn start_s(&self) -> f64 {
        match *self {
            ElevatorInput::Doublet { start_s, .. } | ElevatorInput::Pulse { start_s, .. } => {
                start_s
            }
        }
    }

    /// End of the input (the free response starts here), s.
    pub fn end_s(&self) -> f64 {
        match *self {
            ElevatorInput::Doublet {
                start_s, step_s, ..
            } => start_s + 2.0 * step_s,
            ElevatorInput::Pulse {
                start_s, width_s, ..
            } => start_s + width_s,
        }
    }

    /// `n` samples at `k dt_s`.
    pub fn samples(&self, dt_s: f64, n: usize) -> Vec<f64> {
        (0..n).map(|k| self.value_at(k as f64 * dt_s)).collect()
    }

    fn validate(&self, amplitude_key: &'static str) -> Result<(), ValidationError> {
        let (amp, start, len, len_key) = match *self {
            ElevatorInput::Doublet {
                amplitude_rad,
                start_s,
                step_s,
            } => (amplitude_rad, start_s, step_s, "step_s"),
            ElevatorInput::Pulse {
                amplitude_rad,
                start_s,
                width_s,
            } => (amplitude_rad, start_s, width_s, "width_s"),
        };
        let bad = |key: &'static str, value: f64, reason: &'static str| {
            Err(ValidationError::InvalidPlan { key, value, reason })
        };
        if !amp.is_finite() || amp == 0.0 || amp.abs() > 0.5 {
            return bad(
                amplitude_key,
                amp,
                "the elevator amplitude must be non-zero and within +-0.5 rad",
            );
        }
        if !start.is_finite() || start < 0.0 {
            return bad(
                "start_s",
                start,
                "the onset must be finite and not negative",
            );
        }
        if !len.is_finite() || len <= 0.0 {
            return bad(len_key, len, "must be finite and positive");
        }
        Ok(())
    }
}

/// The virtual flight test: inputs, record lengths and sample interval.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TestPlan {
    /// Sample interval of both simulations, s.
    pub dt_s: f64,
    /// Input of the phugoid test (2.c.9).
    pub phugoid_input: ElevatorInput,
    /// Length of the phugoid record from t = 0, s.
    pub phugoid_record_s: f64,
    /// The phugoid fit starts this long after the end of the input (the short-period
    /// transient has died out), s.
    pub phugoid_fit_delay_s: f64,
    /// Input of the short-period test (2.c.10).
    pub short_period_input: ElevatorInput,
    /// Length of the short-period run after the onset of its input, s; the comparison
    /// window is the shorter of this and the tolerance set's `short_period.window_s`.
    pub short_period_window_s: f64,
}

impl Default for TestPlan {
    /// 100 Hz. Phugoid: a 2 deg, 4 s elevator pulse at 1 s, then 150 s in all (the fit from
    /// 15 s holds more than three 41-s phugoid cycles of the research airliner). Short period:
    /// a 14 deg doublet, trailing edge up first, of 3 s steps at 1 s (the shape and size of the
    /// paper's Fig. 10 (a)), 20 s window. The size matters: the pitch-rate tolerance
    /// (2 deg/s) is wide against this airliner's pitch rates, so a gentle doublet cannot tell
    /// a doubled `M_alpha` from the truth; at 14 deg the normal acceleration does, while the
    /// nonlinearity of the airframe stays well inside the band.
    fn default() -> Self {
        TestPlan {
            dt_s: 0.01,
            phugoid_input: ElevatorInput::Pulse {
                amplitude_rad: 2f64.to_radians(),
                start_s: 1.0,
                width_s: 4.0,
            },
            phugoid_record_s: 150.0,
            phugoid_fit_delay_s: 10.0,
            short_period_input: ElevatorInput::Doublet {
                amplitude_rad: -14f64.to_radians(),
                start_s: 1.0,
                step_s: 3.0,
            },
            short_period_window_s: 20.0,
        }
    }
}

impl TestPlan {
    /// Checks the plan; the error names the field.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let bad = |key: &'static str, value: f64, reason: &'static str| {
            Err(ValidationError::InvalidPlan { key, value, reason })
        };
        if !self.dt_s.is_finite() || self.dt_s <= 0.0 || self.dt_s > 0.5 {
            return bad("dt_s", self.dt_s, "must lie in (0, 0.5] s");
        }
        self.phugoid_input.validate("phugoid_input.amplitude_rad")?;
        self.short_period_input
            .validate("short_period_input.amplitude_rad")?;
        if !self.phugoid_fit_delay_s.is_finite() || self.phugoid_fit_delay_s < 0.0 {
            return bad(
                "phugoid_fit_delay_s",
                self.phugoid_fit_delay_s,
                "must be finite and not negative",
            );
        }
        let fit_start = self.phugoid_fit_start_s();
        if !self.phugoid_record_s.is_finite() || self.phugoid_record_s <= fit_start {
            return bad(
                "phugoid_record_s",
                self.phugoid_record_s,
                "must extend beyond the end of the input plus the fit delay",
            );
        }
        if !self.short_period_window_s.is_finite() || self.short_period_window_s <= 0.0 {
            return bad(
                "short_period_window_s",
                self.short_period_window_s,
                "must be finite and positive",
            );
        }
        let n = (self.phugoid_record_s / self.dt_s).max(self.short_period_samples() as f64);
        if n > 5.0e6 {
            return bad(
                "dt_s",
                self.dt_s,
                "gives more than 5 million samples per test",
            );
        }
        Ok(())
    }

    /// Where the phugoid fit starts: the end of the input plus the fit delay, s.
    fn phugoid_fit_start_s(&self) -> f64 {
        self.phugoid_input.end_s() + self.phugoid_fit_delay_s
    }

    fn phugoid_samples(&self) -> usize {
        (self.phugoid_record_s / self.dt_s).round() as usize + 1
    }

    fn short_period_samples(&self) -> usize {
        ((self.short_period_input.start_s() + self.short_period_window_s) / self.dt_s).round()
            as usize
            + 1
    }
}

/// Time histories of one side of a test, as deviations from the reference point (trim).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Response {
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Elevator deviation, rad.
    pub de_rad: Vec<f64>,
    /// Airspeed deviation, m/s.
    pub airspeed_mps: Vec<f64>,
    /// Angle-of-attack deviation, rad.
    pub alpha_rad: Vec<f64>,
    /// Pitch-rate deviation, rad/s.
    pub q_rad_s: Vec<f64>,
    /// Pitch-attitude deviation, rad.
    pub theta_rad: Vec<f64>,
    /// Load-factor deviation, g.
    pub nz_g: Vec<f64>,
}

/// The responses of one side (reference or model) to both tests of a [`TestPlan`].
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TestResponses {
    /// Phugoid test.
    pub phugoid: Response,
    /// Short-period test.
    pub short_period: Response,
    /// The plan these responses were prepared for as a reference, and the damped-sinusoid
    /// fit of their phugoid airspeed ([`TestResponses::with_phugoid_fit`]; private, so only
    /// that preparation sets it).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub(crate) phugoid_fit: Option<(TestPlan, crate::fit::SinusoidFit)>,
}

impl TestResponses {
    /// The responses of both tests, not prepared ([`TestResponses::with_phugoid_fit`]).
    pub fn new(phugoid: Response, short_period: Response) -> Self {
        TestResponses {
            phugoid,
            short_period,
            phugoid_fit: None,
        }
    }

    /// Prepares these responses as the reference of comparisons to `plan` (a campaign
    /// compares many models with one reference): fits the phugoid airspeed once, and keeps
    /// the fit and the plan only when the responses pass the checks [`compare`] makes of a
    /// reference (every sample finite, the phugoid test on the plan's grid) and the plan its
    /// own. [`compare`] to that plan then neither checks nor fits them again (the result is
    /// the same); it still checks that every channel has one value per sample, so responses
    /// changed afterwards in length are checked in full. Responses changed afterwards in
    /// their values must be prepared again: the kept fit and checks are those of the values
    /// prepared. Responses that fail a check keep nothing, and each comparison reports the
    /// failure, as without the preparation.
    ///
    /// # Errors
    /// The fit of the phugoid airspeed failing.
    pub fn with_phugoid_fit(mut self, plan: &TestPlan) -> Result<Self, ValidationError> {
        let fit_start = plan.phugoid_fit_start_s();
        let fit = phugoid_fit(&self.phugoid, fit_start)?;
        let checked = plan.validate().is_ok()
            && check_reference(&self, plan.phugoid_samples(), plan.dt_s).is_ok();
        self.phugoid_fit = checked.then_some((*plan, fit));
        Ok(self)
    }

    /// Whether these responses were prepared for `plan` ([`TestResponses::with_phugoid_fit`]).
    pub fn is_prepared_for(&self, plan: &TestPlan) -> bool {
        self.prepared_fit(plan).is_some()
    }

    /// The fit of a preparation for `plan`, when the responses still have the shape they were
    /// prepared with (one value per sample in every channel, the plan's number of phugoid
    /// samples).
    fn prepared_fit(&self, plan: &TestPlan) -> Option<&crate::fit::SinusoidFit> {
        match &self.phugoid_fit {
            Some((p, fit))
                if same_plan(p, plan)
                    && self.phugoid.t_s.len() == plan.phugoid_samples()
                    && one_value_per_sample(&self.phugoid)
                    && one_value_per_sample(&self.short_period) =>
            {
                Some(fit)
            }
            _ => None,
        }
    }
}

/// `a` and `b` hold the same doubles bit for bit (`==` would take -0 for +0 and refuse NaN),
/// so precomputed samples and preparations are used only with exactly their own inputs.
fn same_model(a: &LinearModel, b: &LinearModel) -> bool {
    let bits = |m: &LinearModel| -> Vec<u64> {
        m.a.iter()
            .flatten()
            .chain(&m.b)
            .chain(m.c.iter().flatten())
            .chain(&m.d)
            .chain(&m.y_ref)
            .chain([&m.airspeed_ref_mps])
            .map(|v| v.to_bits())
            .collect()
    };
    bits(a) == bits(b)
}

/// [`same_model`] for plans.
fn same_plan(a: &TestPlan, b: &TestPlan) -> bool {
    let input = |e: &ElevatorInput| -> [u64; 4] {
        match *e {
            ElevatorInput::Doublet {
                amplitude_rad,
                start_s,
                step_s,
            } => [
                0,
                amplitude_rad.to_bits(),
                start_s.to_bits(),
                step_s.to_bits(),
            ],
            ElevatorInput::Pulse {
                amplitude_rad,
                start_s,
                width_s,
            } => [
                1,
                amplitude_rad.to_bits(),
                start_s.to_bits(),
                width_s.to_bits(),
            ],
        }
    };
    // (every field named: a new field of the plan must be added here)
    let bits = |p: &TestPlan| {
        let TestPlan {
            dt_s,
            phugoid_input,
            phugoid_record_s,
            phugoid_fit_delay_s,
            short_period_input,
            short_period_window_s,
        } = *p;
        (
            [
                dt_s,
                phugoid_record_s,
                phugoid_fit_delay_s,
                short_period_window_s,
            ]
            .map(f64::to_bits),
            input(&phugoid_input),
            input(&short_period_input),
        )
    };
    bits(a) == bits(b)
}

/// Every channel of `r` has one value per time (the length part of [`check_response`]).
fn one_value_per_sample(r: &Response) -> bool {
    let n = r.t_s.len();
    channels(r).iter().all(|(_, c)| c.len() == n)
}

/// The channels of a response beside its time, with their field names.
fn channels(r: &Response) -> [(&'static str, &Vec<f64>); 6] {
    [
        ("de_rad", &r.de_rad),
        ("airspeed_mps", &r.airspeed_mps),
        ("alpha_rad", &r.alpha_rad),
        ("q_rad_s", &r.q_rad_s),
        ("theta_rad", &r.theta_rad),
        ("nz_g", &r.nz_g),
    ]
}

/// The checks of a reference's own responses that [`compare`] makes: every sample finite, and
/// the phugoid test on the grid `k dt_s`, `k = 0..n` (that of the model's response).
fn check_reference(reference: &TestResponses, n: usize, dt_s: f64) -> Result<(), ValidationError> {
    check_response(&reference.phugoid, "reference phugoid")?;
    check_response(&reference.short_period, "reference short period")?;
    same_uniform_grid(&reference.phugoid, n, dt_s, "phugoid test")
}

fn phugoid_fit(r: &Response, fit_start: f64) -> Result<crate::fit::SinusoidFit, ValidationError> {
    let t = &r.t_s;
    let k0 = t.partition_point(|&x| x < fit_start - 1e-9);
    fit_decimated(&t[k0..], &r.airspeed_mps[k0..])
}

fn check_model(model: &LinearModel) -> Result<(), ValidationError> {
    let all = model
        .a
        .iter()
        .flatten()
        .chain(model.b.iter())
        .chain(model.c.iter().flatten())
        .chain(model.d.iter());
    if all.into_iter().any(|v| !v.is_finite()) {
        return Err(ValidationError::BadModel(
            "the linear model has non-finite entries".into(),
        ));
    }
    Ok(())
}

/// The model's response from zero deviation, as [`LinearModel::simulate`] computes it, written
/// straight into the channels the tests compare.
fn linear_response(model: &LinearModel, dt_s: f64, du: Vec<f64>) -> Response {
    let [r] = linear_response_lanes([model], dt_s, &du);
    r
}

/// [`linear_response`] of `L` models side by side ([`DiscreteLanes`]: each lane bit for bit
/// its model alone).
fn linear_response_lanes<const L: usize>(
    models: [&LinearModel; L],
    dt_s: f64,
    du: &[f64],
) -> [Response; L] {
    let n = du.len();
    let discrete = models.map(|m| m.discretise(dt_s));
    let dm = DiscreteLanes::new(discrete.each_ref());
    let t_s: Vec<f64> = (0..n).map(|k| k as f64 * dt_s).collect();
    let mut r: [Response; L] = std::array::from_fn(|_| Response {
        t_s: t_s.clone(),
        airspeed_mps: Vec::with_capacity(n),
        alpha_rad: Vec::with_capacity(n),
        q_rad_s: Vec::with_capacity(n),
        theta_rad: Vec::with_capacity(n),
        nz_g: Vec::with_capacity(n),
        de_rad: du.to_vec(),
    });
    let mut x = [[0.0; L]; 4];
    for &u in du {
        for (l, rl) in r.iter_mut().enumerate() {
            let y = models[l].output(&x.map(|v| v[l]), u);
            rl.airspeed_mps.push(y[Output::Airspeed.index()]);
            rl.alpha_rad.push(y[Output::Alpha.index()]);
            rl.q_rad_s.push(y[Output::Q.index()]);
            rl.theta_rad.push(y[Output::Theta.index()]);
            rl.nz_g.push(y[Output::Nz.index()]);
        }
        x = dm.step(&x, u);
    }
    r
}

/// The samples of a model's phugoid response that its fit reads, and the grid they are on.
#[derive(Debug, Clone, PartialEq)]
struct SampledPhugoid {
    /// Samples of the whole response (its grid is `k dt_s`, `k = 0..n`).
    n: usize,
    dt_s: f64,
    /// The times and airspeed deviations [`phugoid_fit`] hands to the fit: every `step`-th
    /// sample from the fit start, as [`fit_decimated`] keeps them.
    t_s: Vec<f64>,
    y: Vec<f64>,
}

/// The model's phugoid response as [`linear_response`] computes it (the same recurrence, so
/// the same bits), keeping only the airspeed samples the fit reads instead of five channels
/// of every sample: the test is 150 s at the record's rate, and the fit reads at most
/// [`MAX_FIT_SAMPLES`] of its samples.
///
/// `None` unless every sample of the whole response is certainly finite, which the full
/// response's check would otherwise establish: each state and input stays within
/// `L = 1e300 / (1 + S)`, `S` the largest `sum_j |c_ij| + |d_i|` of the output rows, so
/// every output is at most `S L < 1e300` (a NaN fails the bound). The caller then computes
/// the full response, whose checks name the first bad sample.
fn sampled_phugoid(model: &LinearModel, plan: &TestPlan, fit_start: f64) -> Option<SampledPhugoid> {
    let [one] = sampled_phugoid_lanes([model], plan, fit_start);
    one
}

/// [`sampled_phugoid`] of `L` models side by side: each step of the recurrence advances every
/// model (the same operations lane by lane, so each lane's bits are those of its model alone),
/// since a step of one model is a chain of dependent additions (about 15 cycles) and four
/// models' chains fit in the same time (issue 19).
fn sampled_phugoid_lanes<const L: usize>(
    models: [&LinearModel; L],
    plan: &TestPlan,
    fit_start: f64,
) -> [Option<SampledPhugoid>; L] {
    let n = plan.phugoid_samples();
    let dt_s = plan.dt_s;
    let du = plan.phugoid_input.samples(dt_s, n);
    // the fit's first sample: `partition_point` on the grid, as `phugoid_fit` takes it (the
    // grid and the validated plan's fit start are finite, so `>=` negates `<`)
    let k0 = (0..n)
        .position(|k| k as f64 * dt_s >= fit_start - 1e-9)
        .unwrap_or(n);
    let step = decimation_step(n - k0);
    let limit: [f64; L] = models.map(|model| {
        let s = model
            .c
            .iter()
            .zip(&model.d)
            .map(|(c, d)| c.iter().map(|v| v.abs()).sum::<f64>() + d.abs())
            .fold(0.0, f64::max);
        1e300 / (1.0 + s)
    });
    let usable: [bool; L] = limit.map(|l| !(l.is_nan() || l <= 0.0));
    if !usable.contains(&true) {
        return std::array::from_fn(|_| None);
    }
    // a lane without a usable bound runs with the bound of infinity (and is not returned)
    let limit =
        std::array::from_fn::<f64, L, _>(|l| if usable[l] { limit[l] } else { f64::INFINITY });
    let discrete = models.map(|m| m.discretise(dt_s));
    let dm = DiscreteLanes::new(discrete.each_ref());
    let kept = (n - k0).div_ceil(step);
    let mut t_s = Vec::with_capacity(kept);
    let mut y: [Vec<f64>; L] = std::array::from_fn(|_| Vec::with_capacity(kept));
    let mut bounded = [true; L];
    let mut x = [[0.0; L]; 4];
    // Runs of steps between the kept samples, in a loop with no call in it (a possible call,
    // such as a `push` that may grow, made the state live on the stack across every step;
    // issue 19). The steps and kept samples are those of one loop over every sample.
    let mut k = 0;
    let mut next = k0;
    while k < n {
        if k == next {
            t_s.push(k as f64 * dt_s);
            for (l, yl) in y.iter_mut().enumerate() {
                yl.push(models[l].output(&x.map(|v| v[l]), du[k])[Output::Airspeed.index()]);
            }
            next += step;
        }
        let end = next.min(n).max(k + 1);
        for &u in &du[k..end] {
            for l in 0..L {
                bounded[l] &= (x[0][l].abs() <= limit[l])
                    & (x[1][l].abs() <= limit[l])
                    & (x[2][l].abs() <= limit[l])
                    & (x[3][l].abs() <= limit[l])
                    & (u.abs() <= limit[l]);
            }
            x = dm.step(&x, u);
        }
        k = end;
    }
    let mut y = y.into_iter();
    std::array::from_fn(|l| {
        let y = y.next().expect("one series per lane");
        (usable[l] && bounded[l]).then(|| SampledPhugoid {
            n,
            dt_s,
            t_s: t_s.clone(),
            y,
        })
    })
}

/// Responses of a linear model to the plan's inputs (exact ZOH discretisation, from zero
/// deviation).
pub fn simulate_model_tests(
    model: &LinearModel,
    plan: &TestPlan,
) -> Result<TestResponses, ValidationError> {
    plan.validate()?;
    check_model(model)?;
    let ph = plan
        .phugoid_input
        .samples(plan.dt_s, plan.phugoid_samples());
    let sp = plan
        .short_period_input
        .samples(plan.dt_s, plan.short_period_samples());
    Ok(TestResponses {
        phugoid_fit: None,
        phugoid: linear_response(model, plan.dt_s, ph),
        short_period: linear_response(model, plan.dt_s, sp),
    })
}

fn airframe_response(trim: &Trim, dt_s: f64, du: Vec<f64>) -> Result<Response, ValidationError> {
    let de: Vec<f64> = du.iter().map(|d| trim.elevator_rad + d).collect();
    let rec = simulate_open_loop(&trim.airframe, trim.state, &de, dt_s, None)?;
    let nz0 = trim.nz_g();
    let x0 = trim.state;
    Ok(Response {
        t_s: (0..du.len()).map(|k| k as f64 * dt_s).collect(),
        airspeed_mps: rec
            .airspeed_mps
            .iter()
            .map(|v| v - x0.airspeed_mps)
            .collect(),
        alpha_rad: rec.alpha_rad.iter().map(|v| v - x0.alpha_rad).collect(),
        q_rad_s: rec.q_rad_s.iter().map(|v| v - x0.q_rad_s).collect(),
        theta_rad: rec.theta_rad.iter().map(|v| v - x0.theta_rad).collect(),
        nz_g: rec.nz_g.iter().map(|v| v - nz0).collect(),
        de_rad: du,
    })
}

/// Responses of the nonlinear airframe at `trim` (open loop: no flight-control law, the
/// throttle fixed) to the plan's inputs, as deviations from trim.
pub fn simulate_airframe_tests(
    trim: &Trim,
    plan: &TestPlan,
) -> Result<TestResponses, ValidationError> {
    plan.validate()?;
    let ph = plan
        .phugoid_input
        .samples(plan.dt_s, plan.phugoid_samples());
    let sp = plan
        .short_period_input
        .samples(plan.dt_s, plan.short_period_samples());
    Ok(TestResponses {
        phugoid_fit: None,
        phugoid: airframe_response(trim, plan.dt_s, ph)?,
        short_period: airframe_response(trim, plan.dt_s, sp)?,
    })
}

fn summary(m: &Mode) -> ModeSummary {
    ModeSummary::of(m)
}

fn renamed(e: ValidationError, name: &str) -> ValidationError {
    match e {
        ValidationError::NoOscillation { reason, .. } => ValidationError::NoOscillation {
            signal: name.into(),
            reason,
        },
        ValidationError::BadData { reason, .. } => ValidationError::BadData {
            what: name.into(),
            reason,
        },
        other => other,
    }
}

/// Percent error of `model` against `reference` (finite: `reference` is never zero here).
fn pct(reference: f64, model: f64) -> f64 {
    100.0 * (model - reference).abs() / reference.abs()
}

/// The model's phugoid fit, or `None` with a note when its free response does not oscillate
/// (a failed phugoid test of the model, not an error of the validation).
fn model_phugoid_fit(
    fit: Result<SinusoidFit, ValidationError>,
    name: &str,
    notes: &mut Vec<String>,
) -> Result<Option<SinusoidFit>, ValidationError> {
    match fit {
        Ok(f) => Ok(Some(f)),
        Err(ValidationError::NoOscillation { reason, .. }) => {
            notes.push(format!(
                "{name} does not oscillate ({reason}): the model fails the phugoid checks"
            ));
            Ok(None)
        }
        Err(e) => Err(renamed(e, name)),
    }
}

/// The phugoid rows from two fits; with no model fit (no oscillation) every row fails, with
/// no model value and no error.
fn phugoid_checks(
    r: &SinusoidFit,
    m: Option<&SinusoidFit>,
    tol: &ToleranceSet,
    notes: &mut Vec<String>,
) -> Vec<Check> {
    let Some(m) = m else {
        let t = &tol.phugoid;
        let rows = [
            ("period", r.period_s, "%", "s", t.period_pct),
            (
                r.amplitude_change.quantity(),
                r.amplitude_time_s,
                "%",
                "s",
                t.time_to_half_or_double_pct,
            ),
            (
                "damping ratio",
                r.damping_ratio,
                "",
                "",
                t.damping_ratio_abs,
            ),
        ];
        return rows
            .iter()
            .map(|&(quantity, reference, unit, vu, tl)| Check {
                subject: "phugoid".into(),
                quantity: quantity.into(),
                reference,
                model: None,
                error: None,
                unit: unit.into(),
                value_unit: vu.into(),
                tolerance: tl,
                passed: false,
                decided_by: None,
            })
            .collect();
    };
    let t = &tol.phugoid;
    let row = |quantity: &str, reference, model, error: f64, unit: &str, vu: &str, tl: f64| Check {
        subject: "phugoid".into(),
        quantity: quantity.into(),
        reference,
        model: Some(model),
        error: Some(error),
        unit: unit.into(),
        value_unit: vu.into(),
        tolerance: tl,
        passed: error <= tl,
        decided_by: None,
    };
    if r.amplitude_change != m.amplitude_change {
        notes.push(format!(
            "the model's phugoid {} where the reference's {}: the amplitude-time error is taken between signed times and exceeds 100 %",
            if m.amplitude_change == AmplitudeChange::Halving { "decays" } else { "grows" },
            if r.amplitude_change == AmplitudeChange::Halving { "decays" } else { "grows" },
        ));
    }
    vec![
        row(
            "period",
            r.period_s,
            m.period_s,
            pct(r.period_s, m.period_s),
            "%",
            "s",
            t.period_pct,
        ),
        row(
            r.amplitude_change.quantity(),
            r.amplitude_time_s,
            m.amplitude_time_s,
            pct(r.signed_amplitude_time_s(), m.signed_amplitude_time_s()),
            "%",
            "s",
            t.time_to_half_or_double_pct,
        ),
        row(
            "damping ratio",
            r.damping_ratio,
            m.damping_ratio,
            (m.damping_ratio - r.damping_ratio).abs(),
            "",
            "",
            t.damping_ratio_abs,
        ),
    ]
}

/// Marks the less restrictive of two alternative rows as deciding; returns the pair's result.
fn decide(checks: &mut [Check], i: usize, j: usize) -> bool {
    // A row without an error (the model lacks the quantity) is never preferred over one with
    // an error; when both lack one, the pair fails whichever decides.
    let ratio = |c: &Check| c.error.map_or(f64::INFINITY, |e| e / c.tolerance);
    let (ri, rj) = (ratio(&checks[i]), ratio(&checks[j]));
    let w = if rj < ri { j } else { i };
    let q = checks[w].quantity.clone();
    checks[i].decided_by = Some(q.clone());
    checks[j].decided_by = Some(q);
    checks[w].passed
}

/// Largest `|model - reference|` over `range` of two scaled series: (error, reference, model).
fn largest_difference(
    reference: &[f64],
    model: &[f64],
    range: std::ops::Range<usize>,
    scale: f64,
) -> (f64, f64, f64) {
    let mut best = (0.0, 0.0, 0.0);
    let mut first = true;
    for k in range {
        let (r, m) = (reference[k] * scale, model[k] * scale);
        let e = (m - r).abs();
        if first || e > best.0 {
            best = (e, r, m);
            first = false;
        }
    }
    best
}

struct SpChannel<'a> {
    quantity: &'static str,
    unit: &'static str,
    reference: &'a [f64],
    model: &'a [f64],
    scale: f64,
    tolerance: f64,
}

fn sp_channels<'a>(r: &'a Response, m: &'a Response, tol: &ToleranceSet) -> [SpChannel<'a>; 3] {
    let s = &tol.short_period;
    [
        SpChannel {
            quantity: "pitch angle",
            unit: "deg",
            reference: &r.theta_rad,
            model: &m.theta_rad,
            scale: 1f64.to_degrees(),
            tolerance: s.pitch_angle_deg,
        },
        SpChannel {
            quantity: "pitch rate",
            unit: "deg/s",
            reference: &r.q_rad_s,
            model: &m.q_rad_s,
            scale: 1f64.to_degrees(),
            tolerance: s.pitch_rate_deg_s,
        },
        SpChannel {
            quantity: "normal acceleration",
            unit: "g",
            reference: &r.nz_g,
            model: &m.nz_g,
            scale: 1.0,
            tolerance: s.normal_acceleration_g,
        },
    ]
}

/// The short-period rows (largest difference over `range`); returns them and the result.
fn short_period_checks(
    r: &Response,
    m: &Response,
    tol: &ToleranceSet,
    range: std::ops::Range<usize>,
) -> (Vec<Check>, bool) {
    let mut checks: Vec<Check> = sp_channels(r, m, tol)
        .iter()
        .map(|c| {
            let (error, reference, model) =
                largest_difference(c.reference, c.model, range.clone(), c.scale);
            Check {
                subject: "short period".into(),
                quantity: c.quantity.into(),
                reference,
                model: Some(model),
                error: Some(error),
                unit: c.unit.into(),
                value_unit: c.unit.into(),
                tolerance: c.tolerance,
                passed: error <= c.tolerance,
                decided_by: None,
            }
        })
        .collect();
    let pitch = decide(&mut checks, 0, 1);
    let passed = pitch && checks[2].passed;
    (checks, passed)
}

fn check_response(r: &Response, what: &str) -> Result<(), ValidationError> {
    let n = r.t_s.len();
    for (name, c) in channels(r) {
        check_column(&|| format!("{what} {name}"), c, n, "samples")?;
    }
    Ok(())
}

/// `col` holds `n` finite values; otherwise the error names `what()` and the row (`noun`:
/// what the column's entries are called in the message).
fn check_column(
    what: &dyn Fn() -> String,
    col: &[f64],
    n: usize,
    noun: &str,
) -> Result<(), ValidationError> {
    if col.len() != n {
        return Err(ValidationError::BadData {
            what: what(),
            reason: format!("{} {noun} but {n} times", col.len()),
        });
    }
    if let Some(k) = aero_model::fastmath::first_non_finite(col) {
        return Err(ValidationError::BadData {
            what: what(),
            reason: format!("non-finite value at row {k}"),
        });
    }
    Ok(())
}

fn same_grid(a: &Response, b: &Response, what: &str) -> Result<(), ValidationError> {
    // (`fold` rather than `any`: no early exit, so the pass is vectorised)
    if a.t_s.len() != b.t_s.len()
        || a.t_s.iter().zip(&b.t_s).fold(false, |off, (x, y)| {
            off | ((x - y).abs() > 1e-9 * (1.0 + x.abs()))
        })
    {
        return Err(ValidationError::BadData {
            what: what.into(),
            reason: "the reference and the model are not on the same time grid".into(),
        });
    }
    Ok(())
}

/// [`same_grid`] against the grid `k dt_s`, `k = 0..n`, that [`linear_response`] builds.
fn same_uniform_grid(a: &Response, n: usize, dt_s: f64, what: &str) -> Result<(), ValidationError> {
    // (`fold` rather than `any`: no early exit, so the pass over the 150-s test is vectorised)
    if a.t_s.len() != n
        || a.t_s.iter().enumerate().fold(false, |off, (k, x)| {
            off | ((x - k as f64 * dt_s).abs() > 1e-9 * (1.0 + x.abs()))
        })
    {
        return Err(ValidationError::BadData {
            what: what.into(),
            reason: "the reference and the model are not on the same time grid".into(),
        });
    }
    Ok(())
}

fn overlay(name: &str, unit: &str, t: &[f64], r: &[f64], m: &[f64], scale: f64, tol: f64) -> Trace {
    Trace {
        name: name.into(),
        unit: unit.into(),
        t_s: t.to_vec(),
        reference: r.iter().map(|v| v * scale).collect(),
        model: m.iter().map(|v| v * scale).collect(),
        tolerance: tol,
    }
}

/// Compares two sets of responses to the same [`TestPlan`] (reference against model).
///
/// Phugoid: the same damped-sinusoid estimator fits the airspeed deviation of both from
/// `phugoid_input.end_s() + phugoid_fit_delay_s` to the end; period (% of reference), time to
/// half or double amplitude (% of reference) OR damping ratio (absolute). Short period: the
/// largest difference of pitch angle (deg) OR pitch rate (deg/s), and of normal acceleration
/// (g), over the window from the onset of the input. Identical responses give exactly zero
/// error. No eigenvalue cross-check here (there are no models): see
/// [`validate_against_airframe`].
pub fn compare(
    reference: &TestResponses,
    model: &TestResponses,
    tol: &ToleranceSet,
    plan: &TestPlan,
) -> Result<Validation, ValidationError> {
    compare_with(reference, model, tol, plan, Traces::Keep)
}

/// Whether a validation keeps its reference/model overlays ([`Validation::traces`]): they are
/// what the plots draw, and copies of every sample of both tests, so a campaign that writes
/// no plots skips them. The checks do not depend on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Traces {
    /// Build the overlays.
    #[default]
    Keep,
    /// Leave [`Validation::traces`] empty.
    Skip,
}

/// [`compare`], with or without the overlays.
pub fn compare_with(
    reference: &TestResponses,
    model: &TestResponses,
    tol: &ToleranceSet,
    plan: &TestPlan,
    traces: Traces,
) -> Result<Validation, ValidationError> {
    compare_sides(reference, ModelSide::Full(model), tol, plan, traces)
}

/// The model's side of a comparison.
enum ModelSide<'a> {
    /// Both responses, every sample (checked, gridded, fitted and overlaid as the
    /// reference's).
    Full(&'a TestResponses),
    /// The short-period response in full and, of the phugoid test, only the samples its fit
    /// reads ([`sampled_phugoid`]); no overlays.
    Sampled {
        phugoid: &'a SampledPhugoid,
        short_period: &'a Response,
    },
}

fn compare_sides(
    reference: &TestResponses,
    model: ModelSide<'_>,
    tol: &ToleranceSet,
    plan: &TestPlan,
    traces: Traces,
) -> Result<Validation, ValidationError> {
    tol.validate()?;
    plan.validate()?;
    let model_short_period = match &model {
        ModelSide::Full(m) => &m.short_period,
        ModelSide::Sampled { short_period, .. } => *short_period,
    };
    // A reference prepared for this plan has passed its own checks (in this order, with the
    // model's in between: the first failure is the one reported).
    let prepared = reference.prepared_fit(plan);
    if prepared.is_none() {
        check_response(&reference.phugoid, "reference phugoid")?;
    }
    if let ModelSide::Full(m) = &model {
        check_response(&m.phugoid, "model phugoid")?;
    }
    // (a sampled phugoid is finite at every sample by construction)
    if prepared.is_none() {
        check_response(&reference.short_period, "reference short period")?;
    }
    check_response(model_short_period, "model short period")?;
    match &model {
        ModelSide::Full(m) => same_grid(&reference.phugoid, &m.phugoid, "phugoid test")?,
        // (the samples are on the plan's grid, which a prepared reference was checked on)
        ModelSide::Sampled { phugoid, .. } if prepared.is_none() => {
            same_uniform_grid(&reference.phugoid, phugoid.n, phugoid.dt_s, "phugoid test")?
        }
        ModelSide::Sampled { .. } => {}
    }
    same_grid(
        &reference.short_period,
        model_short_period,
        "short-period test",
    )?;
    let mut notes = Vec::new();

    // Phugoid.
    let fit_start = plan.phugoid_fit_start_s();
    let rf = match prepared {
        Some(fit) => *fit,
        None => phugoid_fit(&reference.phugoid, fit_start)
            .map_err(|e| renamed(e, "reference phugoid airspeed"))?,
    };
    let model_fit = match &model {
        ModelSide::Full(m) => phugoid_fit(&m.phugoid, fit_start),
        ModelSide::Sampled { phugoid, .. } => fit_damped_sinusoid(&phugoid.t_s, &phugoid.y),
    };
    let mf = model_phugoid_fit(model_fit, "the model phugoid airspeed", &mut notes)?;
    let t = &reference.phugoid.t_s;
    let k0 = t.partition_point(|&x| x < fit_start - 1e-9);
    if rf.cycles < 3.0 {
        notes.push(format!(
            "the phugoid fit covers {:.1} reference cycles; Part 60 asks for three (or enough to determine the amplitude time)",
            rf.cycles
        ));
    }
    let mut checks = phugoid_checks(&rf, mf.as_ref(), tol, &mut notes);
    let phugoid_pass = checks[0].passed & decide(&mut checks, 1, 2);

    // Short period.
    let sp_t = &reference.short_period.t_s;
    let onset = plan.short_period_input.start_s();
    let want = tol.short_period.window_s.min(plan.short_period_window_s);
    let end = onset + want;
    let a = sp_t.partition_point(|&x| x < onset - 1e-9);
    let b = sp_t.partition_point(|&x| x <= end + 1e-9);
    if b <= a {
        return Err(ValidationError::BadData {
            what: "short-period test".into(),
            reason: format!("no sample in the comparison window {onset:.2}..{end:.2} s"),
        });
    }
    if tol.short_period.window_s > plan.short_period_window_s {
        notes.push(format!(
            "the short-period comparison window is the plan's {:.1} s, shorter than the tolerance set's {:.1} s",
            plan.short_period_window_s, tol.short_period.window_s
        ));
    }
    let (sp_checks, sp_pass) =
        short_period_checks(&reference.short_period, model_short_period, tol, a..b);
    checks.extend(sp_checks);

    // Overlays.
    let traces = match (traces, &model) {
        (Traces::Keep, ModelSide::Full(m)) => response_overlays(reference, m, tol),
        _ => Vec::new(),
    };
    Ok(Validation {
        tolerances: tol.name.clone(),
        passed: phugoid_pass && sp_pass,
        checks,
        traces,
        channels: Vec::new(),
        notes,
        phugoid: Some(PhugoidCrossCheck {
            fit_start_s: t[k0],
            reference_fit: rf,
            model_fit: mf,
            reference_eigen: None,
            model_eigen: None,
        }),
    })
}

/// The reference/model overlays of a virtual flight test (Fig. 10 style).
fn response_overlays(
    reference: &TestResponses,
    model: &TestResponses,
    tol: &ToleranceSet,
) -> Vec<Trace> {
    let (rp, mp) = (&reference.phugoid, &model.phugoid);
    let (rs, ms) = (&reference.short_period, &model.short_period);
    let deg = 1f64.to_degrees();
    let mut traces = vec![
        overlay(
            "phugoid airspeed",
            "m/s",
            &rp.t_s,
            &rp.airspeed_mps,
            &mp.airspeed_mps,
            1.0,
            0.0,
        ),
        overlay(
            "phugoid pitch angle",
            "deg",
            &rp.t_s,
            &rp.theta_rad,
            &mp.theta_rad,
            deg,
            0.0,
        ),
        overlay(
            "phugoid elevator",
            "deg",
            &rp.t_s,
            &rp.de_rad,
            &mp.de_rad,
            deg,
            0.0,
        ),
        overlay(
            "short period elevator",
            "deg",
            &rs.t_s,
            &rs.de_rad,
            &ms.de_rad,
            deg,
            0.0,
        ),
    ];
    for c in sp_channels(rs, ms, tol) {
        traces.push(overlay(
            &format!("short period {}", c.quantity),
            c.unit,
            &rs.t_s,
            c.reference,
            c.model,
            c.scale,
            c.tolerance,
        ));
    }
    traces.push(overlay(
        "short period airspeed",
        "m/s",
        &rs.t_s,
        &rs.airspeed_mps,
        &ms.airspeed_mps,
        1.0,
        0.0,
    ));
    traces.push(overlay(
        "short period angle of attack",
        "deg",
        &rs.t_s,
        &rs.alpha_rad,
        &ms.alpha_rad,
        deg,
        0.0,
    ));

    traces
}

/// Virtual flight test: reference = the nonlinear airframe (`trim.airframe`, open loop: the
/// flight-control law cut off, as the paper's Section 5 requires), model = the identified
/// linear model, both driven with the SAME elevator deflection history from trim.
///
/// The phugoid eigenvalues of the model and of the linearisation of the reference are
/// reported alongside as a cross-check; they are not the measurement.
///
/// ```
/// use aero_model::{linearise, research_trim};
/// use ccar60_validate::{validate_against_airframe, TestPlan, ToleranceSet};
///
/// let t = research_trim()?;
/// let plan = TestPlan { dt_s: 0.05, ..TestPlan::default() };
/// // a model with twice the true M_alpha fails the short-period tests
/// let mut model = linearise(&t)?;
/// model.a[2][1] *= 2.0;
/// let v = validate_against_airframe(&model, &t, &ToleranceSet::ccar60(), &plan)?;
/// assert!(!v.passed);
/// assert!(v.checks.iter().any(|c| c.subject == "short period" && !c.passed));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn validate_against_airframe(
    model: &LinearModel,
    trim: &Trim,
    tol: &ToleranceSet,
    plan: &TestPlan,
) -> Result<Validation, ValidationError> {
    tol.validate()?;
    plan.validate()?;
    let reference = simulate_airframe_tests(trim, plan)?;
    let reference_linear = aero_model::linearise(trim).ok();
    validate_against_responses(model, &reference, reference_linear.as_ref(), tol, plan)
}

/// As [`validate_against_airframe`], with the reference airframe's responses to `plan`
/// computed once beforehand by [`simulate_airframe_tests`] (a campaign validates many
/// identified models against the same airframe). `reference_linear`, the linearisation of
/// the reference, gives the eigenvalue cross-check.
pub fn validate_against_responses(
    model: &LinearModel,
    reference: &TestResponses,
    reference_linear: Option<&LinearModel>,
    tol: &ToleranceSet,
    plan: &TestPlan,
) -> Result<Validation, ValidationError> {
    validate_against_responses_with(model, reference, reference_linear, tol, plan, Traces::Keep)
}

/// [`validate_against_responses`], with or without the overlays.
pub fn validate_against_responses_with(
    model: &LinearModel,
    reference: &TestResponses,
    reference_linear: Option<&LinearModel>,
    tol: &ToleranceSet,
    plan: &TestPlan,
    traces: Traces,
) -> Result<Validation, ValidationError> {
    validate_prepared(model, None, reference, reference_linear, tol, plan, traces)
}

/// What a validation without overlays ([`Traces::Skip`]) reads of one model's phugoid
/// response, computed beforehand for several models at once by [`sample_models`]; it holds a
/// copy of its model and plan, and [`validate_against_responses_sampled`] uses it only with
/// those.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSamples {
    model: LinearModel,
    plan: TestPlan,
    phugoid: Option<SampledPhugoid>,
    /// The model's short-period response (with the phugoid samples).
    short_period: Option<Response>,
}

/// The phugoid samples of `models` that [`validate_against_responses_sampled`] reads, four
/// models at a time in the lanes of one recurrence (each model's samples are bit for bit
/// those it has alone): the 150-s phugoid test is a chain of dependent steps per model,
/// about 5 % of a Table 1 campaign of many seeds when each model ran alone (issue 19).
///
/// A model with non-finite entries, or a plan that fails [`TestPlan::validate`], gets samples
/// without the phugoid: its validation computes what it needs (and reports the error) itself.
///
/// ```
/// use ccar60_validate::{sample_models, simulate_airframe_tests, validate_against_responses_sampled,
///     validate_against_responses_with, TestPlan, ToleranceSet, Traces};
///
/// let t = aero_model::research_trim()?;
/// let plan = TestPlan { dt_s: 0.05, ..TestPlan::default() };
/// let reference = simulate_airframe_tests(&t, &plan)?;
/// let truth = aero_model::linearise(&t)?;
/// let mut slower = truth.clone();
/// slower.a[0][0] *= 1.5; // two identified models, say
/// let samples = sample_models(&[&truth, &slower], &plan);
/// let tol = ToleranceSet::ccar60();
/// for (model, s) in [&truth, &slower].into_iter().zip(&samples) {
///     let v = validate_against_responses_sampled(model, s, &reference, None, &tol, &plan)?;
///     assert_eq!(v, validate_against_responses_with(model, &reference, None, &tol, &plan, Traces::Skip)?);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn sample_models(models: &[&LinearModel], plan: &TestPlan) -> Vec<ModelSamples> {
    let usable = plan.validate().is_ok();
    let fit_start = plan.phugoid_fit_start_s();
    let good: Vec<usize> = (0..models.len())
        .filter(|&i| usable && check_model(models[i]).is_ok())
        .collect();
    let mut phugoids: Vec<Option<SampledPhugoid>> = vec![None; models.len()];
    let mut short_periods: Vec<Option<Response>> = vec![None; models.len()];
    let sp_input = if good.is_empty() {
        Vec::new()
    } else {
        plan.short_period_input
            .samples(plan.dt_s, plan.short_period_samples())
    };
    for chunk in good.chunks(4) {
        // a chunk of fewer than four fills its empty lanes with its first model
        let lanes: [&LinearModel; 4] =
            std::array::from_fn(|l| models[chunk[l.min(chunk.len() - 1)]]);
        let out = sampled_phugoid_lanes(lanes, plan, fit_start);
        let sp = linear_response_lanes(lanes, plan.dt_s, &sp_input);
        for ((&i, p), r) in chunk.iter().zip(out).zip(sp) {
            // the short period only with the phugoid: a model without samples takes the
            // full path (`simulate_model_tests`)
            short_periods[i] = p.as_ref().map(|_| r);
            phugoids[i] = p;
        }
    }
    models
        .iter()
        .zip(phugoids)
        .zip(short_periods)
        .map(|((m, phugoid), short_period)| ModelSamples {
            model: (*m).clone(),
            plan: *plan,
            phugoid,
            short_period,
        })
        .collect()
}

/// [`validate_against_responses_with`] without overlays ([`Traces::Skip`]), with the model's
/// phugoid samples computed beforehand by [`sample_models`]: the same result. Samples of
/// another model or plan are not used (the phugoid is then computed here, as without them).
pub fn validate_against_responses_sampled(
    model: &LinearModel,
    samples: &ModelSamples,
    reference: &TestResponses,
    reference_linear: Option<&LinearModel>,
    tol: &ToleranceSet,
    plan: &TestPlan,
) -> Result<Validation, ValidationError> {
    let mine =
        (same_model(&samples.model, model) && same_plan(&samples.plan, plan)).then_some(samples);
    validate_prepared(
        model,
        mine,
        reference,
        reference_linear,
        tol,
        plan,
        Traces::Skip,
    )
}

/// [`validate_against_responses_with`], with the model's samples when they were computed
/// beforehand (for this model and plan).
fn validate_prepared(
    model: &LinearModel,
    samples: Option<&ModelSamples>,
    reference: &TestResponses,
    reference_linear: Option<&LinearModel>,
    tol: &ToleranceSet,
    plan: &TestPlan,
    traces: Traces,
) -> Result<Validation, ValidationError> {
    tol.validate()?;
    plan.validate()?;
    check_model(model)?;
    let fit_start = plan.phugoid_fit_start_s();
    use std::borrow::Cow;
    let sampled: Option<(Cow<SampledPhugoid>, Cow<Response>)> = match (traces, samples) {
        (Traces::Skip, Some(s)) => s
            .phugoid
            .as_ref()
            .zip(s.short_period.as_ref())
            .map(|(p, r)| (Cow::Borrowed(p), Cow::Borrowed(r))),
        (Traces::Skip, None) => sampled_phugoid(model, plan, fit_start).map(|p| {
            let sp = plan
                .short_period_input
                .samples(plan.dt_s, plan.short_period_samples());
            (
                Cow::Owned(p),
                Cow::Owned(linear_response(model, plan.dt_s, sp)),
            )
        }),
        (Traces::Keep, _) => None,
    };
    let mut v = match sampled {
        Some((phugoid, short_period)) => {
            let model = ModelSide::Sampled {
                phugoid: &phugoid,
                short_period: &short_period,
            };
            compare_sides(reference, model, tol, plan, traces)?
        }
        None => {
            let response = simulate_model_tests(model, plan)?;
            compare_with(reference, &response, tol, plan, traces)?
        }
    };
    let reference_eigen = reference_linear
        .and_then(|l| modes(&l.a).ok())
        .map(|m| summary(&m.phugoid));
    let model_eigen = modes(&model.a).ok().map(|m| summary(&m.phugoid));
    if model_eigen.is_none() {
        v.notes
            .push("the model's eigenvalues could not be split into two modes".into());
    }
    if let Some(p) = v.phugoid.as_mut() {
        p.reference_eigen = reference_eigen;
        p.model_eigen = model_eigen;
    }
    Ok(v)
}

fn stats(
    channel: &str,
    unit: &str,
    reference: &[f64],
    model: &[f64],
    tolerance: f64,
) -> ChannelStats {
    let n = reference.len().max(1) as f64;
    let mut max_exc: f64 = 0.0;
    let mut out = 0usize;
    let (mut se, mut sr, mut sm) = (0.0, 0.0, 0.0);
    for (r, m) in reference.iter().zip(model) {
        let e = (m - r).abs();
        if e > tolerance {
            out += 1;
            max_exc = max_exc.max(e - tolerance);
        }
        se += (m - r) * (m - r);
        sr += r * r;
        sm += m * m;
    }
    let (rms_e, rms_r, rms_m) = ((se / n).sqrt(), (sr / n).sqrt(), (sm / n).sqrt());
    let den = rms_r + rms_m;
    ChannelStats {
        channel: channel.into(),
        unit: unit.into(),
        tolerance,
        max_exceedance: max_exc,
        fraction_out_of_band: out as f64 / n,
        theil_u: if den > 0.0 { rms_e / den } else { 0.0 },
        rms_error: rms_e,
    }
}

fn record_column<'a>(name: &str, col: &'a [f64], n: usize) -> Result<&'a [f64], ValidationError> {
    check_column(
        &|| format!("flight record column `{name}`"),
        col,
        n,
        "values",
    )?;
    Ok(col)
}

fn optional_column(col: &[f64], n: usize) -> Option<&[f64]> {
    (col.len() == n && col.iter().all(|v| v.is_finite())).then_some(col)
}

/// Proof of match against a measured record: the recorded deflection drives the model from
/// the recorded initial state.
///
/// The reference point is the record's first sample, assumed steady flight at the model's
/// reference condition (the model starts at zero deviation; the input is `de - de[0]`; every
/// channel is compared as the deviation from its first sample). `channels` get the largest
/// exceedance, the fraction of samples out of band and Theil's inequality coefficient for
/// pitch angle, pitch rate and normal acceleration (and angle of attack and airspeed where
/// the record has them: a column is used when it has one finite value per time). The checks:
/// short-period pitch angle OR pitch rate, and normal acceleration, as the largest difference
/// over the whole record; the phugoid checks only when the free response after the last
/// elevator activity is long enough for the estimator (otherwise they are skipped with a
/// note).
pub fn validate_against_record(
    model: &LinearModel,
    record: &FlightRecord,
    tol: &ToleranceSet,
) -> Result<Validation, ValidationError> {
    tol.validate()?;
    check_model(model)?;
    let n = record.t_s.len();
    if n < 2 {
        return Err(ValidationError::BadData {
            what: "flight record".into(),
            reason: format!("{n} samples: at least 2 needed"),
        });
    }
    let t = record_column("t_s", &record.t_s, n)?;
    let dt = t[1] - t[0];
    if dt.is_nan() || dt <= 0.0 {
        return Err(ValidationError::BadData {
            what: "flight record column `t_s`".into(),
            reason: "time does not increase at row 1".into(),
        });
    }
    if let Some(k) = (1..n).find(|&k| ((t[k] - t[k - 1]) - dt).abs() > 1e-6 * dt + 1e-9) {
        return Err(ValidationError::BadData {
            what: "flight record column `t_s`".into(),
            reason: format!(
                "the sample interval changes at row {k} ({:.6} s instead of {dt:.6} s); resample the record first",
                t[k] - t[k - 1]
            ),
        });
    }
    let de = record_column("de_rad", &record.de_rad, n)?;
    let theta = record_column("theta_rad", &record.theta_rad, n)?;
    let q = record_column("q_rad_s", &record.q_rad_s, n)?;
    let nz = record_column("nz_g", &record.nz_g, n)?;
    let airspeed = optional_column(&record.airspeed_mps, n);
    let alpha = optional_column(&record.alpha_rad, n);

    let du: Vec<f64> = de.iter().map(|d| d - de[0]).collect();
    let sim = model.simulate(dt, [0.0; 4], &du);
    let dev = |c: &[f64]| -> Vec<f64> { c.iter().map(|v| v - c[0]).collect() };
    let zeros = vec![0.0; n];
    let reference = Response {
        t_s: t.to_vec(),
        de_rad: du.clone(),
        airspeed_mps: airspeed.map_or_else(|| zeros.clone(), dev),
        alpha_rad: alpha.map_or_else(|| zeros.clone(), dev),
        q_rad_s: dev(q),
        theta_rad: dev(theta),
        nz_g: dev(nz),
    };
    let response = Response {
        t_s: t.to_vec(),
        de_rad: du.clone(),
        airspeed_mps: sim.channel(Output::Airspeed),
        alpha_rad: sim.channel(Output::Alpha),
        q_rad_s: sim.channel(Output::Q),
        theta_rad: sim.channel(Output::Theta),
        nz_g: sim.channel(Output::Nz),
    };
    let mut notes = vec![format!(
        "reference point: the record's first sample (t = {:.3} s, theta = {:.3} deg, q = {:.3} deg/s, nz = {:.4} g, elevator = {:.3} deg{}); the model starts there at zero deviation",
        t[0],
        theta[0].to_degrees(),
        q[0].to_degrees(),
        nz[0],
        de[0].to_degrees(),
        airspeed.map_or(String::new(), |v| format!(", V = {:.2} m/s", v[0])),
    )];
    if (q[0] - model.y_ref[Output::Q.index()]).abs() > 0.1f64.to_radians() {
        notes.push(format!(
            "the record does not start in steady flight: pitch rate {:.3} deg/s at the first sample",
            q[0].to_degrees()
        ));
    }
    if let Some(v) = airspeed {
        let dv = v[0] - model.airspeed_ref_mps;
        if dv.abs() > 0.05 * model.airspeed_ref_mps {
            notes.push(format!(
                "the record starts at {:.2} m/s, {dv:+.2} m/s from the model's reference airspeed {:.2} m/s",
                v[0], model.airspeed_ref_mps
            ));
        }
    }
    if airspeed.is_none() {
        notes.push(
            "the record has no usable airspeed column: no airspeed statistics, no phugoid checks"
                .into(),
        );
    }
    if alpha.is_none() {
        notes.push(
            "the record has no usable angle-of-attack column: no angle-of-attack statistics".into(),
        );
    }

    // Channels.
    let deg = 1f64.to_degrees();
    let scaled = |v: &[f64], s: f64| -> Vec<f64> { v.iter().map(|x| x * s).collect() };
    let sp = &tol.short_period;
    let mut channels = vec![
        stats(
            "pitch angle",
            "deg",
            &scaled(&reference.theta_rad, deg),
            &scaled(&response.theta_rad, deg),
            sp.pitch_angle_deg,
        ),
        stats(
            "pitch rate",
            "deg/s",
            &scaled(&reference.q_rad_s, deg),
            &scaled(&response.q_rad_s, deg),
            sp.pitch_rate_deg_s,
        ),
        stats(
            "normal acceleration",
            "g",
            &reference.nz_g,
            &response.nz_g,
            sp.normal_acceleration_g,
        ),
    ];
    if alpha.is_some() {
        channels.push(stats(
            "angle of attack",
            "deg",
            &scaled(&reference.alpha_rad, deg),
            &scaled(&response.alpha_rad, deg),
            tol.record.angle_of_attack_deg,
        ));
    }
    // A model without airspeed dynamics (a short-period model) simulates a flat zero: not a
    // comparison, so the channel is left out and a note says why.
    let model_has_airspeed = response.airspeed_mps.iter().any(|v| *v != 0.0);
    if airspeed.is_some() && !model_has_airspeed {
        notes.push(
            "airspeed not compared: the model has no airspeed dynamics (a short-period model), its airspeed stays at the reference".into(),
        );
    }
    if airspeed.is_some() && model_has_airspeed {
        channels.push(stats(
            "airspeed",
            "m/s",
            &reference.airspeed_mps,
            &response.airspeed_mps,
            tol.record.airspeed_kt * KT_MPS,
        ));
    }

    // Phugoid checks, when there is a long enough free response.
    let mut checks = Vec::new();
    let mut phugoid_pass = true;
    let mut phugoid = None;
    if airspeed.is_some() {
        let peak = du.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let last_input = du
            .iter()
            .rposition(|v| v.abs() > 0.01 * peak && peak > 0.0)
            .map_or(0, |k| k + 1);
        let delay = modes(&model.a)
            .ok()
            .map(|m| m.short_period.eigenvalues[0].0)
            .filter(|s| *s < 0.0)
            .map_or(10.0, |s| (4.0 / -s).clamp(2.0, 20.0));
        let start_t = t[last_input.min(n - 1)] + delay;
        let k0 = t.partition_point(|&x| x < start_t - 1e-9).min(n);
        let fits = fit_decimated(&t[k0..], &reference.airspeed_mps[k0..])
            .map_err(|e| renamed(e, "the recorded airspeed"))
            .and_then(|rf| {
                model_phugoid_fit(
                    fit_decimated(&t[k0..], &response.airspeed_mps[k0..]),
                    "the model airspeed",
                    &mut notes,
                )
                .map(|mf| (rf, mf))
            });
        match fits {
            Ok((rf, mf)) => {
                if rf.cycles < 3.0 {
                    notes.push(format!(
                        "the free response after the input holds {:.1} phugoid cycles; Part 60 asks for three (or enough to determine the amplitude time)",
                        rf.cycles
                    ));
                }
                let mut c = phugoid_checks(&rf, mf.as_ref(), tol, &mut notes);
                phugoid_pass = c[0].passed & decide(&mut c, 1, 2);
                checks.extend(c);
                phugoid = Some(PhugoidCrossCheck {
                    fit_start_s: t[k0],
                    reference_fit: rf,
                    model_fit: mf,
                    reference_eigen: None,
                    model_eigen: modes(&model.a).ok().map(|m| summary(&m.phugoid)),
                });
            }
            Err(e) => notes.push(format!(
                "phugoid checks skipped: the free response from t = {start_t:.1} s (last elevator activity + {delay:.1} s) cannot be measured: {e}"
            )),
        }
    }

    notes.push(format!(
        "short-period checks: the largest difference over the whole record ({:.2}..{:.2} s)",
        t[0],
        t[n - 1]
    ));
    let (sp_checks, sp_pass) = short_period_checks(&reference, &response, tol, 0..n);
    checks.extend(sp_checks);

    let mut traces = Vec::new();
    traces.push(overlay("record elevator", "deg", t, &du, &du, deg, 0.0));
    for c in sp_channels(&reference, &response, tol) {
        traces.push(overlay(
            &format!("record {}", c.quantity),
            c.unit,
            t,
            c.reference,
            c.model,
            c.scale,
            c.tolerance,
        ));
    }
    if alpha.is_some() {
        traces.push(overlay(
            "record angle of attack",
            "deg",
            t,
            &reference.alpha_rad,
            &response.alpha_rad,
            deg,
            tol.record.angle_of_attack_deg,
        ));
    }
    if airspeed.is_some() {
        traces.push(overlay(
            "record airspeed",
            "m/s",
            t,
            &reference.airspeed_mps,
            &response.airspeed_mps,
            1.0,
            tol.record.airspeed_kt * KT_MPS,
        ));
    }
    Ok(Validation {
        tolerances: tol.name.clone(),
        passed: phugoid_pass && sp_pass,
        checks,
        traces,
        channels,
        notes,
        phugoid,
    })
}

/// Most samples handed to the damped-sinusoid fit. A phugoid (period ~40 s) sampled at 100 Hz
/// is heavily oversampled; every k-th sample is kept so that at most this many remain, the
/// same for reference and model, which keeps the estimator's work independent of the rate.
pub const MAX_FIT_SAMPLES: usize = 400;

/// Every how many samples of `len` the fit keeps, so that at most [`MAX_FIT_SAMPLES`] remain
/// (the streamed phugoid, `sampled_phugoid`, keeps the same ones).
fn decimation_step(len: usize) -> usize {
    len.div_ceil(MAX_FIT_SAMPLES).max(1)
}

fn fit_decimated(t: &[f64], y: &[f64]) -> Result<crate::fit::SinusoidFit, ValidationError> {
    let step = decimation_step(y.len());
    if step == 1 {
        return fit_damped_sinusoid(t, y);
    }
    let td: Vec<f64> = t.iter().step_by(step).copied().collect();
    let yd: Vec<f64> = y.iter().step_by(step).copied().collect();
    fit_damped_sinusoid(&td, &yd)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bits of a sampled phugoid (so that -0 and +0, or two NaNs, are told apart).
    fn bits(p: &Option<SampledPhugoid>) -> Option<(usize, u64, Vec<u64>, Vec<u64>)> {
        p.as_ref().map(|p| {
            (
                p.n,
                p.dt_s.to_bits(),
                p.t_s.iter().map(|v| v.to_bits()).collect(),
                p.y.iter().map(|v| v.to_bits()).collect(),
            )
        })
    }

    #[test]
    fn precomputed_inputs_match_only_bit_for_bit() {
        let l = aero_model::linearise(&aero_model::research_trim().unwrap()).unwrap();
        assert!(same_model(&l, &l.clone()));
        let mut m = l.clone();
        m.a[3][3] = if l.a[3][3] == 0.0 && l.a[3][3].is_sign_positive() {
            -0.0
        } else {
            0.0
        };
        assert!(!same_model(&l, &m));
        let mut m = l.clone();
        m.y_ref[0] = f64::from_bits(l.y_ref[0].to_bits() ^ 1);
        assert!(!same_model(&l, &m));
        let p = TestPlan::default();
        assert!(same_plan(&p, &p.clone()));
        for q in [
            TestPlan { dt_s: 0.02, ..p },
            TestPlan {
                short_period_window_s: p.short_period_window_s + 1.0,
                ..p
            },
            TestPlan {
                phugoid_input: ElevatorInput::Doublet {
                    amplitude_rad: 0.01,
                    start_s: 1.0,
                    step_s: 2.0,
                },
                ..p
            },
        ] {
            assert!(!same_plan(&p, &q));
        }
    }

    #[test]
    fn phugoid_lanes_are_bit_for_bit_each_model_alone() {
        let l = aero_model::linearise(&aero_model::research_trim().unwrap()).unwrap();
        let mut models = vec![l.clone()];
        let mut m = l.clone();
        m.a[2][1] *= 2.0;
        models.push(m);
        let mut m = l.clone();
        m.a[0][0] = -1.0;
        models.push(m);
        // overflows within the test: no samples
        let mut m = l.clone();
        m.a[2][2] = 8.0;
        models.push(m);
        // beyond the bound that makes the response certainly finite: no samples
        let mut m = l.clone();
        m.c[0][0] = 1e305;
        models.push(m);
        let mut m = l.clone();
        m.c[0][0] = f64::INFINITY;
        models.push(m);
        for plan in [
            TestPlan::default(),
            TestPlan {
                dt_s: 0.5,
                ..TestPlan::default()
            },
        ] {
            let fit_start = plan.phugoid_fit_start_s();
            let alone: Vec<_> = models
                .iter()
                .map(|m| sampled_phugoid(m, &plan, fit_start))
                .collect();
            assert!(alone[0].is_some() && alone[1].is_some() && alone[2].is_some());
            assert!(alone[3].is_none() && alone[4].is_none() && alone[5].is_none());
            // every window of four models, so that each model sits in every lane
            for start in 0..models.len() {
                let idx: [usize; 4] = std::array::from_fn(|l| (start + l) % models.len());
                let lanes = sampled_phugoid_lanes(idx.map(|i| &models[i]), &plan, fit_start);
                for (lane, &i) in lanes.iter().zip(&idx) {
                    assert_eq!(bits(lane), bits(&alone[i]), "model {i}, dt {}", plan.dt_s);
                }
            }
            // the phugoid samples are `LinearModel::simulate`'s airspeed at their times (the
            // one-model form against aero-model's own simulation, not against itself)
            let du = plan
                .phugoid_input
                .samples(plan.dt_s, plan.phugoid_samples());
            for (m, a) in models.iter().zip(&alone) {
                let Some(a) = a else { continue };
                let v = m
                    .simulate(plan.dt_s, [0.0; 4], &du)
                    .channel(Output::Airspeed);
                for (t, y) in a.t_s.iter().zip(&a.y) {
                    let k = (t / plan.dt_s).round() as usize;
                    assert_eq!(t.to_bits(), (k as f64 * plan.dt_s).to_bits());
                    assert_eq!(y.to_bits(), v[k].to_bits(), "sample {k}");
                }
            }
            // a model's response as `LinearModel::simulate` gives it, in the test's channels
            let simulated = |m: &LinearModel, du: &[f64]| -> Response {
                let r = m.simulate(plan.dt_s, [0.0; 4], du);
                Response {
                    t_s: (0..du.len()).map(|k| k as f64 * plan.dt_s).collect(),
                    de_rad: du.to_vec(),
                    airspeed_mps: r.channel(Output::Airspeed),
                    alpha_rad: r.channel(Output::Alpha),
                    q_rad_s: r.channel(Output::Q),
                    theta_rad: r.channel(Output::Theta),
                    nz_g: r.channel(Output::Nz),
                }
            };
            // the short period side by side, against `LinearModel::simulate` of each model
            let sp = plan
                .short_period_input
                .samples(plan.dt_s, plan.short_period_samples());
            let response_bits = |r: &Response| -> Vec<u64> {
                std::iter::once(&r.t_s)
                    .chain(channels(r).map(|(_, c)| c))
                    .flat_map(|c| c.iter().map(|v| v.to_bits()).chain([u64::MAX]))
                    .collect()
            };
            for start in 0..models.len() {
                let idx: [usize; 4] = std::array::from_fn(|l| (start + l) % models.len());
                let lanes = linear_response_lanes(idx.map(|i| &models[i]), plan.dt_s, &sp);
                for (lane, &i) in lanes.iter().zip(&idx) {
                    assert_eq!(
                        response_bits(lane),
                        response_bits(&simulated(&models[i], &sp))
                    );
                }
            }
            // the public batch: chunks of four and a short one
            let refs: Vec<&LinearModel> = models.iter().collect();
            for ((s, a), m) in sample_models(&refs, &plan).iter().zip(&alone).zip(&models) {
                assert_eq!(bits(&s.phugoid), bits(a));
                // the short period with the phugoid only
                assert_eq!(s.short_period.is_some(), a.is_some());
                if let Some(r) = &s.short_period {
                    assert_eq!(response_bits(r), response_bits(&simulated(m, &sp)));
                }
            }
        }
    }
}
