#!/usr/bin/env bash
# The merge of a towed-tma study's shards (tools/cluster/mc-array.sbatch) into the study
# the unsharded run gives, bit for bit: $MC_OUT/shard-I-of-K for I = 1..K into
# $MC_OUT/merged (its table in $MC_OUT/merged.table.txt). Submit it depending on the array
# (tools/cluster/submit.sh does): sbatch --dependency=afterok:ARRAY_JOB_ID ...
#
# Environment: MC_SHARDS (required) the number of shards K; MC_OUT (default mc-study);
# TOWED_TMA (default towed-tma on PATH).
#SBATCH --job-name=towed-tma-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=towed-tma-merge-%j.log
set -euo pipefail
: "${MC_SHARDS:?not set: the number of shards to merge}"
dir="${MC_OUT:-mc-study}"
shards=()
for ((i = 1; i <= MC_SHARDS; i++)); do
    shards+=("$dir/shard-$i-of-$MC_SHARDS")
done
exec "${TOWED_TMA:-towed-tma}" merge "${shards[@]}" --out "$dir/merged" >"$dir/merged.table.txt"
