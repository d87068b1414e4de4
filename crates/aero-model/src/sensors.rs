//! Sensor noise: Gaussian, per channel, from an explicit seed.
//!
//! Each channel draws from its own Xoshiro256++ stream, seeded from the campaign seed and
//! the channel's index, so that adding noise to one channel never changes another's, and the
//! result depends on nothing but the seed (not on threads or time).

use crate::record::Sample;
use crate::ziggurat::{LaneRng, Lanes};

/// A measured channel of the flight record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)]
pub enum Channel {
    Airspeed = 0,
    Alpha,
    Q,
    Theta,
    Altitude,
    Ax,
    Az,
    Axk,
    Nz,
    Elevator,
    ElevatorLoaded,
}

/// Number of channels.
pub const N_CHANNELS: usize = 11;

impl Channel {
    /// All channels.
    pub const ALL: [Channel; N_CHANNELS] = [
        Channel::Airspeed,
        Channel::Alpha,
        Channel::Q,
        Channel::Theta,
        Channel::Altitude,
        Channel::Ax,
        Channel::Az,
        Channel::Axk,
        Channel::Nz,
        Channel::Elevator,
        Channel::ElevatorLoaded,
    ];
}

/// Noise standard deviations per channel (SI units and radians) and the seed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoiseModel {
    /// Seed of the generators.
    pub seed: u64,
    /// Standard deviation per channel, indexed by `Channel as usize`.
    pub std: [f64; N_CHANNELS],
}

impl NoiseModel {
    /// No noise at all (the truth).
    pub fn none() -> Self {
        NoiseModel::default()
    }
    /// Sets one channel's standard deviation.
    pub fn with(mut self, ch: Channel, std: f64) -> Self {
        self.std[ch as usize] = std;
        self
    }
    /// True when every standard deviation is zero.
    pub fn is_zero(&self) -> bool {
        self.std.iter().all(|&s| s == 0.0)
    }
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A running noise generator for a [`NoiseModel`].
#[derive(Debug, Clone)]
pub struct NoiseSource {
    model: NoiseModel,
    /// The channels' streams four at a time: channel `c` is lane `c % 4` of group `c / 4`
    /// (the last group's fourth lane is a stream nobody reads).
    groups: [Lanes; GROUPS],
}

/// Groups of four streams that hold the channels.
const GROUPS: usize = N_CHANNELS.div_ceil(4);

/// [`NoiseSource::fill`] of the `W` channels from `first` on, the lanes of `lanes`.
#[inline(always)]
fn fill_group<const W: usize>(
    lanes: &mut Lanes,
    std: &[f64; N_CHANNELS],
    first: usize,
    draws: &mut [[f64; N_CHANNELS]],
) {
    let std: [f64; W] = std::array::from_fn(|l| std[first + l]);
    if std == [0.0; W] {
        draws.iter_mut().for_each(|d| d[first..first + W].fill(0.0));
        return;
    }
    lanes.standard_normals(draws.len(), |row, z| {
        let d = &mut draws[row];
        for l in 0..W {
            d[first + l] = if std[l] != 0.0 { std[l] * z[l] } else { 0.0 };
        }
    });
}

impl NoiseSource {
    /// Starts the streams of `model`.
    pub fn new(model: NoiseModel) -> Self {
        let groups = std::array::from_fn(|g| {
            Lanes::new(std::array::from_fn(|l| {
                let i = (4 * g + l) as u64;
                LaneRng::seed_from_u64(splitmix64(model.seed ^ splitmix64(i + 1)))
            }))
        });
        NoiseSource { model, groups }
    }

    /// The next noise draw of every channel (zero where the channel has no noise).
    #[inline]
    pub fn next_draw(&mut self) -> [f64; N_CHANNELS] {
        let mut out = [0.0; N_CHANNELS];
        for (i, o) in out.iter_mut().enumerate() {
            // A channel without noise has a stream nobody reads: skip its draw (the other
            // channels' streams are their own, so they do not change).
            if self.model.std[i] != 0.0 {
                let (g, l) = (i / 4, i % 4);
                let mut rng = self.groups[g].lane(l);
                *o = self.model.std[i] * rng.standard_normal();
                self.groups[g].set_lane(l, rng);
            }
        }
        out
    }

    /// The next `draws.len()` draws of every channel into `draws` (row `k`: the `k`-th next
    /// draw): the same values as as many [`NoiseSource::next_draw`] calls, since each channel
    /// has its own stream. The streams run four at a time in the lanes of one generator
    /// (`ziggurat.rs`), a row after another, so a simulation that draws a block ahead does not
    /// visit the eleven streams one by one at every sample (issue 19). A channel without
    /// noise reads `0.0` (its stream, which nobody reads, may advance).
    pub fn fill(&mut self, draws: &mut [[f64; N_CHANNELS]]) {
        let [g0, g1, g2] = &mut self.groups;
        let std = &self.model.std;
        fill_group::<4>(g0, std, 0, draws);
        fill_group::<4>(g1, std, 4, draws);
        fill_group::<{ N_CHANNELS - 8 }>(g2, std, 8, draws);
    }

    /// `truth` with the draw `n` ([`NoiseSource::fill`]) added, as [`NoiseSource::measure`]
    /// adds its draw (qdot and alphadot stay true).
    #[inline]
    pub fn add_draw(truth: &Sample, n: &[f64; N_CHANNELS]) -> Sample {
        let mut s = *truth;
        s.airspeed_mps += n[Channel::Airspeed as usize];
        s.alpha_rad += n[Channel::Alpha as usize];
        s.q_rad_s += n[Channel::Q as usize];
        s.theta_rad += n[Channel::Theta as usize];
        s.altitude_m += n[Channel::Altitude as usize];
        s.ax_mps2 += n[Channel::Ax as usize];
        s.az_mps2 += n[Channel::Az as usize];
        s.axk_mps2 += n[Channel::Axk as usize];
        s.nz_g += n[Channel::Nz as usize];
        s.de_rad += n[Channel::Elevator as usize];
        s.de_loaded_rad += n[Channel::ElevatorLoaded as usize];
        s
    }

    /// Adds the next draw to a true sample (qdot and alphadot stay true).
    #[inline]
    pub fn measure(&mut self, truth: &Sample) -> Sample {
        let n = self.next_draw();
        Self::add_draw(truth, &n)
    }
}
