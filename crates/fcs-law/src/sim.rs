//! Closed-loop simulation: the virtual flight test.
//!
//! Each sample `k`: the sensors read the state (with the deflection `de_k` the actuator holds
//! over the step), noise is added, the law computes its command from the *measured*
//! deviations (so sensor noise reaches the elevator, as in flight), the loaded excitation is
//! added to that command, the actuator advances to `de_{k+1}`, and the airframe is integrated
//! over `[t_k, t_k+1)` by RK4 with `de_k` held.

use crate::actuator::Actuator;
use crate::error::FcsError;
use crate::law::{ControlLaw, Feedback, LawState};
use aero_model::sensors::N_CHANNELS;
use aero_model::{
    check_state, sample_from, FlightRecord, NoiseModel, NoiseSource, SampleBlock, State,
    StateLanes, Trim, SAMPLE_BLOCK,
};

/// What a closed-loop run keeps of its noise-free flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Truth {
    /// The whole noise-free record, [`ClosedLoopRun::truth`].
    #[default]
    Record,
    /// Only the noise-free angle of attack, [`ClosedLoopRun::truth_alpha_rad`]; `truth` stays
    /// empty. For a caller that reads no other noise-free channel (a campaign checks the angle
    /// of attack against the stall and reports its excursion): the ten other channels of
    /// every sample are neither stored nor copied (issue 19).
    AlphaOnly,
}

/// The result of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopRun {
    /// What the sensors recorded (noise added; equals `truth` without noise).
    pub measured: FlightRecord,
    /// The noise-free time history of the same flight (empty under [`Truth::AlphaOnly`]).
    pub truth: FlightRecord,
    /// The noise-free angle of attack, rad, one value per sample, when the run kept only it
    /// ([`Truth::AlphaOnly`]); empty when `truth` holds the whole record. Read either through
    /// [`ClosedLoopRun::truth_alpha`].
    pub truth_alpha_rad: Vec<f64>,
    /// Samples on which the actuator's rate limit was active.
    pub rate_limited_steps: usize,
    /// Samples on which the actuator's position limit was active.
    pub position_limited_steps: usize,
}

impl ClosedLoopRun {
    /// The noise-free angle of attack, rad, one value per sample, whichever [`Truth`] the run
    /// kept.
    pub fn truth_alpha(&self) -> &[f64] {
        if self.truth_alpha_rad.is_empty() {
            &self.truth.alpha_rad
        } else {
            &self.truth_alpha_rad
        }
    }
}

/// Simulates the trimmed airframe under `law` with `loaded_rad[k]` (deviation, rad) added to
/// the elevator command at sample `k`; `noise` is applied to the sensors.
///
/// ```
/// use aero_model::{research_trim, NoiseModel};
/// use fcs_law::{simulate_closed_loop, ControlLaw, FbwGains};
///
/// let t = research_trim()?;
/// // nothing loaded: the law holds the trim
/// let run = simulate_closed_loop(&t, &ControlLaw::Fbw(FbwGains::default()), &[0.0; 200], 0.01, &NoiseModel::none())?;
/// assert_eq!(run.truth.len(), 200);
/// assert!(run.truth.alpha_rad.iter().all(|a| (a - t.state.alpha_rad).abs() < 1e-6));
/// assert_eq!(run.rate_limited_steps + run.position_limited_steps, 0);
/// # Ok::<(), fcs_law::FcsError>(())
/// ```
pub fn simulate_closed_loop(
    trim: &Trim,
    law: &ControlLaw,
    loaded_rad: &[f64],
    dt_s: f64,
    noise: &NoiseModel,
) -> Result<ClosedLoopRun, FcsError> {
    check_inputs(law, dt_s)?;
    let [run] = simulate_lanes::<1>(trim, law, [loaded_rad], dt_s, [noise], Truth::Record);
    run
}

