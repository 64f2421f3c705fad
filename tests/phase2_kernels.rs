//! The line model's two compiled copies (generic x86-64, and AVX2 + FMA chosen at run time)
//! give bit-identical runs: the kernel choice changes the speed, never a result (a campaign
//! split over machines with and without AVX2 must not depend on where each shard ran).

use airdrop_mc::model::line::chain::Kernel;
use airdrop_mc::model::Model;
use airdrop_mc::outcome::RunStatus;
use airdrop_mc::run::{self, Workspace};
use airdrop_mc::scenario::{paths, Scenario};

#[test]
fn generic_and_simd_kernels_give_bit_identical_runs() {
    let auto = Kernel::detect();
    println!("kernel on this CPU: {auto:?}");
    if auto == Kernel::Generic {
        // Nothing to compare on a CPU without AVX2 + FMA (or another target).
        return;
    }
    // The reference runs, and heavy cargo in a gust and the random wind (the wind evaluated per
    // node and stage).
    let mut windy = Scenario::heavy_cargo();
    for (path, v) in [("wind.gust_max_mps", 8.0), ("wind.random_max_mps", 1.0)] {
        windy = paths::set_f64(&windy, path, v).unwrap();
    }
    for s in [
        Scenario::heavy_cargo(),
        windy,
        Scenario::missile_line_sail(),
    ] {
        let model = Model::build(&s).expect("reference scenario builds");
        let mut generic_ws = Workspace::default();
        assert!(generic_ws.line.set_kernel(Kernel::Generic));
        let mut ws = Workspace::default();
        assert_eq!(ws.line.kernel(), auto);
        for seed in 0..4 {
            let generic = run::run(&model, seed, &mut generic_ws, None);
            assert_eq!(generic_ws.line.kernel(), Kernel::Generic);
            let simd = run::run(&model, seed, &mut ws, None);
            assert_eq!(ws.line.kernel(), auto);
            // Every field, floats compared by their bits (Debug prints them exactly).
            assert_eq!(
                format!("{generic:?}"),
                format!("{simd:?}"),
                "{} seed {seed}",
                s.name
            );
            assert_eq!(simd.status, RunStatus::Ok, "{} seed {seed}", s.name);
        }
    }
}

/// The line model's bench state (50 segments, just after line stretch) stepped 2000 times, for
/// instruction counts under callgrind (docs/performance.md):
/// `valgrind --tool=callgrind --toggle-collect='*LineWorkspace*step*' <test binary> --ignored line_step_workload`.
#[test]
#[ignore]
fn line_step_workload() {
    let mut ws = airdrop_mc::bench::deployed_chain(50);
    // LINE_STEPS: how many steps (default 2000); two counts differ by the steps alone.
    let steps: usize = std::env::var("LINE_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    for _ in 0..steps {
        std::hint::black_box(ws.step(None));
    }
    println!("{} nodes", ws.node_count());
}
