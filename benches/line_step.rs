//! One phase-2 RK4 step (four derivative evaluations, the release check and the bookkeeping)
//! of a fully deployed missile chain with N = 20, 50, 100, 200 segments (lines and canopy in
//! the scenario's 40 : 29 proportion), Webster drag on every node. Throughput is in nodes
//! (N + 3), so criterion's elements/s inverts to ns per node per RK4 step.
//!
//! Quick run: `cargo bench --bench line_step -- --warm-up-time 1 --measurement-time 3`.

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use airdrop_mc::model::line::{LineModel, LineWorkspace, Progress};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::model::EnvModel;
use airdrop_mc::scenario::Scenario;

/// A workspace just after line stretch (every node out, snatch under way).
fn deployed(n_seg: u32) -> LineWorkspace {
    let mut s = Scenario::missile_line_sail();
    let line = ((n_seg as f64) * 40.0 / 69.0).round().max(1.0) as u32;
    s.line.segments = line;
    s.canopy.segments = n_seg - line;
    s.solver.reduce_line_dt = true;
    let env = EnvModel::build(&s).unwrap();
    let m = LineModel::build(&s, &env).unwrap();
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), None).unwrap();
    while !ws.is_stretched() {
        assert_eq!(ws.step(None), Progress::Running);
    }
    ws
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("line_rk4_step");
    for n_seg in [20u32, 50, 100, 200] {
        let start = deployed(n_seg);
        g.throughput(Throughput::Elements(start.node_count() as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n_seg), &start, |b, start| {
            let mut ws = start.clone();
            b.iter_custom(|iters| {
                // Chunks of at most 500 steps from the same state (0.1 s of flight), the
                // restore outside the timing (clone_from reuses the buffers).
                let mut total = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    let chunk = left.min(500);
                    ws.clone_from(start);
                    let t0 = Instant::now();
                    for _ in 0..chunk {
                        std::hint::black_box(ws.step(None));
                    }
                    total += t0.elapsed();
                    left -= chunk;
                }
                total
            });
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
