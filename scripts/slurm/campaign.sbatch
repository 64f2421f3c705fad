#!/bin/bash
# A campaign as a Slurm job array: each array task runs one shard into the shared directory OUT;
# the first task to start also submits a dependent job that checks completeness when every task
# has ended (`airdrop status`, which lists missing and failed run_ids and prints the summary).
#
#   sbatch --array=0-7 scripts/slurm/campaign.sbatch CAMPAIGN.toml OUT
#
# `--shard env` takes the shard index and count from SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT,
# so the job line is one `airdrop run`. A shard that died is rerun on its own with the same array index:
#   sbatch --array=3 scripts/slurm/campaign.sbatch CAMPAIGN.toml OUT   (it resumes)
# Set AIRDROP to the binary's path if it is not on PATH.
#SBATCH --job-name=airdrop-campaign
#SBATCH --cpus-per-task=1
#SBATCH --output=airdrop-%A_%a.out
set -euo pipefail
campaign=${1:?usage: sbatch --array=0-N scripts/slurm/campaign.sbatch CAMPAIGN.toml OUT}
out=${2:?usage: sbatch --array=0-N scripts/slurm/campaign.sbatch CAMPAIGN.toml OUT}
airdrop=${AIRDROP:-airdrop}

if [ "${SLURM_ARRAY_TASK_ID}" = "${SLURM_ARRAY_TASK_MIN:-0}" ] && [ -z "${AIRDROP_NO_CHECK:-}" ]; then
  sbatch --parsable --job-name=airdrop-check --dependency="afterany:${SLURM_ARRAY_JOB_ID}" \
    --output="${out%/}.status.txt" --export=ALL \
    --wrap="'$airdrop' status '$out'" >/dev/null
fi

# --resume: a rerun of a dead shard finishes it; a fresh shard starts empty either way.
exec "$airdrop" run "$campaign" --out "$out" --shard env --threads "${SLURM_CPUS_PER_TASK:-1}" --resume --quiet
