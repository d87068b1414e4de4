//! The excitation design procedure of the paper's Fig. 6 (Section 4).
//!
//! 1. **Signal type** (Section 4.1): each candidate (pulse, doublet, 3211, sine, sweep) is
//!    loaded onto the elevator module of the closed-loop airplane
//!    ([`fcs_law::simulate_closed_loop`], no noise) at the same loaded energy, and the loaded
//!    signal is compared with the final deflection ([`crate::compare_signals`]). Candidates are
//!    ranked per law by the score `shape_correlation * band_share_retention` (highest first).
//! 2. **High-frequency end** (eqs. 10-14): eq. 10 on every term of the X, Z, M equations
//!    ([`crate::fall_of`]); `omega_high` per equation = min over its terms, `upper` = min over
//!    the equations; the recommended `omega_high` lies in `[omega_sp, min(3 omega_sp, upper)]`.
//! 3. **Low-frequency end**: `omega_p`.
//! 4. **Amplitude**: the loaded sweep amplitude that gives the requested angle-of-attack
//!    excursion `max |alpha - alpha_trim|` under the campaign's law, by a safeguarded secant
//!    search on simulations; actuator rate/position limiting is reported.
//! 5. **Duration**: the record is at least `record_margin` phugoid periods (rounded up to
//!    `record_round_s`), the sweep lasts the whole record (the paper's `T = 50/50 s`) and at
//!    least one short-period period, from high to low frequency.
//!
//! Candidate sizing for step 1 (so that every candidate aims at the same modes): the
//! doublet's and the 3211's unit step is chosen so that their amplitude spectra peak at
//! `omega_sp` (the peak of `|sum_j c_j e^{-i x j}| / x` over `x = omega * step`, found
//! numerically from the step levels), the pulse lasts one doublet step, the sine is at
//! `omega_sp` for the sweep's duration, and the sweep is the designed one. All start at
//! `ranking_lead_s`, and every ranking record ends with the sweep (`lead + duration`, as the
//! recommended case's record ends with its sweep and the paper's `T = 50/50 s` runs do), or
//! 10 s after the multisteps if that is later: the abrupt end of a sweep cut at full
//! amplitude is then not part of the comparison, as it is not part of the flight record.

use crate::compare::{
    compare_signals, spectra_on_grid, CompareOptions, SpectraOnGrid, SpectralComparison,
};
use crate::complex::{cis, Complex64};
use crate::error::SpectralError;
use crate::response::{
    fall_from, term_responses, Equation, Fall, FallReference, FallScale, FrequencyResponses,
};
use crate::spectrum::log_grid;
use aero_model::{linearise, modes, LinearModel, ModeSummary, NoiseModel, Trim};
use excitation::{Excitation, Schedule};
use fcs_law::{simulate_closed_loop, ControlLaw, FbwGains, SimpleGains};
use std::collections::BTreeMap;

/// Options of [`design`].
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOptions {
    /// Eq. 10 fraction `k` in `|A1| = k |A2|` (the paper: 0.6-0.7).
    pub k: f64,
    /// How falls are measured (dB, as on the paper's Bode diagrams, by default).
    pub fall_scale: FallScale,
    /// Where falls are measured from (the curve's maximum by default).
    pub fall_reference: FallReference,
    /// Frequency range of the term responses, rad/s (the paper: 0.1-10).
    pub response_range_rad_s: [f64; 2],
    /// Points of the (log) response grid.
    pub response_points: usize,
    /// Where in `[omega_sp, min(3 omega_sp, upper)]` the recommended `omega_high` lies
    /// (0: omega_sp, 1: the top). The recommendation is rounded down to 0.01 rad/s.
    pub high_position: f64,
    /// Requested angle-of-attack excursion `max |dalpha|`, deg.
    pub alpha_excursion_deg: f64,
    /// Sample interval of the simulations, s.
    pub dt_s: f64,
    /// The band of the comparison, rad/s (`None`: `omega_p .. 3 omega_sp`).
    pub band_rad_s: Option<[f64; 2]>,
    /// Laws to rank the candidates under (`None`: the campaign's law, then the default FBW
    /// and simple laws of fcs-law if of a different kind).
    pub ranking_laws: Option<Vec<ControlLaw>>,
    /// Largest `max |dalpha|` any ranking run may reach (linear range), deg; above it the
    /// common energy is halved and the runs repeated.
    pub ranking_alpha_limit_deg: f64,
    /// Quiet lead-in before each ranking candidate, s.
    pub ranking_lead_s: f64,
    /// Record at least this many phugoid periods.
    pub record_margin: f64,
    /// Sensor noise standard deviations of alpha and q, rad and rad/s, for the predicted
    /// accuracy of the candidates ([`crate::accuracy`]).
    pub noise_std_rad: [f64; 2],
    /// Round the record length up to a multiple of this, s.
    pub record_round_s: f64,
    /// Round the recommended amplitude to this, deg.
    pub amplitude_round_deg: f64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            k: 0.65,
            fall_scale: FallScale::Decibel,
            fall_reference: FallReference::Peak,
            response_range_rad_s: [0.1, 10.0],
            response_points: 601,
            high_position: 1.0,
            alpha_excursion_deg: 2.0,
            dt_s: 0.01,
            band_rad_s: None,
            ranking_laws: None,
            ranking_alpha_limit_deg: 5.0,
            ranking_lead_s: 1.0,
            record_margin: 1.2,
            record_round_s: 10.0,
            amplitude_round_deg: 0.1,
            noise_std_rad: [0.1f64.to_radians(), 0.1f64.to_radians()],
        }
    }
}

/// A candidate input with its predicted accuracy before flight ([`crate::accuracy`]), scaled
/// to the design's alpha excursion ([`DesignOptions::alpha_excursion_deg`]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Candidate {
    /// `sweep`, `multisine`, `3211`, `doublet`.
    pub kind: &'static str,
    /// Its shape (band, step, duration).
    pub description: String,
    /// Predicted Cramér-Rao bound of each derivative, SI per rad.
    pub predicted_std_error: BTreeMap<String, f64>,
    /// The same relative to the derivative, %.
    pub predicted_relative_std_error_pct: BTreeMap<String, f64>,
    /// The alpha excursion the bounds are scaled to, deg.
    pub alpha_excursion_deg: f64,
    /// The loaded amplitude that gives it, deg.
    pub amplitude_deg: f64,
    /// Relative peak factor (multisines).
    pub peak_factor: Option<f64>,
}

