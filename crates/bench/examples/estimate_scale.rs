//! One `ident_ls::estimate` of the estimation benches' record of N samples (qdot
//! differentiated), for instruction counts by record length (docs/PERFORMANCE.md):
//!
//! ```text
//! cargo build --release -p aeroid-bench --example estimate_scale
//! valgrind --tool=callgrind --toggle-collect='ident_ls::model::estimate' \
//!     target/release/examples/estimate_scale 100000
//! ```
//!
//! It prints the wall time of each call too (a rough figure; criterion's group
//! `estimate_scale` is the measurement). A second argument repeats the call that many times
//! (the first call of a process also pays for FFT plans and fresh pages).

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(100_000);
    let repeats: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1).max(1);
    let m = [aeroid_bench::record(n, false)];
    let spec = aeroid_bench::spec();
    for _ in 0..repeats {
        let t0 = std::time::Instant::now();
        let est = ident_ls::estimate(&m, &spec).expect("estimate");
        let s = t0.elapsed().as_secs_f64();
        let lags: Vec<usize> = est.equations.iter().map(|e| e.max_lag).collect();
        println!(
            "{n} samples: {:.3} s, {:.0} ns per sample, coloured-residual lags {lags:?}",
            s,
            s * 1e9 / n as f64
        );
    }
}
