//! Does the line model's speed depend on what the other core runs? ns per node-step at 50
//! segments (the bench's quick measurement) while a second thread runs nothing, the scalar
//! reference computation, the line model itself, or random writes over 128 MiB, interleaved
//! round by round (docs/performance.md, "Line model: where the limit is").
//!
//! `cargo run --release --example line_neighbour_load -- [ROUNDS]` (default 10, ~1 s a round).
use airdrop_mc::bench::{deployed_chain, ns_per_node_step, reference_kernel, Effort};
use airdrop_mc::model::line::chain::Kernel;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Clone, Copy, PartialEq)]
enum Load {
    None,
    Scalar,
    Line,
    Memory,
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("ROUNDS is a count"))
        .unwrap_or(10);
    let e = Effort {
        quick: true,
        quartets: None,
    };
    let start = deployed_chain(50);
    let mut chain = start.clone();
    let mut memory = vec![0u64; 1 << 24];
    for r in 0..rounds {
        for (name, load) in [
            ("none", Load::None),
            ("scalar", Load::Scalar),
            ("line", Load::Line),
            ("memory", Load::Memory),
        ] {
            let stop = AtomicBool::new(false);
            let ns = std::thread::scope(|s| {
                if load != Load::None {
                    let (stop, chain, start, memory) = (&stop, &mut chain, &start, &mut memory);
                    s.spawn(move || {
                        let mut i = 0usize;
                        while !stop.load(Ordering::Relaxed) {
                            match load {
                                Load::Scalar => {
                                    std::hint::black_box(reference_kernel());
                                }
                                Load::Line => {
                                    chain.clone_from(start);
                                    for _ in 0..500 {
                                        std::hint::black_box(chain.step(None));
                                    }
                                }
                                _ => {
                                    // A linear congruential walk: every write misses the caches.
                                    for _ in 0..100_000 {
                                        i = i
                                            .wrapping_mul(6364136223846793005)
                                            .wrapping_add(1442695040888963407)
                                            & (memory.len() - 1);
                                        memory[i] = memory[i].wrapping_add(1);
                                    }
                                    std::hint::black_box(&memory);
                                }
                            }
                        }
                    });
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
                let ns = ns_per_node_step(50, Kernel::detect(), e);
                stop.store(true, Ordering::Relaxed);
                ns
            });
            print!("{name} {ns:5.1} ns   ");
        }
        println!("(round {r})");
    }
}
