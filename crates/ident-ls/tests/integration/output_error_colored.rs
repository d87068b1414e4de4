//! The coloured-residual standard errors of output error (Morelli & Klein 1997, by FFT in
//! `ident_ls::lagsum`) against the direct lag sum computed here, on a real output-error fit:
//! two records of a short-period model with coloured, cross-correlated output noise, so that
//! the lag sum runs over many lags (the FFT paths) and the cross-covariances are not symmetric.
//!
//! The reference rebuilds everything from the fit's public results: the model simulated by
//! the same Runge-Kutta stages with forward-mode derivatives (exact sensitivities of the
//! discrete simulation), the residuals, whitening by the reported `R`, and
//! `M^-1 [sum_i sum_j S_i' R^-1 Ree(j - i) R^-1 S_j] M^-1` summed directly over every sample
//! pair within the lag the fit reports.

use faer::Mat;
use ident_ls::{output_error, EstimationSpec, Manoeuvre, OutputErrorOptions, OutputKind, Signal};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::collections::BTreeMap;

/// Parameter order of the reference: alphadot = q + Z_alpha a + Z_q q + Z_de de + Z_0,
/// qdot = M_alpha a + M_q q + M_de de + M_0.
const NAMES: [&str; 8] = [
    "Z_alpha", "Z_q", "Z_de", "Z_0", "M_alpha", "M_q", "M_de", "M_0",
];
const TRUTH: [f64; 8] = [-0.8, 0.05, -0.1, -0.002, -4.0, -1.5, -6.0, 0.05];
const DT: f64 = 0.02;

fn elevator(t: f64, phase: f64) -> f64 {
    0.01 + 0.02 * ((0.9 * t + phase).sin() * (0.13 * t).cos() + 0.4 * (2.7 * t).sin())
}

/// A value with its derivatives with respect to the eight parameters.
#[derive(Clone, Copy)]
struct Dual {
    v: f64,
    d: [f64; 8],
}

impl Dual {
    fn constant(v: f64) -> Dual {
        Dual { v, d: [0.0; 8] }
    }
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            d: std::array::from_fn(|k| self.d[k] + o.d[k]),
        }
    }
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            d: std::array::from_fn(|k| self.d[k] * o.v + self.v * o.d[k]),
        }
    }
    fn scale(self, s: f64) -> Dual {
        Dual {
            v: self.v * s,
            d: std::array::from_fn(|k| self.d[k] * s),
        }
    }
}

/// The model's right-hand side with the parameters as duals.
fn rhs(th: &[Dual; 8], x: [Dual; 2], u: f64) -> [Dual; 2] {
    let u = Dual::constant(u);
    [
        x[1].add(th[0].mul(x[0]))
            .add(th[1].mul(x[1]))
            .add(th[2].mul(u))
            .add(th[3]),
        th[4]
            .mul(x[0])
            .add(th[5].mul(x[1]))
            .add(th[6].mul(u))
            .add(th[7]),
    ]
}

/// RK4 with the input at the start of the step, the average at mid-step and the next input
/// at the end (the estimator's default interpolation), from `x0`; the state at every sample.
fn simulate(th: &[Dual; 8], x0: [f64; 2], u: &[f64]) -> Vec<[Dual; 2]> {
    let mut x = x0.map(Dual::constant);
    let mut out = Vec::with_capacity(u.len());
    out.push(x);
    let axpy =
        |x: [Dual; 2], h: f64, k: [Dual; 2]| [x[0].add(k[0].scale(h)), x[1].add(k[1].scale(h))];
    for w in u.windows(2) {
        let (u0, u1) = (w[0], w[1]);
        let um = 0.5 * (u0 + u1);
        let k1 = rhs(th, x, u0);
        let k2 = rhs(th, axpy(x, 0.5 * DT, k1), um);
        let k3 = rhs(th, axpy(x, 0.5 * DT, k2), um);
        let k4 = rhs(th, axpy(x, DT, k3), u1);
        for r in 0..2 {
            let sum = k1[r].add(k2[r].scale(2.0)).add(k3[r].scale(2.0)).add(k4[r]);
            x[r] = x[r].add(sum.scale(DT / 6.0));
        }
        out.push(x);
    }
    out
}

/// A record of the true model (RK4 at 100 steps per sample would differ from the estimator's;
/// the same integrator at the sample rate is enough, the fit does not need to be exact) with
/// output noise: a shared AR(1) process, on q three samples later, plus white noise.
fn record(name: &str, n: usize, seed: u64, phase: f64) -> Manoeuvre {
    let th = TRUTH.map(Dual::constant);
    let u: Vec<f64> = (0..n).map(|i| elevator(i as f64 * DT, phase)).collect();
    let x = simulate(&th, [0.01, 0.0], &u);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut ar = vec![0.0; n + 3];
    for k in 1..n + 3 {
        ar[k] = 0.96 * ar[k - 1] + rng.sample::<f64, _>(StandardNormal);
    }
    let mut s: BTreeMap<Signal, Vec<f64>> = BTreeMap::new();
    for k in 0..n {
        let wa: f64 = rng.sample(StandardNormal);
        let wq: f64 = rng.sample(StandardNormal);
        s.entry(Signal::Alpha)
            .or_default()
            .push(x[k][0].v + 0.0006 * ar[k + 3] + 0.001 * wa);
        s.entry(Signal::Q)
            .or_default()
            .push(x[k][1].v + 0.0015 * ar[k] + 0.002 * wq);
        s.entry(Signal::Elevator).or_default().push(u[k]);
    }
    let mut m = Manoeuvre::new(name, (0..n).map(|i| i as f64 * DT).collect(), s).unwrap();
    m.signals.insert(Signal::Loaded, u);
    m
}

