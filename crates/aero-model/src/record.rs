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

    /// Appends `samples` column by column: the same record as [`FlightRecord::push`] of each,
    /// in fourteen passes that the compiler vectorises. A simulation that buffers a few dozen
    /// samples and appends them at once saves the fourteen column pushes per step (issue 19).
    pub fn extend_from_samples(&mut self, samples: &[Sample]) {
        fn col(dst: &mut Vec<f64>, samples: &[Sample], f: impl Fn(&Sample) -> f64) {
            dst.extend(samples.iter().map(f));
        }
        col(&mut self.t_s, samples, |s| s.t_s);
        col(&mut self.airspeed_mps, samples, |s| s.airspeed_mps);
        col(&mut self.alpha_rad, samples, |s| s.alpha_rad);
        col(&mut self.q_rad_s, samples, |s| s.q_rad_s);
        col(&mut self.theta_rad, samples, |s| s.theta_rad);
        col(&mut self.altitude_m, samples, |s| s.altitude_m);
        col(&mut self.ax_mps2, samples, |s| s.ax_mps2);
        col(&mut self.az_mps2, samples, |s| s.az_mps2);
        col(&mut self.axk_mps2, samples, |s| s.axk_mps2);
        col(&mut self.nz_g, samples, |s| s.nz_g);
        col(&mut self.de_rad, samples, |s| s.de_rad);
        col(&mut self.de_loaded_rad, samples, |s| s.de_loaded_rad);
        col(&mut self.qdot_rad_s2, samples, |s| s.qdot_rad_s2);
        col(&mut self.alphadot_rad_s, samples, |s| s.alphadot_rad_s);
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
