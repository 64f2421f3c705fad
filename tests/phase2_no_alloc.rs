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
    assert!(ws.is_stretched(), "the run must cover release and line stretch");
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
