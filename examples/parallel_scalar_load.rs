//! A scalar-load reference for the parallel speedup (docs/performance.md, "Parallel speedup"):
//! ABBA quartets of the
//! 2,000-run heavy-cargo campaign with the real physics, each next to a quartet of the same
//! campaign whose engine burns a fixed scalar load of about one run's cost (the bench's reference
//! computation) and returns a fixed row. What the scalar load reaches is the runner and the host;
//! the physics, whose line model the host's slow state hits far harder, spreads more around it.
//!
//! `cargo run --release --example parallel_scalar_load -- [ROUNDS]` (default 5, ~90 s a round).
use airdrop_mc::bench::{measure_parallel, reference_kernel};
use airdrop_mc::campaign::{Engine, Physics};
use airdrop_mc::model::Model;
use airdrop_mc::run::{self, Workspace};
use airdrop_mc::scenario::Scenario;
use airdrop_mc::summary::Summary;

struct Spin(Summary, usize);
impl Engine for Spin {
    fn evaluate(&self, _s: &Scenario, _seed: u64, _ws: &mut Workspace) -> Summary {
        for _ in 0..self.1 {
            std::hint::black_box(reference_kernel());
        }
        self.0.clone()
    }
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(5);
    let model = Model::build(&Scenario::heavy_cargo()).unwrap();
    let row = run::run(&model, 0, &mut Workspace::default(), None);
    // 36 reference computations of ~0.2 ms: about one dispersion run (7.2 ms of CPU).
    let spin = Spin(row, 36);
    let (mut p, mut s) = (vec![], vec![]);
    for _ in 0..rounds {
        let a = measure_parallel(2000, 1, &Physics).unwrap();
        let b = measure_parallel(2000, 1, &spin).unwrap();
        println!(
            "physics {:.3} (wr {:.3} ut {:.3}, 1-thread {:.1} s)   spin {:.3} (wr {:.3} ut {:.3}, 1-thread {:.1} s)",
            a.speedup(), a.work_ratio(), a.utilization(), a.quartets[0].one_s[0],
            b.speedup(), b.work_ratio(), b.utilization(), b.quartets[0].one_s[0]
        );
        p.push(a.speedup());
        s.push(b.speedup());
    }
    println!(
        "median physics {:.3} spin {:.3}",
        airdrop_mc::bench::median(&p),
        airdrop_mc::bench::median(&s)
    );
}