/// The open-loop modes of the linear model.
///
/// Serialised (feature `serde`) per mode as `{ omega_rad_s, damping, period_s }`, the period
/// [`ModeSummary::period_or_cycle_s`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct DesignModes {
    /// Short period.
    #[cfg_attr(feature = "serde", serde(serialize_with = "serialize_mode"))]
    pub short_period: ModeSummary,
    /// Phugoid.
    #[cfg_attr(feature = "serde", serde(serialize_with = "serialize_mode"))]
    pub phugoid: ModeSummary,
}

#[cfg(feature = "serde")]
/// A design mode as the design's JSON spells it (`damping`, a period for every mode).
fn serialize_mode<S: serde::Serializer>(m: &ModeSummary, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct;
    let mut st = s.serialize_struct("ModeSummary", 3)?;
    st.serialize_field("omega_rad_s", &m.omega_rad_s)?;
    st.serialize_field("damping", &m.damping_ratio)?;
    st.serialize_field("period_s", &m.period_or_cycle_s())?;
    st.end()
}

/// `omega_high` per pitch-moment term, per equation and the upper limit (eqs. 10-13), rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[allow(non_snake_case)]
pub struct OmegaHighTable {
    /// From `M_V V/de`.
    pub M_V: Option<f64>,
    /// From `M_alpha alpha/de`.
    pub M_alpha: Option<f64>,
    /// From `M_q q/de`.
    pub M_q: Option<f64>,
    /// Pitch-moment equation (eq. 11).
    pub M: Option<f64>,
    /// X equation (eq. 12).
    pub X: Option<f64>,
    /// Z equation (eq. 12).
    pub Z: Option<f64>,
    /// `min(M, X, Z)` (eq. 13).
    pub upper: Option<f64>,
}

/// Eq. 10 for one term.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TermOmegaHigh {
    /// Term name (`Z_alpha`).
    pub term: String,
    /// Its equation.
    pub equation: Equation,
    /// The fall analysis.
    pub fall: Fall,
}

/// The recommended excitation (pasteable as a campaign `[[case]]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Recommended {
    /// Always `"sweep"`.
    pub kind: &'static str,
    /// Start (high) frequency, rad/s.
    pub start_rad_s: f64,
    /// End (low) frequency, rad/s.
    pub end_rad_s: f64,
    /// Loaded amplitude, deg.
    pub amplitude_deg: f64,
    /// Sweep duration, s.
    pub duration_s: f64,
    /// Record length, s.
    pub record_s: f64,
}

impl Recommended {
    /// The excitation in radians (linear schedule, starting at t = 0).
    pub fn excitation(&self) -> Excitation {
        Excitation::Sweep {
            amplitude: self.amplitude_deg.to_radians(),
            start_s: 0.0,
            start_rad_s: self.start_rad_s,
            end_rad_s: self.end_rad_s,
            duration_s: self.duration_s,
            schedule: Schedule::Linear,
        }
    }

    /// A campaign `[[case]]` table with this excitation.
    pub fn to_toml_case(&self, name: &str) -> String {
        let escaped: String = name
            .chars()
            .flat_map(|c| match c {
                '"' => vec!['\\', '"'],
                '\\' => vec!['\\', '\\'],
                c if c.is_control() => format!("\\u{:04X}", c as u32).chars().collect(),
                c => vec![c],
            })
            .collect();
        format!(
            "[[case]]\nname = \"{escaped}\"\nrecord_s = {:?}\nexcitation = {{ kind = \"sweep\", amplitude_deg = {:?}, start_rad_s = {:?}, end_rad_s = {:?}, duration_s = {:?} }}\n",
            self.record_s, self.amplitude_deg, self.start_rad_s, self.end_rad_s, self.duration_s
        )
    }
}

/// The band of eq. 14 applied to the closed loop (beyond the paper): the short period the
/// elevator module actually excites is the closed loop's, which a high-gain law moves away
/// from the bare airframe's.
///
/// `omega_high` lies in `[omega_sp_cl, min(3 omega_sp_cl, upper)]` at the same relative
/// position as the paper's (`DesignOptions::high_position`), `upper` being eq. 13 of the
/// airframe (the aerodynamic terms' fall does not depend on the law); `omega_low` is the
/// closed loop's slowest oscillatory mode (its phugoid), or the airframe's `omega_p` when the
/// closed loop has none below its short period.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ClosedLoopBand {
    /// Closed-loop short-period frequency, rad/s.
    pub short_period_rad_s: f64,
    /// Closed-loop short-period damping ratio.
    pub short_period_damping: f64,
    /// Closed-loop phugoid frequency (the slowest oscillatory mode), rad/s, if any.
    pub phugoid_rad_s: Option<f64>,
    /// `[omega_sp_cl, min(3 omega_sp_cl, upper)]`, rad/s.
    pub omega_high_range_rad_s: [f64; 2],
    /// The sweep's start (high) frequency, rad/s.
    pub start_rad_s: f64,
    /// The sweep's end (low) frequency, rad/s.
    pub end_rad_s: f64,
    /// Whether the closed-loop short period lies above the paper's sweep start: the paper's
    /// band then misses the mode the elevator excites.
    pub short_period_above_paper_band: bool,
}

/// The input the design recommends for identification: the candidate of lowest predicted
/// worst relative standard error at the design's alpha excursion.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct IdentificationChoice {
    /// The candidate's kind (`Candidate::kind`).
    pub kind: &'static str,
    /// Its shape.
    pub description: String,
    /// Its worst predicted relative standard error, %.
    pub worst_predicted_relative_std_error_pct: f64,
    /// The derivative it belongs to.
    pub worst_parameter: String,
    /// The same for the paper's designed sweep, for comparison.
    pub paper_sweep_worst_pct: Option<f64>,
}

/// Step 4: the amplitude search.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct AmplitudeSearch {
    /// The law it was done under.
    pub law: &'static str,
    /// Requested `max |dalpha|`, deg.
    pub target_alpha_deg: f64,
    /// `max |dalpha|` with the (rounded) recommended amplitude, deg.
    pub achieved_alpha_deg: f64,
    /// `max |de - de_trim|` of the final deflection, deg.
    pub final_deflection_deg: f64,
    /// Simulations used.
    pub simulations: usize,
    /// Samples with the actuator rate limit active in the final run.
    pub rate_limited_steps: usize,
    /// Samples with the actuator position limit active in the final run.
    pub position_limited_steps: usize,
}

