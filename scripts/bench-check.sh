#!/usr/bin/env bash
# CI throughput check: run the quick bench and fail only on a gross regression,
# i.e. a figure over 2x slower than benches/baseline.json, both measured in units of the fixed
# reference computation timed in the same run (the machine is shared and noisy).
# Usage: scripts/bench-check.sh   (from anywhere; builds the release binary if needed)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin airdrop
out="${BENCH_OUT:-target/bench-quick.json}"
./target/release/airdrop bench --quick --json --check benches/baseline.json | tee "$out"
