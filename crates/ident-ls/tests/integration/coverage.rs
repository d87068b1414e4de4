//! Monte Carlo: coverage of the 95 % intervals with white and AR(1) residuals.

use faer::Mat;
use ident_ls::least_squares;
use rand::rngs::Xoshiro256PlusPlus;
use rand::RngExt;
use rand::SeedableRng;
use rand_distr::StandardNormal;

const RUNS: usize = 400;
/// Samples per run. (At N = 300, about 50 effective samples with these AR(1) processes, the
/// coloured intervals cover about 91 %: the residual autocorrelation estimate is biased low
/// in short records.)
const N: usize = 800;

/// Returns (ordinary coverage, coloured coverage) of the slope's 95 % interval.
fn coverage(phi_noise: f64, seed: u64) -> (f64, f64) {
    let phi_noise: f64 = phi_noise;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let phi_x: f64 = 0.9;
    let (theta_x, theta_0) = (2.0, 0.5);
    let names = vec!["x".to_string(), "bias".to_string()];
    let (mut hit_o, mut hit_c) = (0usize, 0usize);
    let mut x = vec![0.0; N];
    let mut e = vec![0.0; N];
    for _ in 0..RUNS {
        let mut xs: f64 = rng.sample::<f64, _>(StandardNormal) / (1.0 - phi_x * phi_x).sqrt();
        let mut es: f64 =
            rng.sample::<f64, _>(StandardNormal) / (1.0 - phi_noise * phi_noise).sqrt();
        for i in 0..N {
            x[i] = xs;
            e[i] = es;
            xs = phi_x * xs + rng.sample::<f64, _>(StandardNormal);
            es = phi_noise * es + rng.sample::<f64, _>(StandardNormal);
        }
        let h = Mat::<f64>::from_fn(N, 2, |i, j| if j == 0 { x[i] } else { 1.0 });
        let z: Vec<f64> = (0..N)
            .map(|i| theta_x * x[i] + theta_0 + 0.3 * e[i])
            .collect();
        let sol = least_squares(h.as_ref(), &z, &names).unwrap();
        let err = (sol.theta[0] - theta_x).abs();
        if err <= 1.96 * sol.std_error[0] {
            hit_o += 1;
        }
        if err <= 1.96 * sol.std_error_colored[0] {
            hit_c += 1;
        }
    }
    (hit_o as f64 / RUNS as f64, hit_c as f64 / RUNS as f64)
}

#[test]
fn coloured_intervals_cover_white_and_ar1() {
    let (o_white, c_white) = coverage(0.0, 11);
    let (o_ar, c_ar) = coverage(0.8, 12);
    eprintln!("white: ordinary {o_white:.3} coloured {c_white:.3}; AR(1) 0.8: ordinary {o_ar:.3} coloured {c_ar:.3}");
    assert!(
        (0.90..=0.98).contains(&o_white),
        "ordinary, white: {o_white}"
    );
    assert!(
        (0.90..=0.98).contains(&c_white),
        "coloured, white: {c_white}"
    );
    assert!((0.90..=0.98).contains(&c_ar), "coloured, AR(1): {c_ar}");
    assert!(o_ar < 0.85, "ordinary should under-cover on AR(1): {o_ar}");
}
