#!/usr/bin/env bash
# Regenerates the README pictures of the default (seed-paper) scenario:
#   docs/engagement.svg            always
#   docs/study.svg                 when given the output directory of an `mc` run of it
# Usage: tools/pictures.sh [MC_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs
cargo run --release --quiet -- plot engagement --filter ukf --sensor ship,cable --out docs/engagement.svg
if [[ $# -ge 1 ]]; then
    cargo run --release --quiet -- plot study "$1" --out docs/study.svg
fi
