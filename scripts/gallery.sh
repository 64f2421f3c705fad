#!/usr/bin/env bash
# Regenerate docs/plots/: every chart kind, drawn from real engine runs (the default campaign
# cut to 300 runs, the traction sweep with its traces, the missile dispersion, and one traced
# run of each shipped scenario). Run from anywhere; takes under a minute on 2 cores.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cd "$repo"
cargo build --release --quiet --bin airdrop
bin="$repo/target/release/airdrop"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp campaigns/*.toml "$work/"
cd "$work"
sed -i 's/^runs = 3700$/runs = 300/' heavy-cargo-dispersion.toml
"$bin" run heavy-cargo-dispersion.toml --out hc300 --quiet
"$bin" run traction-sweep.toml --out sweep --quiet
"$bin" run missile-line-sail-dispersion.toml --out ms --quiet
"$bin" simulate --set extraction.traction_ratio=1.5 --trace hc.parquet --trace-every 5 > /dev/null
"$bin" simulate missile-line-sail.toml --trace ms.parquet --trace-every 20 > /dev/null
out="$repo/docs/plots"
rm -rf "$out"
mkdir -p "$out"
# One chart per kind; the campaign charts from the default campaign unless a kind needs
# another input (line sail happens in the missile campaign, sweeps need traces).
"$bin" plot hc.parquet --out "$work/p/hc" > /dev/null
"$bin" plot ms.parquet --out "$work/p/msrun" > /dev/null
"$bin" plot hc300 --out "$work/p/hc300" > /dev/null 2>&1
"$bin" plot ms --out "$work/p/ms" > /dev/null 2>&1
"$bin" plot sweep --out "$work/p/sweep" > /dev/null 2>&1
cp "$work"/p/hc/{bay,pitch,phase_plane}.png "$out/"
cp "$work"/p/msrun/{line_shapes,line_tension,overload}.png "$out/"
cp "$work"/p/hc300/{hist_max_pitch_deg,cdf_max_pitch_deg,scatter_max_pitch_deg_vs_extraction_traction_ratio,scatter_matrix,status_sequences}.png "$out/"
cp "$work"/p/ms/{line_sail_vs_payload_angle_of_attack_deg,outcome_map_line_sail,cdf_line_sail_index}.png "$out/"
cp "$work"/p/sweep/{sweep_pitch,sweep_phase_plane,sweep_cg}.png "$out/"
# The README's report screenshot (needs chromium; scripts/report-check.sh installs it).
bash "$repo/scripts/report-check.sh" "$repo/docs/report.png"
ls "$out"