/// One line of the signal-type ranking.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RankEntry {
    /// Candidate kind (`sweep`, `3211`, ...).
    pub kind: &'static str,
    /// Law name (`fbw`, `simple`, `open-loop`).
    pub law: &'static str,
    /// See [`SpectralComparison::shape_correlation`].
    pub shape_correlation: f64,
    /// See [`SpectralComparison::band_energy_kept`].
    pub band_energy_kept: f64,
    /// 1 = changed least by the law, among the candidates the paper considers (see
    /// [`RankEntry::eligible`]); the pulse and the sine follow.
    pub rank: usize,
    /// True for the multi-frequency candidates of the paper's Section 4.1 (sweep, 3211,
    /// doublet). The pulse ("unitary deflection") and the sine ("single frequency") are
    /// evaluated for completeness but the paper rules them out before the comparison: a single
    /// frequency cannot be reshaped by a linear law, so its shape correlation says nothing.
    pub eligible: bool,
    /// Rank by score alone, all candidates.
    pub score_rank: usize,
    /// The ranking score.
    pub score: f64,
    /// Loaded amplitude, deg.
    pub amplitude_deg: f64,
    /// `max |dalpha|` of the run, deg.
    pub alpha_excursion_deg: f64,
    /// Samples with the actuator rate or position limit active.
    pub limited_steps: usize,
    /// All the comparison metrics.
    pub comparison: SpectralComparison,
}

/// Time histories and spectra of one ranking run (for plots).
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateRun {
    /// Candidate kind.
    pub kind: &'static str,
    /// Law name.
    pub law: &'static str,
    /// The loaded excitation (rad).
    pub excitation: Excitation,
    /// Sample interval, s.
    pub dt_s: f64,
    /// Loaded signal (deviation), rad.
    pub loaded_rad: Vec<f64>,
    /// Final deflection (deviation from trim), rad.
    pub final_rad: Vec<f64>,
    /// Spectra on the comparison grid.
    pub spectra: SpectraOnGrid,
}

/// The curves behind the numbers (not serialised).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignCurves {
    /// Term responses on the response grid.
    pub responses: FrequencyResponses,
    /// The ranking runs, per law and candidate.
    pub runs: Vec<CandidateRun>,
}

/// The reading of eq. 10 the design used.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Eq10Reading {
    /// `k` in `|A1| = k |A2|`.
    pub k: f64,
    /// dB or linear falls.
    pub scale: FallScale,
    /// Falls measured from the peak or from the low end.
    pub reference: FallReference,
    /// The response range, rad/s.
    pub range_rad_s: [f64; 2],
}

/// The result of [`design`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Design {
    /// The campaign's law (amplitude search).
    pub law: &'static str,
    /// How eq. 10 was applied.
    pub eq10: Eq10Reading,
    /// Open-loop modes of the linear model.
    pub modes: DesignModes,
    /// Eqs. 10-13.
    pub omega_high_rad_s: OmegaHighTable,
    /// Eq. 10 for every term of X, Z and M.
    pub omega_high_terms: Vec<TermOmegaHigh>,
    /// Eq. 14: `[omega_sp, min(3 omega_sp, upper)]`, rad/s.
    pub omega_high_range_rad_s: [f64; 2],
    /// The comparison band, rad/s.
    pub band_rad_s: [f64; 2],
    /// The recommended sweep (the paper's rule, from the bare airframe).
    pub recommended: Recommended,
    /// Eq. 14 applied to the closed loop under the campaign's law.
    pub closed_loop_band: Option<ClosedLoopBand>,
    /// The candidate of lowest predicted error (`None` without candidates).
    pub identification_choice: Option<IdentificationChoice>,
    /// How the amplitude was found.
    pub amplitude_search: AmplitudeSearch,
    /// Candidates ranked per law (law by law, best first).
    pub signal_ranking: Vec<RankEntry>,
    /// Candidate inputs with their predicted accuracy, best (lowest worst relative bound)
    /// first.
    pub candidates: Vec<Candidate>,
    /// Warnings and remarks (limits hit, empty ranges, ...).
    pub notes: Vec<String>,
    /// Curves for plots.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub curves: DesignCurves,
}

impl Design {
    /// The ranking under one law, best first.
    pub fn ranking_for(&self, law: &str) -> Vec<&RankEntry> {
        self.signal_ranking
            .iter()
            .filter(|r| r.law == law)
            .collect()
    }
}

fn bad(key: &'static str, value: f64, reason: &'static str) -> SpectralError {
    SpectralError::InvalidParameter { key, value, reason }
}

fn check_options(o: &DesignOptions) -> Result<(), SpectralError> {
    if !(o.k > 0.0 && o.k < 1.0) {
        return Err(bad("k", o.k, "must lie in (0, 1)"));
    }
    let [lo, hi] = o.response_range_rad_s;
    if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && hi > lo) {
        return Err(bad("response_range_rad_s", lo, "needs 0 < lo < hi"));
    }
    if o.response_points < 10 {
        return Err(bad(
            "response_points",
            o.response_points as f64,
            "needs at least 10 points",
        ));
    }
    if !(0.0..=1.0).contains(&o.high_position) {
        return Err(bad("high_position", o.high_position, "must lie in [0, 1]"));
    }
    if !(o.alpha_excursion_deg.is_finite()
        && o.alpha_excursion_deg > 0.0
        && o.alpha_excursion_deg < 10.0)
    {
        return Err(bad(
            "alpha_excursion_deg",
            o.alpha_excursion_deg,
            "must lie in (0, 10) deg",
        ));
    }
    if !(o.dt_s.is_finite() && o.dt_s > 0.0 && o.dt_s <= 0.1) {
        return Err(bad("dt_s", o.dt_s, "must lie in (0, 0.1] s"));
    }
    if let Some([a, b]) = o.band_rad_s {
        if !(a.is_finite() && a >= 0.0 && b.is_finite() && b > a) {
            return Err(bad("band_rad_s", a, "needs 0 <= lo < hi"));
        }
    }
    if !(o.ranking_alpha_limit_deg.is_finite() && o.ranking_alpha_limit_deg > 0.0) {
        return Err(bad(
            "ranking_alpha_limit_deg",
            o.ranking_alpha_limit_deg,
            "must be positive",
        ));
    }
    if !(o.ranking_lead_s.is_finite() && o.ranking_lead_s >= 0.0) {
        return Err(bad("ranking_lead_s", o.ranking_lead_s, "must be >= 0"));
    }
    if !(o.record_margin.is_finite() && o.record_margin >= 1.0) {
        return Err(bad(
            "record_margin",
            o.record_margin,
            "must be >= 1 (at least one phugoid period)",
        ));
    }
    if !(o.record_round_s.is_finite() && o.record_round_s > 0.0) {
        return Err(bad("record_round_s", o.record_round_s, "must be positive"));
    }
    if !(o.amplitude_round_deg.is_finite() && o.amplitude_round_deg > 0.0) {
        return Err(bad(
            "amplitude_round_deg",
            o.amplitude_round_deg,
            "must be positive",
        ));
    }
    Ok(())
}

