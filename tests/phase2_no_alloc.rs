//! The phase-2 stepping loop allocates nothing: a counting global allocator sees zero
//! allocations between the first and the last step (releases, line stretch, bow ratio, peaks
//! and the final sampling included), on both shipped scenarios.

mod phase2_common;
use phase2_common::*;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use airdrop_mc::model::line::{LineWorkspace, Progress};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::scenario::Scenario;

struct Counting;

// Only the thread that runs the test counts (the test harness's own threads may allocate).
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

fn counting() -> bool {
    COUNTING.with(|c| c.get())
}
fn set_counting(on: bool) {
    COUNTING.with(|c| c.set(on));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Steps taken and allocations counted from the first step to `finish`.
fn count(s: &Scenario, wind: &WindField, ws: &mut LineWorkspace) -> (u64, usize) {
    let (env, m) = build(s);
    let h = heavy_handover(s, &env);
    let start = match s.deployment.mode {
        airdrop_mc::scenario::DeploymentMode::Free => None,
        _ => Some(&h),
    };
    ws.begin(&m, &env, wind, start).unwrap();
    ALLOCATIONS.store(0, Ordering::SeqCst);
    set_counting(true);
    let mut steps = 0u64;
    while ws.step(None) == Progress::Running {
        steps += 1;
    }
    ws.finish(None);
    set_counting(false);
    assert!(
        ws.is_stretched(),
        "the run must cover release and line stretch"
    );
    (steps, ALLOCATIONS.load(Ordering::SeqCst))
}

// One test function: the counter is global, so the cases must not run in parallel.
#[test]
fn stepping_allocates_nothing() {
    let mut ws = LineWorkspace::default();
    // The counter works (a test that cannot fail is a defect).
    set_counting(true);
    let v: Vec<u8> = Vec::with_capacity(16);
    set_counting(false);
    drop(v);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) >= 1);

    let missile = Scenario::missile_line_sail();
    let (steps, allocs) = count(&missile, &WindField::calm(), &mut ws);
    println!("missile: {steps} steps, {allocs} allocations");
    assert!(steps > 1000);
    assert_eq!(allocs, 0);

    // Heavy cargo with a gust and the random wind on (wind evaluated per node per stage).
    let heavy = Scenario::heavy_cargo();
    let wind = WindField::new(10.0, 30.0, 1200.0, 1.0, 0.5, 7);
    let (steps, allocs) = count(&heavy, &wind, &mut ws);
    println!("heavy cargo: {steps} steps, {allocs} allocations");
    assert!(steps > 1000);
    assert_eq!(allocs, 0);
}

/// Fixed workload for `perf stat` (cycles per node-step, insensitive to the machine's load):
/// 20000 RK4 steps of a fully deployed 50-segment missile chain.
#[test]
#[ignore]
fn perf_probe() {
    let mut s = Scenario::missile_line_sail();
    let n: u32 = std::env::var("SEGS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(50);
    s.line.segments = (n * 29).div_ceil(50);
    s.canopy.segments = n - s.line.segments;
    s.solver.reduce_line_dt = true;
    if std::env::var("NOAERO").is_ok() {
        s.line.drag_model = airdrop_mc::scenario::LineDragModel::Constant;
        s.line.normal_drag_coefficient = Some(0.0);
        s.line.tangential_drag_coefficient = Some(0.0);
    }
    let (env, m) = build(&s);
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), None).unwrap();
    while !ws.is_stretched() {
        ws.step(None);
    }
    let start = ws.clone();
    // CPU time of this thread (ns on the CPU), so a loaded machine does not inflate it.
    let cpu = || -> f64 {
        let t = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
        t.split_whitespace()
            .next()
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    };
    let c0 = cpu();
    let t0 = std::time::Instant::now();
    let mut best = f64::INFINITY;
    for _ in 0..40 {
        ws.clone_from(&start);
        let w0 = std::time::Instant::now();
        for _ in 0..500 {
            std::hint::black_box(ws.step(None));
        }
        best = best.min(w0.elapsed().as_secs_f64());
    }
    let per = t0.elapsed().as_secs_f64() / 20000.0 / ws.node_count() as f64;
    let per_cpu = (cpu() - c0) / 20000.0 / ws.node_count() as f64;
    println!(
        "wall: {:.1} ns, cpu: {per_cpu:.1} ns, best 500-step chunk: {:.1} ns per node-step ({} nodes)",
        per * 1e9,
        best / 500.0 / ws.node_count() as f64 * 1e9,
        ws.node_count()
    );
}