/// [`simulate_closed_loop`] of several flights of the same trimmed airframe and law at once:
/// flight `i` loads `loaded_rad[i]` with sensor noise `noise[i]` (the records may differ in
/// length). Each flight's result is bit for bit that of [`simulate_closed_loop`] with its
/// inputs; a flight that diverges is an `Err` of its own and does not stop the others.
///
/// The flights run four at a time in the lanes of one integration
/// ([`aero_model::Airframe::rk4_step_from_lanes`]): an RK4 step is a chain of four dependent
/// evaluations, and the integration of four lanes takes about 1.7 times the time of one
/// (issue 19); with each flight's sensors, law and records, a batch of four flights took 2 to
/// 3.2 times one flight where four flights alone take 4. Flights of similar length in one call
/// waste the fewest lanes.
///
/// ```
/// use aero_model::{research_trim, NoiseModel};
/// use fcs_law::{simulate_closed_loop, simulate_closed_loop_batch, ControlLaw, FbwGains};
///
/// let t = research_trim()?;
/// let law = ControlLaw::Fbw(FbwGains::default());
/// let doublet: Vec<f64> = (0..300).map(|k| if k < 100 { 0.02 } else if k < 200 { -0.02 } else { 0.0 }).collect();
/// let step = vec![0.01; 250];
/// let noise = NoiseModel::none();
/// let runs = simulate_closed_loop_batch(&t, &law, &[&doublet, &step], 0.01, &[noise, noise])?;
/// assert_eq!(runs.len(), 2);
/// assert_eq!(runs[1].as_ref().unwrap(), &simulate_closed_loop(&t, &law, &step, 0.01, &noise)?);
/// # Ok::<(), fcs_law::FcsError>(())
/// ```
///
/// # Errors
/// [`FcsError::InvalidStep`] and the law's [`ControlLaw::validate`] errors for the whole call;
/// [`FcsError::BatchShape`] when `loaded_rad` and `noise` differ in length.
pub fn simulate_closed_loop_batch(
    trim: &Trim,
    law: &ControlLaw,
    loaded_rad: &[&[f64]],
    dt_s: f64,
    noise: &[NoiseModel],
) -> Result<Vec<Result<ClosedLoopRun, FcsError>>, FcsError> {
    simulate_closed_loop_batch_keeping(trim, law, loaded_rad, dt_s, noise, Truth::Record)
}

