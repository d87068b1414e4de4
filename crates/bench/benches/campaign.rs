//! The whole Table 1 campaign in process (load, trim, the airframe's validation responses, and
//! per case: flight test, identification, validation), one seed and ten; the stages have their
//! own benches beside this one (docs/PERFORMANCE.md).
use campaign::{load_campaign, run_plan, RunOptions, Silent};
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
                run_plan(&plan, &opts, &Silent).unwrap().0.cases.len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
