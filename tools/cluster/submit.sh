#!/usr/bin/env bash
# Submits a towed-tma study to Slurm as K array tasks and a merge that runs when all of
# them have succeeded:
#
#   tools/cluster/submit.sh K [mc flags...]
#   tools/cluster/submit.sh 100 --runs 1000000 --seed 7 --scenario my.toml
#
# prints the two job ids (array, merge). MC_OUT (default mc-study) is the study's
# directory: shards in MC_OUT/shard-I-of-K, the merged study in MC_OUT/merged. Extra sbatch
# options (partition, account, time) go in SBATCH_ARGS, e.g. SBATCH_ARGS="-p short -t 1:00:00".
set -euo pipefail
if [[ $# -lt 1 || ! $1 =~ ^[1-9][0-9]*$ ]]; then
    echo "usage: $0 K [towed-tma mc flags...]  (K >= 1 shards)" >&2
    exit 2
fi
k=$1
shift
here="$(cd "$(dirname "$0")" && pwd)"
export MC_OUT="${MC_OUT:-mc-study}"
mkdir -p "$MC_OUT"
# shellcheck disable=SC2086  # SBATCH_ARGS is a list of options
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((k - 1)) --export=ALL \
    "$here/mc-array.sbatch" "$@")
array=${array%%;*} # --parsable prints "jobid" or "jobid;cluster"
# shellcheck disable=SC2086
merge=$(MC_SHARDS=$k sbatch --parsable ${SBATCH_ARGS:-} --dependency=afterok:"$array" \
    --export=ALL,MC_SHARDS="$k" "$here/mc-merge.sbatch")
merge=${merge%%;*}
echo "$array $merge"