/// [`simulate_closed_loop_batch`] keeping `truth` of each noise-free flight: with
/// [`Truth::AlphaOnly`] each run's `truth` is empty and `truth_alpha_rad` holds the angle of
/// attack of [`Truth::Record`]'s record, bit for bit; `measured` and the actuator counts are
/// the same either way.
///
/// ```
/// use aero_model::{research_trim, Channel, NoiseModel};
/// use fcs_law::{simulate_closed_loop_batch_keeping, ControlLaw, FbwGains, Truth};
///
/// let t = research_trim()?;
/// let law = ControlLaw::Fbw(FbwGains::default());
/// let doublet: Vec<f64> = (0..300).map(|k| if k < 100 { 0.02 } else if k < 200 { -0.02 } else { 0.0 }).collect();
/// let noise = [NoiseModel { seed: 3, ..NoiseModel::none() }.with(Channel::Alpha, 1e-3)];
/// let [full] = &simulate_closed_loop_batch_keeping(&t, &law, &[&doublet], 0.01, &noise, Truth::Record)?[..] else { unreachable!() };
/// let [lean] = &simulate_closed_loop_batch_keeping(&t, &law, &[&doublet], 0.01, &noise, Truth::AlphaOnly)?[..] else { unreachable!() };
/// let (full, lean) = (full.as_ref().unwrap(), lean.as_ref().unwrap());
/// assert_eq!(lean.truth_alpha(), &full.truth.alpha_rad[..]);
/// assert_eq!(lean.measured, full.measured);
/// assert_eq!(lean.truth.len(), 0);
/// # Ok::<(), fcs_law::FcsError>(())
/// ```
///
/// # Errors
/// As [`simulate_closed_loop_batch`].
pub fn simulate_closed_loop_batch_keeping(
    trim: &Trim,
    law: &ControlLaw,
    loaded_rad: &[&[f64]],
    dt_s: f64,
    noise: &[NoiseModel],
    truth: Truth,
) -> Result<Vec<Result<ClosedLoopRun, FcsError>>, FcsError> {
    check_inputs(law, dt_s)?;
    if loaded_rad.len() != noise.len() {
        return Err(FcsError::BatchShape {
            flights: loaded_rad.len(),
            noise_models: noise.len(),
        });
    }
    let mut out = Vec::with_capacity(loaded_rad.len());
    let mut start = 0;
    while start < loaded_rad.len() {
        let left = loaded_rad.len() - start;
        let (l, n) = (&loaded_rad[start..], &noise[start..]);
        match left {
            1 => out.extend(simulate_lanes::<1>(trim, law, [l[0]], dt_s, [&n[0]], truth)),
            2 => out.extend(simulate_lanes::<2>(
                trim,
                law,
                [l[0], l[1]],
                dt_s,
                [&n[0], &n[1]],
                truth,
            )),
            _ => {
                // three flights take a four-lane pass with an empty lane
                let empty: &[f64] = &[];
                let take = left.min(LANES);
                let lanes: [&[f64]; LANES] =
                    std::array::from_fn(|i| if i < take { l[i] } else { empty });
                let models: [&NoiseModel; LANES] = std::array::from_fn(|i| &n[i.min(take - 1)]);
                out.extend(
                    simulate_lanes::<LANES>(trim, law, lanes, dt_s, models, truth)
                        .into_iter()
                        .take(take),
                );
            }
        }
        start += left.min(LANES);
    }
    Ok(out)
}

/// The lanes of one batched integration (four doubles: one AVX2 vector).
const LANES: usize = 4;

fn check_inputs(law: &ControlLaw, dt_s: f64) -> Result<(), FcsError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(FcsError::InvalidStep(dt_s));
    }
    law.validate()
}

/// One flight of a batch: its actuator, sensors, law state and records.
struct Lane<'a> {
    loaded_rad: &'a [f64],
    actuator: Actuator,
    sensors: NoiseSource,
    law_state: LawState,
    measured: FlightRecord,
    truth: FlightRecord,
    /// Whether `truth` is kept whole ([`Truth::Record`]); else only `truth_alpha`.
    keep_truth: bool,
    truth_alpha: Vec<f64>,
    /// Samples not yet in the records (appended a block at a time).
    pending_truth: SampleBlock,
    pending_measured: SampleBlock,
    /// The sensor noise of the pending samples' block, drawn when the block starts.
    draws: Vec<[f64; N_CHANNELS]>,
    /// Still flying (not yet at the end of its record, not diverged).
    active: bool,
    error: Option<FcsError>,
}

impl Lane<'_> {
    /// Appends the pending samples to the records.
    fn flush(&mut self) {
        if self.keep_truth {
            self.truth.append_block(&self.pending_truth);
            self.pending_truth.clear();
        }
        self.measured.append_block(&self.pending_measured);
        self.pending_measured.clear();
    }
}