/// `x = omega * step` at which the amplitude spectrum of a unit multistep with the given
/// levels peaks: the maximum of `|sum_j c_j e^{-i x t_j}| / x` (edges `t_j` in steps, jumps
/// `c_j`) over `x` in (0.01, 10), on a fine grid refined by golden-section search.
pub fn multistep_peak(levels: &[f64]) -> f64 {
    let mut edges: Vec<(f64, f64)> = Vec::with_capacity(levels.len() + 1);
    let mut prev = 0.0;
    for (j, &l) in levels.iter().enumerate() {
        if l != prev {
            edges.push((j as f64, l - prev));
        }
        prev = l;
    }
    edges.push((levels.len() as f64, -prev));
    let amp = |x: f64| {
        let s = edges
            .iter()
            .fold(Complex64::ZERO, |acc, &(t, c)| acc + cis(-x * t).scale(c));
        s.norm() / x
    };
    let n = 2000;
    let xs: Vec<f64> = (0..=n)
        .map(|i| 0.01 + (10.0 - 0.01) * i as f64 / n as f64)
        .collect();
    let i = (0..xs.len())
        .max_by(|&a, &b| amp(xs[a]).total_cmp(&amp(xs[b])))
        .unwrap_or(0);
    let (mut a, mut b) = (xs[i.saturating_sub(1)], xs[(i + 1).min(n)]);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if amp(c) > amp(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// Step levels of the doublet and the 3211 (as in the excitation crate).
const DOUBLET: [f64; 2] = [1.0, -1.0];
const LEVELS_3211: [f64; 7] = [1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0];

struct RunStats {
    max_dalpha_rad: f64,
    max_dde_rad: f64,
    rate_limited: usize,
    position_limited: usize,
    loaded: Vec<f64>,
    final_: Vec<f64>,
}

fn run(
    trim: &Trim,
    law: &ControlLaw,
    ex: &Excitation,
    n: usize,
    dt_s: f64,
) -> Result<RunStats, SpectralError> {
    let loaded = ex.try_sample(1.0 / dt_s, n)?;
    let r = simulate_closed_loop(trim, law, &loaded, dt_s, &NoiseModel::none())?;
    let a0 = trim.state.alpha_rad;
    let d0 = trim.elevator_rad;
    let final_: Vec<f64> = r.truth.de_rad.iter().map(|d| d - d0).collect();
    Ok(RunStats {
        max_dalpha_rad: r
            .truth
            .alpha_rad
            .iter()
            .fold(0.0, |m, a| f64::max(m, (a - a0).abs())),
        max_dde_rad: final_.iter().fold(0.0, |m, d| f64::max(m, d.abs())),
        rate_limited: r.rate_limited_steps,
        position_limited: r.position_limited_steps,
        loaded,
        final_,
    })
}

fn min_opt(it: impl IntoIterator<Item = Option<f64>>) -> Option<f64> {
    it.into_iter()
        .flatten()
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))))
}

/// Step 4: the loaded amplitude (rad) whose run reaches `target` rad of `max |dalpha|`.
/// What the amplitude search simulates: `n` samples at `dt_s` of `sweep` (any amplitude),
/// aiming at `target` rad of `max |dalpha|`, loaded amplitude at most `a_max` rad.
struct AmplitudeProblem<'a> {
    trim: &'a Trim,
    sweep: Excitation,
    n: usize,
    dt_s: f64,
    target: f64,
    a_max: f64,
}

fn amplitude_for(
    p: &AmplitudeProblem<'_>,
    law: &ControlLaw,
    notes: &mut Vec<String>,
) -> Result<(f64, usize), SpectralError> {
    let AmplitudeProblem {
        trim,
        sweep,
        n,
        dt_s,
        target,
        a_max,
    } = *p;
    let mut sims = 0usize;
    let mut eval = |a: f64| -> Option<f64> {
        sims += 1;
        run(trim, law, &sweep.with_amplitude(a), n, dt_s)
            .ok()
            .map(|s| s.max_dalpha_rad)
    };
    // bracket [lo, hi] with f(lo) < target <= f(hi) (None = diverged: too large)
    let mut lo = (0.0, 0.0);
    let mut a = target.min(a_max);
    let mut hi: Option<(f64, f64)> = None;
    for _ in 0..40 {
        match eval(a) {
            Some(e) if e < target => {
                lo = (a, e);
                if a >= a_max {
                    notes.push(format!(
                        "amplitude: even the largest loaded amplitude the actuator allows ({:.1} deg) gives only {:.2} deg of angle of attack under the {} law",
                        a_max.to_degrees(), e.to_degrees(), law.name()
                    ));
                    return Ok((a_max, sims));
                }
                // linear extrapolation, at least x1.2, at most x10
                let next = if e > 0.0 {
                    a * (target / e).clamp(1.2, 10.0)
                } else {
                    a * 10.0
                };
                a = next.min(a_max);
            }
            Some(e) => {
                hi = Some((a, e));
                break;
            }
            None => {
                hi = Some((a, f64::INFINITY));
                break;
            }
        }
    }
    let Some(mut hi) = hi else {
        return Err(SpectralError::Design {
            step: "amplitude",
            reason: "could not bracket the amplitude".into(),
        });
    };
    // safeguarded secant (regula falsi with bisection fallback)
    for _ in 0..40 {
        let mid = if hi.1.is_finite() && hi.1 > lo.1 {
            let s = lo.0 + (target - lo.1) * (hi.0 - lo.0) / (hi.1 - lo.1);
            let w = hi.0 - lo.0;
            s.clamp(lo.0 + 0.05 * w, hi.0 - 0.05 * w)
        } else {
            0.5 * (lo.0 + hi.0)
        };
        match eval(mid) {
            Some(e) => {
                if (e - target).abs() <= 1e-3 * target {
                    return Ok((mid, sims));
                }
                if e < target {
                    lo = (mid, e);
                } else {
                    hi = (mid, e);
                }
            }
            None => hi = (mid, f64::INFINITY),
        }
        if hi.0 - lo.0 < 1e-6 * hi.0 {
            break;
        }
    }
    Ok((if hi.1.is_finite() { hi.0 } else { lo.0 }, sims))
}

fn default_ranking_laws(law: &ControlLaw) -> Vec<ControlLaw> {
    let mut laws = vec![*law];
    for other in [
        ControlLaw::Fbw(FbwGains::default()),
        ControlLaw::Simple(SimpleGains::default()),
    ] {
        if other.name() != law.name() {
            laws.push(other);
        }
    }
    laws
}

