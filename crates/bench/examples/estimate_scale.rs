//! One `ident_ls::estimate` of the estimation benches' record of N samples (qdot
//! differentiated), for instruction counts by record length (docs/PERFORMANCE.md):
//!
//! ```text
//! cargo build --release -p aeroid-bench --example estimate_scale
//! valgrind --tool=callgrind --toggle-collect='ident_ls::model::estimate' \
//!     target/release/examples/estimate_scale 100000
//! ```
//!
//! It prints the wall time of that one call too (a rough figure; criterion's group
//! `estimate_scale` is the measurement).

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let m = [aeroid_bench::record(n, false)];
    let spec = aeroid_bench::spec();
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
