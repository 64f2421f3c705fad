//! Regression test `campaign_tail_leaves_no_core_idle`: with rayon's default adaptive
//! splitting, the runner's jobs held tens of runs each near the end; a job cannot be split once
//! a worker has started it, so one core idled while the other finished its job (0.4-5.6 % of
//! the cores' time idle over six 2,000-run campaigns of the physics, up to 1.25 s of a core).
//! One run per job fixed it (0.2-0.3 % idle: the start and the closing scan).

mod campaign_common;

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::thread::ThreadId;
use std::time::{Duration, Instant};

use airdrop_mc::campaign::{run_campaign, Engine, Options};
use airdrop_mc::outcome::RunStatus;
use airdrop_mc::run::Workspace;
use airdrop_mc::scenario::Scenario;
use airdrop_mc::summary::Summary;
use campaign_common::*;

/// Each run sleeps 1-4 ms, chosen by its seed (uneven costs, like the physics), and records
/// when its worker thread finished it. Sleeping needs no CPU, so the schedule, not the
/// machine's load, decides when each worker runs out of runs.
struct Sleepy {
    last_finish: Mutex<HashMap<ThreadId, Instant>>,
    longest_ns: AtomicU64,
}

impl Engine for Sleepy {
    fn evaluate(&self, _s: &Scenario, seed: u64, _ws: &mut Workspace) -> Summary {
        let t0 = Instant::now();
        std::thread::sleep(Duration::from_micros(1000 + 500 * (seed % 7)));
        let end = Instant::now();
        self.longest_ns
            .fetch_max((end - t0).as_nanos() as u64, Ordering::Relaxed);
        self.last_finish
            .lock()
            .unwrap()
            .insert(std::thread::current().id(), end);
        Summary {
            status: RunStatus::Ok,
            ..Summary::default()
        }
    }
}

/// One 1,000-run campaign on 2 threads: (gap between the two workers' last finishes, longest
/// run), in seconds.
fn tail_gap_s(round: usize) -> (f64, f64) {
    let name = format!("balance-{round}");
    let spec = spec(&heavy_spec_text(&name, 1000, "random", 256));
    let dir = fresh_dir(&name);
    let mut o = Options::new(&dir);
    o.threads = Some(2);
    let e = Sleepy {
        last_finish: Mutex::new(HashMap::new()),
        longest_ns: AtomicU64::new(0),
    };
    run_campaign(&spec, &o, &e).unwrap_or_else(|err| panic!("{err}"));
    let finish = e.last_finish.into_inner().unwrap();
    assert_eq!(finish.len(), 2, "both workers ran");
    let (first, last) = (
        finish.values().min().unwrap(),
        finish.values().max().unwrap(),
    );
    let longest = e.longest_ns.load(Ordering::Relaxed) as f64 * 1e-9;
    ((*last - *first).as_secs_f64(), longest)
}

#[test]
fn campaign_tail_leaves_no_core_idle() {
    // With one run per job, a worker that finds nothing left to take leaves the other at most
    // one run from its end: the gap between the workers' last finishes is at most the longest
    // run. Twice that allows for the waking of a sleeping thread on a loaded machine (the new
    // runner stayed under 0.54 of the bound in 40 tries, with up to 4 CPU hogs on 2 cores).
    // Three campaigns, every one within the bound: the old splitting passed a single campaign
    // now and then (3 of 28 tries) and left gaps of many runs otherwise.
    for round in 0..3 {
        let (gap, longest) = tail_gap_s(round);
        assert!(
            gap <= 2.0 * longest,
            "campaign {round}: one worker finished {:.1} ms before the other (longest run \
             {:.1} ms): a core idled at the end while the other finished a job of several runs",
            gap * 1e3,
            longest * 1e3
        );
    }
}