/// Runs the design procedure of Fig. 6 for `trim` with the campaign's `law`.
///
/// The steps (see the [module documentation](self)), in the order they run: the open-loop
/// modes, the frequency range by eqs. 10-14, the duration, the amplitude by simulation under
/// the campaign's law and the signal-type ranking under each law.
///
/// ```
/// use fcs_law::{ControlLaw, FbwGains};
/// use spectral::{design, DesignOptions};
///
/// let t = aero_model::research_trim()?;
/// let d = design(&t, &ControlLaw::Fbw(FbwGains::default()), &DesignOptions::default())?;
/// // a high-to-low sweep covering the short period down to the phugoid
/// let r = d.recommended;
/// assert!(r.start_rad_s >= d.modes.short_period.omega_rad_s.floor());
/// assert!(r.end_rad_s < r.start_rad_s);
/// assert_eq!(d.ranking_for("fbw")[0].rank, 1);
/// # Ok::<(), spectral::SpectralError>(())
/// ```
pub fn design(
    trim: &Trim,
    law: &ControlLaw,
    options: &DesignOptions,
) -> Result<Design, SpectralError> {
    check_options(options)?;
    law.validate()?;
    let mut notes = Vec::new();
    let lin = linearise(trim)?;
    let modes = open_loop_modes(&lin, &mut notes)?;
    let range = frequency_range(&lin, &modes, options, &mut notes)?;
    let (duration_s, record_s) = duration(&modes, options, &mut notes);
    let sized = amplitude(trim, law, options, &range, duration_s, record_s, &mut notes)?;
    let (ranking, runs, band) = rank_signals(
        trim, law, options, &modes, &range, duration_s, &sized, &mut notes,
    )?;
    // The linear closed loop of steps 5-6 with the airplane's own actuator lag.
    let tau_s = trim.airframe.aircraft.actuator.time_constant_s;
    let cl_band = closed_loop_band(&lin, law, tau_s, &modes, &range, options, &mut notes);
    let candidates = predicted_accuracy(
        &lin,
        law,
        tau_s,
        options,
        &modes,
        &range,
        cl_band.as_ref(),
        duration_s,
        record_s,
        &mut notes,
    )?;
    let identification_choice = candidates.first().map(|best| {
        let (w, p) = worst_bound(best);
        IdentificationChoice {
            kind: best.kind,
            description: best.description.clone(),
            worst_predicted_relative_std_error_pct: w,
            worst_parameter: p,
            paper_sweep_worst_pct: candidates
                .iter()
                .find(|c| c.kind == "sweep")
                .map(|c| worst_bound(c).0),
        }
    });

    Ok(Design {
        law: law.name(),
        eq10: Eq10Reading {
            k: options.k,
            scale: options.fall_scale,
            reference: options.fall_reference,
            range_rad_s: options.response_range_rad_s,
        },
        modes,
        omega_high_rad_s: range.table,
        omega_high_terms: range.terms,
        omega_high_range_rad_s: range.range,
        band_rad_s: band,
        recommended: sized.recommended,
        closed_loop_band: cl_band,
        identification_choice,
        amplitude_search: sized.search,
        signal_ranking: ranking,
        candidates,
        notes,
        curves: DesignCurves {
            responses: range.responses,
            runs,
        },
    })
}

