//! The flight record: time histories of a (virtual) flight test, SI units and radians.

/// One sample of a flight record.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(missing_docs)]
pub struct Sample {
    pub t_s: f64,
    pub airspeed_mps: f64,
    pub alpha_rad: f64,
    pub q_rad_s: f64,
    pub theta_rad: f64,
    pub altitude_m: f64,
    pub ax_mps2: f64,
    pub az_mps2: f64,
    pub axk_mps2: f64,
    pub nz_g: f64,
    /// Final elevator deflection (actuator output), rad.
    pub de_rad: f64,
    /// The excitation loaded onto the elevator module, rad.
    pub de_loaded_rad: f64,
    /// True pitch acceleration, rad/s^2 (never noisy).
    pub qdot_rad_s2: f64,
    /// True angle-of-attack rate, rad/s (never noisy).
    pub alphadot_rad_s: f64,
}

/// Number of values of a [`Sample`] (and columns of a [`FlightRecord`]).
pub const N_FIELDS: usize = 14;

impl Sample {
    /// The values in the order of [`FlightRecord::columns_mut`].
    #[inline(always)]
    pub fn to_array(&self) -> [f64; N_FIELDS] {
        [
            self.t_s,
            self.airspeed_mps,
            self.alpha_rad,
            self.q_rad_s,
            self.theta_rad,
            self.altitude_m,
            self.ax_mps2,
            self.az_mps2,
            self.axk_mps2,
            self.nz_g,
            self.de_rad,
            self.de_loaded_rad,
            self.qdot_rad_s2,
            self.alphadot_rad_s,
        ]
    }
}

/// Column-wise flight record.
#[derive(Debug, Clone, PartialEq, Default)]
#[allow(missing_docs)]
pub struct FlightRecord {
    pub t_s: Vec<f64>,
    pub airspeed_mps: Vec<f64>,
    pub alpha_rad: Vec<f64>,
    pub q_rad_s: Vec<f64>,
    pub theta_rad: Vec<f64>,
    pub altitude_m: Vec<f64>,
    pub ax_mps2: Vec<f64>,
    pub az_mps2: Vec<f64>,
    pub axk_mps2: Vec<f64>,
    pub nz_g: Vec<f64>,
    pub de_rad: Vec<f64>,
    pub de_loaded_rad: Vec<f64>,
    pub qdot_rad_s2: Vec<f64>,
    pub alphadot_rad_s: Vec<f64>,
}

/// Samples a [`SampleBlock`] holds.
pub const SAMPLE_BLOCK: usize = 64;

/// Up to [`SAMPLE_BLOCK`] samples, column by column: a simulation's staging area. Writing a
/// sample here is fourteen stores at one index; [`FlightRecord::append_block`] then copies
/// each column at once, instead of fourteen column pushes per step, which were the largest
/// cost of a closed-loop step after the integration itself (issue 19, docs/PERFORMANCE.md).
#[derive(Debug, Clone)]
pub struct SampleBlock {
    len: usize,
    /// `cols[f][k]`: value `f` ([`Sample::to_array`] order) of sample `k`.
    cols: [[f64; SAMPLE_BLOCK]; N_FIELDS],
}

impl Default for SampleBlock {
    fn default() -> Self {
        SampleBlock {
            len: 0,
            cols: [[0.0; SAMPLE_BLOCK]; N_FIELDS],
        }
    }
}

impl SampleBlock {
    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the block holds no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// True when the block holds [`SAMPLE_BLOCK`] samples.
    pub fn is_full(&self) -> bool {
        self.len == SAMPLE_BLOCK
    }

    /// Adds a sample (panics when the block is full).
    #[inline(always)]
    pub fn push(&mut self, s: &Sample) {
        let k = self.len;
        for (c, v) in self.cols.iter_mut().zip(s.to_array()) {
            c[k] = v;
        }
        self.len = k + 1;
    }

    /// Empties the block.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

impl FlightRecord {
    /// An empty record with room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        FlightRecord {
            t_s: v(),
            airspeed_mps: v(),
            alpha_rad: v(),
            q_rad_s: v(),
            theta_rad: v(),
            altitude_m: v(),
            ax_mps2: v(),
            az_mps2: v(),
            axk_mps2: v(),
            nz_g: v(),
            de_rad: v(),
            de_loaded_rad: v(),
            qdot_rad_s2: v(),
            alphadot_rad_s: v(),
        }
    }

    /// Appends one sample.
    #[inline(always)]
    pub fn push(&mut self, s: &Sample) {
        self.t_s.push(s.t_s);
        self.airspeed_mps.push(s.airspeed_mps);
        self.alpha_rad.push(s.alpha_rad);
        self.q_rad_s.push(s.q_rad_s);
        self.theta_rad.push(s.theta_rad);
        self.altitude_m.push(s.altitude_m);
        self.ax_mps2.push(s.ax_mps2);
        self.az_mps2.push(s.az_mps2);
        self.axk_mps2.push(s.axk_mps2);
        self.nz_g.push(s.nz_g);
        self.de_rad.push(s.de_rad);
        self.de_loaded_rad.push(s.de_loaded_rad);
        self.qdot_rad_s2.push(s.qdot_rad_s2);
        self.alphadot_rad_s.push(s.alphadot_rad_s);
    }

    /// Appends the samples of `block` (the same record as [`FlightRecord::push`] of each, in
    /// order), one contiguous copy per column.
    pub fn append_block(&mut self, block: &SampleBlock) {
        for (dst, src) in self.columns_mut().into_iter().zip(&block.cols) {
            dst.extend_from_slice(&src[..block.len]);
        }
    }

    /// The columns in the order of [`Sample::to_array`].
    pub fn columns_mut(&mut self) -> [&mut Vec<f64>; N_FIELDS] {
        [
            &mut self.t_s,
            &mut self.airspeed_mps,
            &mut self.alpha_rad,
            &mut self.q_rad_s,
            &mut self.theta_rad,
            &mut self.altitude_m,
            &mut self.ax_mps2,
            &mut self.az_mps2,
            &mut self.axk_mps2,
            &mut self.nz_g,
            &mut self.de_rad,
            &mut self.de_loaded_rad,
            &mut self.qdot_rad_s2,
            &mut self.alphadot_rad_s,
        ]
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True when the record holds no sample.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Sample `k`.
    pub fn sample(&self, k: usize) -> Sample {
        Sample {
            t_s: self.t_s[k],
            airspeed_mps: self.airspeed_mps[k],
            alpha_rad: self.alpha_rad[k],
            q_rad_s: self.q_rad_s[k],
            theta_rad: self.theta_rad[k],
            altitude_m: self.altitude_m[k],
            ax_mps2: self.ax_mps2[k],
            az_mps2: self.az_mps2[k],
            axk_mps2: self.axk_mps2[k],
            nz_g: self.nz_g[k],
            de_rad: self.de_rad[k],
            de_loaded_rad: self.de_loaded_rad[k],
            qdot_rad_s2: self.qdot_rad_s2[k],
            alphadot_rad_s: self.alphadot_rad_s[k],
        }
    }

    /// Sample interval (from the first two samples), s.
    pub fn dt_s(&self) -> Option<f64> {
        (self.t_s.len() >= 2).then(|| self.t_s[1] - self.t_s[0])
    }
}