/// The closed loop of the module docs for `L` flights side by side; the airframe of every
/// lane is integrated in one [`aero_model::Airframe::rk4_step_from_lanes`] per step, all other
/// work (sensors, law, actuator, records) is each lane's own, in the order of the one-flight
/// loop, so each lane's bits are those of a flight by itself. A lane that has ended holds the
/// trim state (inside the fast functions' domains) until the last lane ends.
fn simulate_lanes<const L: usize>(
    trim: &Trim,
    law: &ControlLaw,
    loaded_rad: [&[f64]; L],
    dt_s: f64,
    noise: [&NoiseModel; L],
    truth: Truth,
) -> [Result<ClosedLoopRun, FcsError>; L] {
    let keep_truth = truth == Truth::Record;
    let airframe = &trim.airframe;
    let de_trim = trim.elevator_rad;
    let alpha_trim = trim.state.alpha_rad;
    let nz_trim = trim.nz_g();
    let rate_hz = 1.0 / dt_s;
    let mut lanes: [Lane; L] = std::array::from_fn(|l| {
        let n = loaded_rad[l].len();
        Lane {
            loaded_rad: loaded_rad[l],
            actuator: Actuator::new(airframe.aircraft.actuator, de_trim, dt_s),
            sensors: NoiseSource::new(*noise[l]),
            law_state: LawState::default(),
            measured: FlightRecord::with_capacity(n),
            truth: if keep_truth {
                FlightRecord::with_capacity(n)
            } else {
                FlightRecord::default()
            },
            keep_truth,
            truth_alpha: if keep_truth {
                Vec::new()
            } else {
                Vec::with_capacity(n)
            },
            pending_truth: SampleBlock::default(),
            pending_measured: SampleBlock::default(),
            draws: vec![[0.0; N_CHANNELS]; SAMPLE_BLOCK],
            active: n > 0,
            error: None,
        }
    });
    let steps = loaded_rad.iter().map(|l| l.len()).max().unwrap_or(0);
    let trim_x = trim.state.to_array();
    let mut x: StateLanes<L> = trim_x.map(|v| [v; L]);
    for k in 0..steps {
        let t = k as f64 / rate_hz;
        let mut de = [de_trim; L];
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.active {
                if k == lane.loaded_rad.len() {
                    lane.active = false;
                } else if let Err(e) = check_state(t, &lane_state(&x, l)) {
                    lane.error = Some(e.into());
                    lane.active = false;
                }
            }
            if lane.active {
                de[l] = lane.actuator.position_rad();
            } else {
                for (xi, ti) in x.iter_mut().zip(trim_x) {
                    xi[l] = ti;
                }
            }
        }
        let e = airframe.evaluate_lanes(&x, &de);
        for (l, lane) in lanes.iter_mut().enumerate() {
            if !lane.active {
                continue;
            }
            let loaded = lane.loaded_rad[k];
            let s_true = sample_from(t, &lane_state(&x, l), de[l], loaded, &e.lane(l));
            let j = lane.pending_measured.len();
            if j == 0 {
                let rows = SAMPLE_BLOCK.min(lane.loaded_rad.len() - k);
                lane.sensors.fill(&mut lane.draws[..rows]);
            }
            let s_meas = NoiseSource::add_draw(&s_true, &lane.draws[j]);
            if lane.keep_truth {
                lane.pending_truth.push(&s_true);
            } else {
                lane.truth_alpha.push(s_true.alpha_rad);
            }
            lane.pending_measured.push(&s_meas);
            if lane.pending_measured.is_full() {
                lane.flush();
            }
            let fb = Feedback {
                dalpha_rad: s_meas.alpha_rad - alpha_trim,
                q_rad_s: s_meas.q_rad_s,
                dnz_g: s_meas.nz_g - nz_trim,
            };
            let cmd = de_trim + law.command(&mut lane.law_state, &fb, 0.0, dt_s) + loaded;
            lane.actuator.step(cmd);
        }
        x = airframe.rk4_step_from_lanes(&x, &de, dt_s, &e.xdot);
    }
    lanes.map(|mut lane| match lane.error {
        Some(e) => Err(e),
        None => Ok(ClosedLoopRun {
            measured: {
                lane.flush();
                lane.measured
            },
            truth: lane.truth,
            truth_alpha_rad: lane.truth_alpha,
            rate_limited_steps: lane.actuator.rate_limited_steps,
            position_limited_steps: lane.actuator.position_limited_steps,
        }),
    })
}

/// The state of lane `l`.
#[inline(always)]
fn lane_state<const L: usize>(x: &StateLanes<L>, l: usize) -> State {
    State::from_array(x.map(|v| v[l]))
}
