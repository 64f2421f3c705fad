#!/usr/bin/env bash
# End-to-end test against a real Slurm: start a single-node cluster under a temporary directory,
# submit the shipped campaign.sbatch as a 4-task array on a small campaign, wait, and check that
# the merged result equals a single-process run of the same campaign. Stops the daemons it
# started, by their pids, whatever happens.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
airdrop=${AIRDROP:-$repo/target/release/airdrop}
campaign=${1:-$repo/tests/fixtures/slurm-smoke.toml}

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "installing slurm-wlm and munge from Debian"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi

work=$(mktemp -d /tmp/airdrop-slurm.XXXXXX)
cleanup() { "$here/local-cluster.sh" stop "$work/cluster" || true; }
trap cleanup EXIT
eval "$("$here/local-cluster.sh" start "$work/cluster")"

out="$work/out"
start=$(date +%s)
AIRDROP="$airdrop" sbatch --wait --array=0-3 --chdir="$work" \
  "$repo/scripts/slurm/campaign.sbatch" "$campaign" "$out" >/dev/null
# The dependent check job starts when the array has ended; wait for it.
for _ in $(seq 1 120); do
  [ -z "$(squeue -h -n airdrop-check 2>/dev/null)" ] && [ -s "$out.status.txt" ] && break
  sleep 0.5
done
echo "slurm array + check finished in $(( $(date +%s) - start )) s; the check job said:"
sed 's/^/  | /' "$out.status.txt"
grep -q "complete: yes" "$out.status.txt"

"$airdrop" merge "$out" --out "$work/slurm.parquet"
"$airdrop" run "$campaign" --out "$work/single" --quiet
"$airdrop" merge "$work/single" --out "$work/single.parquet"
a=$("$airdrop" status "$work/slurm.parquet" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["content_sha256"])')
b=$("$airdrop" status "$work/single.parquet" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["content_sha256"])')
if [ "$a" != "$b" ]; then
  echo "FAIL: the Slurm campaign differs from a single-process run ($a vs $b)" >&2
  exit 1
fi
echo "slurm: 4-task array result identical to a single-process run (content sha256 $a)"