#[test]
fn colored_standard_errors_equal_the_direct_lag_sum() {
    let records = [record("a", 1500, 3, 0.0), record("b", 1100, 4, 0.7)];
    let spec = EstimationSpec::short_period(OutputKind::Alphadot);
    let opts = OutputErrorOptions {
        join_manoeuvres: false,
        ..Default::default()
    };
    let fit = output_error(&records, &spec, &opts).unwrap();
    assert!(fit.converged);
    assert_eq!(fit.states, ["alpha", "q"]);
    let index: Vec<usize> = NAMES
        .iter()
        .map(|n| {
            fit.estimates
                .parameters
                .iter()
                .position(|p| p.name == *n)
                .unwrap()
        })
        .collect();
    let theta: [Dual; 8] = std::array::from_fn(|a| {
        let mut d = Dual::constant(fit.estimates.parameters[index[a]].estimate);
        d.d[a] = 1.0;
        d
    });
    let lag = fit.estimates.equations[0].max_lag;
    assert!(lag > 60, "the lag sum should be long here, got {lag}");

    // Whitened residuals and sensitivities, sample-major: [sample][channel].
    let r = &fit.noise_covariance;
    let w = [1.0 / r[0][0].sqrt(), 1.0 / r[1][1].sqrt()];
    assert_eq!(r[0][1], 0.0, "the default R is diagonal");
    let mut eps: Vec<[f64; 2]> = Vec::new();
    let mut g: Vec<[[f64; 8]; 2]> = Vec::new();
    let mut segs = Vec::new();
    for (ri, m) in records.iter().enumerate() {
        let (a, q) = (&m.signals[&Signal::Alpha], &m.signals[&Signal::Q]);
        let x = simulate(&theta, [a[0], q[0]], &m.signals[&Signal::Elevator]);
        for (k, xk) in x.iter().enumerate() {
            for c in 0..2 {
                let sim = fit.simulated[ri][k][c];
                assert!(
                    (xk[c].v - sim).abs() <= 1e-12 * (1.0 + sim.abs()),
                    "record {ri}, sample {k}, state {c}: {} vs {sim}",
                    xk[c].v
                );
            }
            eps.push([(a[k] - xk[0].v) * w[0], (q[k] - xk[1].v) * w[1]]);
            g.push([0, 1].map(|c| xk[c].d.map(|v| v * w[c])));
        }
        segs.push(m.len());
    }
    let nt = eps.len() as f64;

    // The information matrix M = sum g' g, and the fit's Cramer-Rao covariance is its inverse.
    let info = Mat::<f64>::from_fn(8, 8, |a, b| {
        g.iter()
            .map(|gk| gk[0][a] * gk[0][b] + gk[1][a] * gk[1][b])
            .sum::<f64>()
    });
    let cov = Mat::<f64>::from_fn(8, 8, |a, b| fit.covariance[index[a]][index[b]]);
    let identity = &info * &cov;
    for a in 0..8 {
        for b in 0..8 {
            let want = if a == b { 1.0 } else { 0.0 };
            assert!(
                (identity[(a, b)] - want).abs() < 1e-8,
                "M cov [{a}][{b}] = {}",
                identity[(a, b)]
            );
        }
    }

    // Ree(l) within records, then the middle matrix over every pair |t - s| <= lag.
    let mut ree = vec![[[0.0f64; 2]; 2]; lag + 1];
    let mut start = 0;
    for &len in &segs {
        for (l, c) in ree.iter_mut().enumerate().take(len) {
            for t in start..start + len - l {
                for i in 0..2 {
                    for j in 0..2 {
                        c[i][j] += eps[t][i] * eps[t + l][j];
                    }
                }
            }
        }
        start += len;
    }
    ree.iter_mut().flatten().flatten().for_each(|v| *v /= nt);
    let asymmetry =
        (ree[5][0][1] - ree[5][1][0]).abs() / ree[5][0][1].abs().max(ree[5][1][0].abs());
    assert!(
        asymmetry > 0.1,
        "cross-covariance nearly symmetric: {asymmetry}"
    );
    let mut mid = Mat::<f64>::zeros(8, 8);
    let mut start = 0;
    for &len in &segs {
        for t in start..start + len {
            for s in t.saturating_sub(lag).max(start)..(t + lag + 1).min(start + len) {
                // Ree(s - t), Ree(-l) = Ree(l)'
                let k = |i: usize, j: usize| {
                    if s >= t {
                        ree[s - t][i][j]
                    } else {
                        ree[t - s][j][i]
                    }
                };
                for i in 0..2 {
                    for j in 0..2 {
                        let kij = k(i, j);
                        for a in 0..8 {
                            let ga = g[t][i][a] * kij;
                            for b in 0..8 {
                                mid[(a, b)] += ga * g[s][j][b];
                            }
                        }
                    }
                }
            }
        }
        start += len;
    }
    let cov_c = &cov * &mid * &cov;
    let mut worst = 0.0f64;
    for a in 0..8 {
        let p = &fit.estimates.parameters[index[a]];
        let direct = cov_c[(a, a)].sqrt();
        let rel = (p.std_error_colored - direct).abs() / direct;
        worst = worst.max(rel);
        assert!(
            rel < 1e-9,
            "{}: coloured standard error {} vs direct {direct} ({rel:e} relative)",
            p.name,
            p.std_error_colored
        );
        // The correction matters here: coloured noise inflates the standard errors.
        assert!(p.std_error_colored > 1.5 * p.std_error, "{}", p.name);
    }
    eprintln!("largest relative difference to the direct sum: {worst:e} (lag {lag})");
}