/// Step 6: the predicted accuracy of the designed sweep, a multisine over the same band and
/// duration, a 3211 and a doublet sized by the short period, each scaled to the requested
/// alpha excursion (the bounds are inverse in the amplitude), best first.
#[allow(clippy::too_many_arguments)]
fn predicted_accuracy(
    lin: &LinearModel,
    law: &ControlLaw,
    tau_s: f64,
    options: &DesignOptions,
    modes: &DesignModes,
    range: &FrequencyRange,
    cl_band: Option<&ClosedLoopBand>,
    duration_s: f64,
    record_s: f64,
    notes: &mut Vec<String>,
) -> Result<Vec<Candidate>, SpectralError> {
    let dt = options.dt_s;
    let lead = options.ranking_lead_s;
    let n = ((record_s + lead) / dt).round() as usize;
    let w_sp = modes.short_period.omega_rad_s;
    let round_step = |s: f64| ((s / dt).round() * dt).max(dt);
    let (hi, lo) = (range.start_rad_s, range.end_rad_s);
    let mut inputs: Vec<(&'static str, String, Vec<f64>, Option<f64>)> = Vec::new();
    let sweep = Excitation::Sweep {
        amplitude: 1.0,
        start_s: lead,
        start_rad_s: hi,
        end_rad_s: lo,
        duration_s,
        schedule: Schedule::Linear,
    };
    inputs.push((
        "sweep",
        format!("{hi:.2} -> {lo:.2} rad/s over {duration_s:.0} s (the design)"),
        sweep.sample(1.0 / dt, n),
        None,
    ));
    let multisine =
        |lo: f64, hi: f64, notes: &mut Vec<String>| match excitation::multisine::Multisine::design(
            lo,
            hi,
            duration_s,
            1.0,
            1,
            &excitation::multisine::Spectrum::Flat,
        ) {
            Ok(mut ms) => {
                let m = ms.remove(0);
                let lead_n = (lead / dt).round() as usize;
                let body = (duration_s / dt).round() as usize;
                let x: Vec<f64> = (0..n)
                    .map(|i| {
                        if i >= lead_n && i < lead_n + body {
                            m.value_at((i - lead_n) as f64 * dt)
                        } else {
                            0.0
                        }
                    })
                    .collect();
                Some((
                    format!(
                        "{} harmonics of 1/{duration_s:.0} s over {lo:.2}-{hi:.2} rad/s",
                        m.harmonics.len()
                    ),
                    x,
                    Some(m.relative_peak_factor()),
                ))
            }
            Err(e) => {
                notes.push(format!(
                    "predicted accuracy: no multisine over {lo:.2}-{hi:.2} rad/s ({e})"
                ));
                None
            }
        };
    if let Some((d, x, pf)) = multisine(lo, hi, notes) {
        inputs.push(("multisine", d, x, pf));
    }
    if let Some(b) = cl_band {
        let (chi, clo) = (b.start_rad_s, b.end_rad_s);
        let sweep = Excitation::Sweep {
            amplitude: 1.0,
            start_s: lead,
            start_rad_s: chi,
            end_rad_s: clo,
            duration_s,
            schedule: Schedule::Linear,
        };
        inputs.push((
            "fbw-sweep",
            format!("{chi:.2} -> {clo:.2} rad/s over {duration_s:.0} s (the closed-loop band)"),
            sweep.sample(1.0 / dt, n),
            None,
        ));
        if let Some((d, x, pf)) = multisine(clo, chi, notes) {
            inputs.push((
                "fbw-multisine",
                format!("{d} (the closed-loop band)"),
                x,
                pf,
            ));
        }
    }
    for (kind, levels) in [("3211", &LEVELS_3211[..]), ("doublet", &DOUBLET[..])] {
        let step = round_step(multistep_peak(levels) / w_sp);
        let e = if kind == "3211" {
            Excitation::ThreeTwoOneOne {
                amplitude: 1.0,
                start_s: lead,
                step_s: step,
            }
        } else {
            Excitation::Doublet {
                amplitude: 1.0,
                start_s: lead,
                step_s: step,
            }
        };
        inputs.push((
            kind,
            format!("step {step:.2} s"),
            e.sample(1.0 / dt, n),
            None,
        ));
    }
    let target = options.alpha_excursion_deg;
    let mut out = Vec::new();
    for (kind, description, u, peak_factor) in inputs {
        match crate::accuracy::predict(lin, law, tau_s, &u, dt, options.noise_std_rad) {
            Ok(p) if p.alpha_excursion_deg > 0.0 => {
                let k = p.alpha_excursion_deg / target;
                out.push(Candidate {
                    kind,
                    description,
                    predicted_std_error: p
                        .std_error
                        .iter()
                        .map(|(n, v)| (n.clone(), v * k))
                        .collect(),
                    predicted_relative_std_error_pct: p
                        .relative_std_error_pct
                        .iter()
                        .map(|(n, v)| (n.clone(), v * k))
                        .collect(),
                    alpha_excursion_deg: target,
                    amplitude_deg: (1.0 / k).to_degrees(),
                    peak_factor,
                });
            }
            Ok(_) => notes.push(format!(
                "predicted accuracy: the {kind} does not move alpha"
            )),
            Err(e) => notes.push(format!("predicted accuracy: the {kind}: {e}")),
        }
    }
    out.sort_by(|a, b| worst_bound(a).0.total_cmp(&worst_bound(b).0));
    Ok(out)
}

/// The largest predicted relative standard error of a candidate, %, and its derivative.
fn worst_bound(c: &Candidate) -> (f64, String) {
    c.predicted_relative_std_error_pct
        .iter()
        .fold((0.0f64, String::new()), |(w, p), (n, v)| {
            if *v > w {
                (*v, n.clone())
            } else {
                (w, p)
            }
        })
}

/// Eq. 14 on the closed loop ([`ClosedLoopBand`]); `None` (with a note) when the closed loop
/// has no oscillatory short period or the band is empty.
#[allow(clippy::too_many_arguments)]
fn closed_loop_band(
    lin: &LinearModel,
    law: &ControlLaw,
    tau_s: f64,
    modes: &DesignModes,
    range: &FrequencyRange,
    options: &DesignOptions,
    notes: &mut Vec<String>,
) -> Option<ClosedLoopBand> {
    let cl = fcs_law::ClosedLoopLinear::new(lin, law, tau_s);
    let Some(sp) = cl.short_period() else {
        notes.push(format!(
            "closed-loop band: the closed loop under the {} law has no oscillatory short period below 10 rad/s; only the paper's band is designed",
            law.name()
        ));
        return None;
    };
    let w_sp = sp.omega_rad_s;
    let phugoid = cl
        .eigenvalues()
        .iter()
        .filter(|z| z.1 > 1e-9)
        .map(|z| z.0.hypot(z.1))
        .filter(|w| *w < 0.9 * w_sp)
        .min_by(f64::total_cmp);
    let top = match range.table.upper {
        Some(u) => (3.0 * w_sp).min(u),
        None => 3.0 * w_sp,
    };
    let band = if top < w_sp {
        [w_sp, w_sp]
    } else {
        [w_sp, top]
    };
    let start_rad_s =
        ((band[0] + options.high_position * (band[1] - band[0])) * 100.0).floor() / 100.0;
    let low = phugoid.unwrap_or(modes.phugoid.omega_rad_s);
    let end_rad_s = ((low * 100.0).round() / 100.0).max(0.01);
    if end_rad_s >= start_rad_s {
        notes.push(format!(
            "closed-loop band: omega_low {end_rad_s:.2} rad/s is not below omega_high {start_rad_s:.2} rad/s; only the paper's band is designed"
        ));
        return None;
    }
    let above = w_sp > range.start_rad_s;
    if above {
        notes.push(format!(
            "closed-loop band: under the {} law the short period is at {w_sp:.2} rad/s, above the paper's sweep start {:.2} rad/s (from the bare airframe's {:.2} rad/s): the paper's band misses the mode the elevator excites",
            law.name(),
            range.start_rad_s,
            modes.short_period.omega_rad_s
        ));
    }
    Some(ClosedLoopBand {
        short_period_rad_s: w_sp,
        short_period_damping: sp.damping,
        phugoid_rad_s: phugoid,
        omega_high_range_rad_s: band,
        start_rad_s,
        end_rad_s,
        short_period_above_paper_band: above,
    })
}

/// The open-loop short-period and phugoid modes of `lin`, with notes when a mode is not
/// oscillatory or unstable.
fn open_loop_modes(
    lin: &LinearModel,
    notes: &mut Vec<String>,
) -> Result<DesignModes, SpectralError> {
    let m = modes(&lin.a)?;
    let sp = ModeSummary::of(&m.short_period);
    let ph = ModeSummary::of(&m.phugoid);
    if !(m.short_period.oscillatory && m.phugoid.oscillatory) {
        notes.push("modes: a mode of the open-loop model is not oscillatory; its period is taken as 2 pi / omega".into());
    }
    if m.short_period.damping <= 0.0 || m.phugoid.damping <= 0.0 {
        notes.push("modes: the open-loop model has an unstable mode; the term responses are those of an unstable system".into());
    }
    Ok(DesignModes {
        short_period: sp,
        phugoid: ph,
    })
}

/// Step 2 (and 3): the term responses, eq. 10 per term, `omega_high` per equation and the
/// upper limit (eqs. 11-13), the range of eq. 14 and the sweep's ends.
struct FrequencyRange {
    responses: FrequencyResponses,
    terms: Vec<TermOmegaHigh>,
    table: OmegaHighTable,
    range: [f64; 2],
    start_rad_s: f64,
    end_rad_s: f64,
}

/// Step 2 (eqs. 10-14): `omega_high` from the falls of the term responses; step 3: the low
/// end `omega_p`.
fn frequency_range(
    lin: &LinearModel,
    modes: &DesignModes,
    options: &DesignOptions,
    notes: &mut Vec<String>,
) -> Result<FrequencyRange, SpectralError> {
    let [rlo, rhi] = options.response_range_rad_s;
    let grid = log_grid(rlo, rhi, options.response_points)?;
    let responses = term_responses(lin, &grid)?;
    let mut terms = Vec::new();
    for t in &responses.terms {
        let fall = fall_from(
            &grid,
            &t.amplitude,
            options.k,
            options.fall_scale,
            options.fall_reference,
        )?;
        terms.push(TermOmegaHigh {
            term: t.name.clone(),
            equation: t.equation,
            fall,
        });
    }
    let of_term = |name: &str| {
        terms
            .iter()
            .find(|t| t.term == name)
            .and_then(|t| t.fall.omega_high_rad_s)
    };
    let of_eq = |eq: Equation| {
        min_opt(
            terms
                .iter()
                .filter(|t| t.equation == eq)
                .map(|t| t.fall.omega_high_rad_s),
        )
    };
    let (mh, xh, zh) = (of_eq(Equation::M), of_eq(Equation::X), of_eq(Equation::Z));
    let upper = min_opt([mh, xh, zh]);
    let table = OmegaHighTable {
        M_V: of_term("M_V"),
        M_alpha: of_term("M_alpha"),
        M_q: of_term("M_q"),
        M: mh,
        X: xh,
        Z: zh,
        upper,
    };
    for t in &terms {
        if t.fall.omega_high_rad_s.is_none() && !t.term.ends_with("_de") {
            notes.push(format!(
                "eq. 10: the {} term does not fall by k |A2| within {rlo}-{rhi} rad/s; it sets no omega_high",
                t.term
            ));
        }
    }
    let w_sp = modes.short_period.omega_rad_s;
    let w_p = modes.phugoid.omega_rad_s;
    let top = match upper {
        Some(u) => (3.0 * w_sp).min(u),
        None => {
            notes.push("eq. 13: no term gives an omega_high; the range top is 3 omega_sp".into());
            3.0 * w_sp
        }
    };
    let range = if top < w_sp {
        notes.push(format!(
            "eq. 14: the upper limit {top:.3} rad/s is below omega_sp = {w_sp:.3} rad/s; the sweep starts at omega_sp so that it covers the short period"
        ));
        [w_sp, w_sp]
    } else {
        [w_sp, top]
    };
    let start_rad_s =
        ((range[0] + options.high_position * (range[1] - range[0])) * 100.0).floor() / 100.0;
    let end_rad_s = ((w_p * 100.0).round() / 100.0).max(0.01);
    if end_rad_s >= start_rad_s {
        return Err(SpectralError::Design {
            step: "frequency range",
            reason: format!(
                "omega_p = {w_p:.3} rad/s is not below omega_high = {start_rad_s:.3} rad/s"
            ),
        });
    }
    Ok(FrequencyRange {
        responses,
        terms,
        table,
        range,
        start_rad_s,
        end_rad_s,
    })
}

/// Step 5: `(sweep duration, record length)`, s: the record is `record_margin` phugoid
/// periods rounded up to `record_round_s`, the sweep lasts the record and at least one
/// short-period period.
fn duration(modes: &DesignModes, options: &DesignOptions, notes: &mut Vec<String>) -> (f64, f64) {
    let sp = modes.short_period;
    let ph = modes.phugoid;
    let round = options.record_round_s;
    let record_s =
        ((options.record_margin * ph.period_or_cycle_s() / round).ceil() * round).max(round);
    let mut duration_s = record_s;
    if duration_s < sp.period_or_cycle_s() {
        duration_s = (sp.period_or_cycle_s() / round).ceil() * round;
        notes.push("duration: the sweep is lengthened to one short-period period".into());
    }
    let record_s = record_s.max(duration_s);
    (duration_s, record_s)
}

/// Step 4's outcome: the recommended sweep, how its amplitude was found, and the search
/// problem (reused for the ranking laws).
struct Sized<'a> {
    recommended: Recommended,
    search: AmplitudeSearch,
    problem: AmplitudeProblem<'a>,
}

