//! A small campaign end to end: the built-in heavy-cargo dispersion cut to 32 runs, sampled,
//! both phases run on all cores, Parquet parts and manifest written to a temporary directory
//! (removed afterwards). A second case replaces the physics with a fixed row, which leaves the
//! sampling, channel and Parquet writer alone.
//!
//! Quick run: `cargo bench --bench campaign -- --warm-up-time 1 --measurement-time 10`.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use airdrop_mc::bench::{campaign_s, hardware_threads, FixedEngine};
use airdrop_mc::campaign::Physics;
use airdrop_mc::model::Model;
use airdrop_mc::run::{run, Workspace};
use airdrop_mc::scenario::Scenario;

fn bench(c: &mut Criterion) {
    let threads = hardware_threads();
    let mut g = c.benchmark_group("campaign");
    g.sample_size(10);
    const RUNS: u64 = 32;
    g.throughput(Throughput::Elements(RUNS));
    g.bench_function("heavy_cargo_32_runs", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                total += Duration::from_secs_f64(campaign_s(RUNS, threads, &Physics).unwrap());
            }
            total
        })
    });
    let row = run(
        &Model::build(&Scenario::heavy_cargo()).unwrap(),
        0,
        &mut Workspace::default(),
        None,
    );
    let fixed = FixedEngine(row);
    const ROWS: u64 = 4096;
    g.throughput(Throughput::Elements(ROWS));
    g.bench_function("fixed_row_4096_rows", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                total += Duration::from_secs_f64(campaign_s(ROWS, 1, &fixed).unwrap());
            }
            total
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
