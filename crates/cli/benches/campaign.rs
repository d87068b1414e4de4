//! The whole Table 1 campaign in process (load, trim, the airframe's validation responses, and
//! per case: flight test, identification, validation), one seed and ten; the stages have their
//! own benches in the library crates (docs/PERFORMANCE.md).
use aeroid::campaign::load_campaign;
use aeroid::runcmd::{run_plan, RunOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/campaigns/table1.toml");
    let mut g = c.benchmark_group("table1_campaign");
    g.sample_size(20);
    for seeds in [1, 10] {
        let opts = RunOptions {
            seeds,
            ..RunOptions::default()
        };
        g.bench_function(format!("load_and_run_{seeds}_seeds"), |b| {
            b.iter(|| {
                let plan = load_campaign(&path).unwrap();
                run_plan(&plan, &opts).unwrap().0.cases.len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