/// Step 4: the loaded amplitude of the sweep that gives the requested angle-of-attack
/// excursion under the campaign's `law`, rounded, and a check run with it.
#[allow(clippy::too_many_arguments)]
fn amplitude<'a>(
    trim: &'a Trim,
    law: &ControlLaw,
    options: &DesignOptions,
    range: &FrequencyRange,
    duration_s: f64,
    record_s: f64,
    notes: &mut Vec<String>,
) -> Result<Sized<'a>, SpectralError> {
    let dt = options.dt_s;
    let n_rec = (record_s / dt).round() as usize;
    let unit_sweep = Recommended {
        kind: "sweep",
        start_rad_s: range.start_rad_s,
        end_rad_s: range.end_rad_s,
        amplitude_deg: 1.0,
        duration_s,
        record_s,
    };
    let act = trim.airframe.aircraft.actuator;
    let a_max = act.position_limit_rad - trim.elevator_rad.abs();
    let target = options.alpha_excursion_deg.to_radians();
    let problem = AmplitudeProblem {
        trim,
        sweep: unit_sweep.excitation(),
        n: n_rec,
        dt_s: dt,
        target,
        a_max,
    };
    let (a_rad, mut sims) = amplitude_for(&problem, law, notes)?;
    let q = options.amplitude_round_deg;
    let amplitude_deg = ((a_rad.to_degrees() / q).round() * q * 1e6).round() / 1e6;
    let recommended = Recommended {
        amplitude_deg,
        ..unit_sweep
    };
    let check = run(trim, law, &recommended.excitation(), n_rec, dt)?;
    sims += 1;
    if check.rate_limited > 0 || check.position_limited > 0 {
        notes.push(format!(
            "amplitude: the actuator is limited on {} samples (rate) and {} samples (position) with the recommended sweep under the {} law",
            check.rate_limited, check.position_limited, law.name()
        ));
    }
    let search = AmplitudeSearch {
        law: law.name(),
        target_alpha_deg: options.alpha_excursion_deg,
        achieved_alpha_deg: check.max_dalpha_rad.to_degrees(),
        final_deflection_deg: check.max_dde_rad.to_degrees(),
        simulations: sims,
        rate_limited_steps: check.rate_limited,
        position_limited_steps: check.position_limited,
    };
    Ok(Sized {
        recommended,
        search,
        problem,
    })
}

/// What [`rank_signals`] returns: the ranking (law by law, best first), the runs and the
/// comparison band.
type Ranking = (Vec<RankEntry>, Vec<CandidateRun>, [f64; 2]);

