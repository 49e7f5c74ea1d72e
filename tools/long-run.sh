#!/usr/bin/env bash
# The long-run check (issue 16): RUNS Monte Carlo runs (default 100,000) of every shipped
# scenario (the embedded default and scenarios/*.toml) with every built-in tracker and every
# sensor model, one scenario at a time, in SHARDS shards run one after another (so the log
# shows the rate as it goes and an interrupted check says how far it got), merged with
# `towed-tma merge` into one study per scenario. Any failure other than counted track losses
# (an error exit, a panic, a NaN in the table) stops it with exit 1; filter runs that failed
# numerically are counted as lost tracks by the study itself and reported (runs_failed).
# A line-array scenario runs the same way (sharded and merged) with every tracker (all run
# on cones) and the four array-pose models.
# Usage: tools/long-run.sh BINARY OUTDIR [RUNS] [SHARDS] [SCENARIO...]
# (SCENARIO: `embedded` or a name under scenarios/ without .toml; default all of them.
# scenarios/paper.toml is the embedded default itself, so it is run once, as `embedded`.)
# (`nice -n 19 tools/long-run.sh target/release/towed-tma /tmp/long-run` on a shared machine;
# about 10 core-hours in all: README.md, "the long-run check", has the last pass.)
set -uo pipefail
BIN=$(realpath "${1:?towed-tma binary}"); OUT=${2:?output directory}
RUNS=${3:-100000}; SHARDS=${4:-10}
shift $(( $# < 4 ? $# : 4 ))
ONLY=" $* "
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FILTERS=$("$BIN" mc --help | sed -n 's/.*Filters, comma-separated (\([^)]*\)).*/\1/p' | tr -d ' ')
[ -n "$FILTERS" ] || { echo "cannot read the built-in tracker list from mc --help"; exit 1; }
mkdir -p "$OUT"
LOG="$OUT/long-run.log"
echo "$(date -u +%FT%TZ) start: $RUNS runs x filters $FILTERS, $SHARDS shards" | tee -a "$LOG"
for sc in embedded "$ROOT"/scenarios/*.toml; do
    name=$(basename "$sc" .toml)
    [ "$name" = paper ] && continue                       # the embedded default
    [ "$ONLY" = "  " ] || [[ "$ONLY" == *" $name "* ]] || continue
    arg=(); [ "$sc" = embedded ] || arg=(--scenario "$sc")
    dirs=()
    t0=$(date +%s)
    extra=()
    if [ "$sc" != embedded ] && grep -qE '^measurement *= *"line_array"' "$sc"; then
        extra=(--sensors ship,wake,cable,compass)        # a line-array study: every model
    fi
    for i in $(seq 1 "$SHARDS"); do
        d="$OUT/$name-shard-$i"; dirs+=("$d")
        if [ -f "$d/summary.csv" ]; then continue; fi   # resumable
        s=$(date +%s)
        if ! "$BIN" mc "${arg[@]}" --runs "$RUNS" --shard "$i/$SHARDS" --filters "$FILTERS" \
            "${extra[@]}" --threads 1 --quiet --out "$d" > "$d.txt" 2> "$d.err"; then
            echo "$(date -u +%FT%TZ) FAIL $name shard $i/$SHARDS (see $d.err)" | tee -a "$LOG"
            exit 1
        fi
        echo "$(date -u +%FT%TZ) $name shard $i/$SHARDS: $((RUNS / SHARDS)) runs in $(( $(date +%s) - s )) s" | tee -a "$LOG"
    done
    if ! "$BIN" merge "${dirs[@]}" --out "$OUT/$name" > "$OUT/$name.txt" 2> "$OUT/$name.err"; then
        echo "$(date -u +%FT%TZ) FAIL merging $name" | tee -a "$LOG"; exit 1
    fi
    if grep -qiE 'nan|inf' "$OUT/$name.txt" "$OUT/$name/summary.csv"; then
        echo "$(date -u +%FT%TZ) FAIL $name: NaN or inf in the table" | tee -a "$LOG"; exit 1
    fi
    failed=$(awk -F, 'NR == 1 { for (k = 1; k <= NF; k++) if ($k == "runs_failed") c = k; next }
        { s += $c } END { print s + 0 }' "$OUT/$name/summary.csv")
    echo "$(date -u +%FT%TZ) $name done: $RUNS runs in $(( $(date +%s) - t0 )) s, $failed numerically failed filter runs (counted as lost tracks) (table: $OUT/$name.txt)" | tee -a "$LOG"
done
echo "$(date -u +%FT%TZ) all scenarios done" | tee -a "$LOG"
