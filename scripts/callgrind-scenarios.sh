#!/usr/bin/env bash
# Instruction counts (callgrind "Collected", i.e. Ir) of one `airdrop simulate --json` run of each
# shipped scenario, printed as a Markdown table (the whole process, and the run's two phases);
# with a second build, beside it and as a ratio.
#
# Usage: scripts/callgrind-scenarios.sh [BEFORE]
#   BEFORE: an airdrop binary, or a git commit of this repository (built in a worktree under
#   $TMPDIR with its own target directory, release profile). Without it, one column each.
# The "after" binary is this tree's target/release/airdrop (built if needed), or $AFTER. Both
# read the scenario files of this tree. Needs valgrind. Scratch files (the callgrind profiles,
# for callgrind_annotate) go to $TMPDIR (default /tmp). About a minute a binary.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp="${TMPDIR:-/tmp}"
command -v valgrind >/dev/null || { echo "valgrind not found (Debian: apt-get install valgrind)" >&2; exit 2; }

# AFTER=BINARY measures that binary instead of building this tree's.
after="${AFTER:-}"
if [ -z "$after" ]; then
    cargo build --release --quiet --bin airdrop
    after="$PWD/target/release/airdrop"
fi

before=""
if [ $# -ge 1 ]; then
    if [ -x "$1" ] && [ -f "$1" ]; then
        before="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
    else
        commit="$(git rev-parse --short "$1^{commit}")"
        wt="$tmp/airdrop-callgrind-$commit"
        [ -d "$wt" ] || git worktree add --detach --quiet "$wt" "$commit"
        (cd "$wt" && CARGO_TARGET_DIR="$wt-target" cargo build --release --quiet --bin airdrop)
        before="$wt-target/release/airdrop"
    fi
fi

# name | scenario file | --set arguments | seed. The windy case is the default campaign's kind
# of wind (gust on its plateau, a cross direction, random wind).
cases=(
    "heavy-cargo|campaigns/heavy-cargo.toml||0"
    "heavy-cargo K=2.5|campaigns/heavy-cargo.toml|extraction.traction_ratio=2.5|0"
    "heavy-cargo windy K=0.6|campaigns/heavy-cargo.toml|extraction.traction_ratio=0.6 wind.gust_max_mps=6 wind.gust_band_top_m=1200 wind.gust_direction_deg=40 wind.random_max_mps=0.8|7"
    "missile-line-sail|campaigns/missile-line-sail.toml||0"
)

# Both binaries run from copies with names of one length, in an empty environment: the heap's
# layout follows the sizes of the arguments and environment, and the copy loops' counts follow
# the layout (a few 1e-3 of a run between shells otherwise).
bins="$tmp/airdrop-cg-bin"
mkdir -p "$bins"
cp "$after" "$bins/a"
[ -z "$before" ] || cp "$before" "$bins/b"

# "process run" Ir of one run of binary $1 (a or b) on case $2: the whole process, and
# run::run_phases inclusive (both phases, without the start, the scenario file, the command
# line and the printing).
ir() {
    local bin="$1" case="$2"
    local name file sets seed args=()
    IFS='|' read -r name file sets seed <<<"$case"
    for s in $sets; do args+=(--set "$s"); done
    local base="$tmp/airdrop-cg-$bin-${name//[^A-Za-z0-9.=]/_}"
    env -i PATH=/usr/bin:/bin valgrind --tool=callgrind --callgrind-out-file="$base.cg" \
        "$bins/$bin" simulate "$file" "${args[@]}" --seed "$seed" --json >"$base.json" 2>"$base.err"
    local total run
    total="$(awk '/Collected :/ { print $NF }' "$base.err")"
    run="$(callgrind_annotate --inclusive=yes "$base.cg" 2>/dev/null |
        awk '/airdrop_mc::run::run_phases / { gsub(",", "", $1); print $1; exit }')"
    echo "$total ${run:-0}"
}

ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.4f", a / b }'; }

echo "CPU: $(lscpu | awk -F: '/Model name/ { gsub(/^ +/, "", $2); print $2; exit }')"
echo
if [ -n "$before" ]; then
    echo "| scenario | process, before | process, after | after / before | run, before | run, after | after / before |"
    echo "|---|---:|---:|---:|---:|---:|---:|"
else
    echo "| scenario | process | run |"
    echo "|---|---:|---:|"
fi
for c in "${cases[@]}"; do
    name="${c%%|*}"
    read -r a ar <<<"$(ir a "$c")"
    if [ -n "$before" ]; then
        read -r b br <<<"$(ir b "$c")"
        printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$name" "$b" "$a" "$(ratio "$a" "$b")" \
            "$br" "$ar" "$(ratio "$ar" "$br")"
    else
        printf '| %s | %s | %s |\n' "$name" "$a" "$ar"
    fi
done