/// Step 1 (Section 4.1): every candidate loaded at the same energy under each ranking law,
/// the loaded signal compared with the final deflection, ranked per law. Returns the
/// ranking (law by law, best first), the runs and the comparison band.
#[allow(clippy::too_many_arguments)]
fn rank_signals(
    trim: &Trim,
    law: &ControlLaw,
    options: &DesignOptions,
    modes: &DesignModes,
    range: &FrequencyRange,
    duration_s: f64,
    sized: &Sized<'_>,
    notes: &mut Vec<String>,
) -> Result<Ranking, SpectralError> {
    let [rlo, rhi] = options.response_range_rad_s;
    let w_sp = modes.short_period.omega_rad_s;
    let w_p = modes.phugoid.omega_rad_s;
    let (start_rad_s, end_rad_s) = (range.start_rad_s, range.end_rad_s);
    let dt = options.dt_s;
    let band = options.band_rad_s.unwrap_or([w_p, 3.0 * w_sp]);
    let cmp_opts = CompareOptions {
        band_lo_rad_s: band[0],
        band_hi_rad_s: band[1],
        grid_lo_rad_s: rlo,
        grid_hi_rad_s: rhi,
        ..CompareOptions::default()
    };
    let lead = options.ranking_lead_s;
    let step_d = multistep_peak(&DOUBLET) / w_sp;
    let step_3211 = multistep_peak(&LEVELS_3211) / w_sp;
    let round_step = |s: f64| ((s / dt).round() * dt).max(dt);
    let shapes = [
        Excitation::Sweep {
            amplitude: 1.0,
            start_s: lead,
            start_rad_s,
            end_rad_s,
            duration_s,
            schedule: Schedule::Linear,
        },
        Excitation::ThreeTwoOneOne {
            amplitude: 1.0,
            start_s: lead,
            step_s: round_step(step_3211),
        },
        Excitation::Doublet {
            amplitude: 1.0,
            start_s: lead,
            step_s: round_step(step_d),
        },
        Excitation::Pulse {
            amplitude: 1.0,
            start_s: lead,
            width_s: round_step(step_d),
        },
        Excitation::Sine {
            amplitude: 1.0,
            start_s: lead,
            omega_rad_s: w_sp,
            duration_s,
        },
    ];
    // The record ends with the sweep (as in the recommended case, record = duration, and the
    // paper's T = 50/50 s runs), and at least 10 s after the multisteps end.
    let steps_end = shapes[1..4].iter().map(|e| e.end_s()).fold(0.0, f64::max) + 10.0;
    let rank_record = (lead + duration_s).max(steps_end);
    let n_rank = (rank_record / dt).round() as usize;
    let unit_energy: Vec<f64> = shapes
        .iter()
        .map(|e| Ok(excitation::energy(&e.try_sample(1.0 / dt, n_rank)?, dt)))
        .collect::<Result<_, SpectralError>>()?;
    let laws = options
        .ranking_laws
        .clone()
        .unwrap_or_else(|| default_ranking_laws(law));
    let lim = options.ranking_alpha_limit_deg.to_radians();
    let mut ranking = Vec::new();
    let mut runs = Vec::new();
    for rl in &laws {
        rl.validate()?;
        // Reference: the sweep amplitude that gives the requested excursion under this law.
        let a_ref = if rl == law {
            sized.recommended.amplitude_deg.to_radians()
        } else {
            let (a, _) = amplitude_for(&sized.problem, rl, notes)?;
            a
        };
        let mut e_ref = a_ref * a_ref * unit_energy[0];
        let mut attempt = 0;
        let mut first_reason = String::new();
        let (entries, law_runs) = loop {
            let mut entries = Vec::new();
            let mut law_runs = Vec::new();
            let mut too_big = false;
            let mut why = String::new();
            for (shape, &e1) in shapes.iter().zip(&unit_energy) {
                let amp = (e_ref / e1).sqrt();
                let ex = shape.with_amplitude(amp);
                let st = match run(trim, rl, &ex, n_rank, dt) {
                    Ok(s) => s,
                    Err(e) => {
                        too_big = true;
                        why = format!("the {} diverged ({e})", ex.kind());
                        break;
                    }
                };
                if st.max_dalpha_rad > lim || st.rate_limited + st.position_limited > 0 {
                    too_big = true;
                    why = format!(
                        "the {} at {:.2} deg reached {:.2} deg of angle of attack with {} rate- and {} position-limited samples",
                        ex.kind(),
                        amp.to_degrees(),
                        st.max_dalpha_rad.to_degrees(),
                        st.rate_limited,
                        st.position_limited
                    );
                    break;
                }
                let c = compare_signals(&st.loaded, &st.final_, dt, &cmp_opts)?;
                let spectra = spectra_on_grid(&st.loaded, &st.final_, dt, &cmp_opts)?;
                entries.push(RankEntry {
                    kind: ex.kind(),
                    law: rl.name(),
                    shape_correlation: c.shape_correlation,
                    band_energy_kept: c.band_energy_kept,
                    rank: 0,
                    eligible: matches!(ex.kind(), "sweep" | "3211" | "doublet"),
                    score_rank: 0,
                    score: c.score,
                    amplitude_deg: amp.to_degrees(),
                    alpha_excursion_deg: st.max_dalpha_rad.to_degrees(),
                    limited_steps: st.rate_limited + st.position_limited,
                    comparison: c,
                });
                law_runs.push(CandidateRun {
                    kind: ex.kind(),
                    law: rl.name(),
                    excitation: ex,
                    dt_s: dt,
                    loaded_rad: st.loaded,
                    final_rad: st.final_,
                    spectra,
                });
            }
            if !too_big {
                break (entries, law_runs);
            }
            if attempt == 0 {
                first_reason = why;
            }
            attempt += 1;
            if attempt > 8 {
                return Err(SpectralError::Design {
                    step: "signal type",
                    reason: format!("no common energy keeps every candidate linear and inside the actuator limits under the {} law", rl.name()),
                });
            }
            e_ref *= 0.25;
        };
        if attempt > 0 {
            notes.push(format!(
                "signal type: under the {} law the common loaded energy was reduced {}x (amplitude /{}) to keep every candidate within {:.1} deg of angle of attack and inside the actuator limits (at the sweep's {:.2} deg, {})",
                rl.name(), 4usize.pow(attempt), 2usize.pow(attempt), options.ranking_alpha_limit_deg, a_ref.to_degrees(), first_reason
            ));
        }
        ranking.append(&mut ranked(entries));
        runs.extend(law_runs);
    }
    Ok((ranking, runs, band))
}

/// Ranks one law's entries: `score_rank` by score alone, `rank` eligible candidates first,
/// then by score; returned in `rank` order.
fn ranked(mut entries: Vec<RankEntry>) -> Vec<RankEntry> {
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_by(|&a, &b| entries[b].score.total_cmp(&entries[a].score));
    for (r, &i) in order.iter().enumerate() {
        entries[i].score_rank = r + 1;
    }
    order.sort_by(|&a, &b| {
        entries[b]
            .eligible
            .cmp(&entries[a].eligible)
            .then(entries[b].score.total_cmp(&entries[a].score))
    });
    for (r, &i) in order.iter().enumerate() {
        entries[i].rank = r + 1;
    }
    order.iter().map(|&i| entries[i].clone()).collect()
}
