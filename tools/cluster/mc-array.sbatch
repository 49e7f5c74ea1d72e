#!/usr/bin/env bash
# One shard of a towed-tma Monte Carlo study per task of a Slurm array job.
#
#   sbatch --array=0-99 tools/cluster/mc-array.sbatch --runs 1000000 --seed 7 --scenario my.toml
#
# Task T of K (SLURM_ARRAY_TASK_ID = T, counted from 0; SLURM_ARRAY_TASK_COUNT = K) runs
#   towed-tma mc --shard $((T+1))/K --out $MC_OUT/shard-$((T+1))-of-K ARGS...
# with ARGS this script's arguments (any flags of `towed-tma mc` but --shard and --out).
# The shards' union is the whole study; tools/cluster/mc-merge.sbatch merges them into what
# the unsharded study gives, bit for bit (tools/cluster/submit.sh submits both, the merge
# depending on the array). The array must be numbered from 0 (--array=0-(K-1)).
#
# Environment: MC_OUT (default mc-study) the study's directory; TOWED_TMA (default
# towed-tma on PATH) the binary; the task uses SLURM_CPUS_PER_TASK threads (default 1).
#SBATCH --job-name=towed-tma-mc
#SBATCH --cpus-per-task=1
#SBATCH --output=towed-tma-mc-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?not set: submit as an array job (sbatch --array=0-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?not set: submit as an array job (sbatch --array=0-N)}"
i=$((SLURM_ARRAY_TASK_ID + 1))
k=$SLURM_ARRAY_TASK_COUNT
out="${MC_OUT:-mc-study}/shard-$i-of-$k"
mkdir -p "${MC_OUT:-mc-study}"
exec "${TOWED_TMA:-towed-tma}" mc --shard "$i/$k" --out "$out" --quiet \
    --threads "${SLURM_CPUS_PER_TASK:-1}" "$@" >"$out.table.txt"
