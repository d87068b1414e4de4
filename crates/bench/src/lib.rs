//! aeroid's criterion benchmarks, in `benches/` (one per stage: signals, closed loop,
//! estimation, output error, design, validation, the whole campaign). The library is empty;
//! run `cargo bench -p aeroid-bench --features bench [--bench NAME]`. Figures and their
//! commands are in docs/PERFORMANCE.md.
