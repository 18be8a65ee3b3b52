#!/usr/bin/env bash
# How exploration cost grows with the map (docs/explore/scaling.md): nearest-frontier (on-change)
# and the oracle on procedural floorplans from 32x32 to 512x512, every episode to full coverage.
# Usage: scripts/scaling_study.sh [OUT_DIR]   (default: target/scaling); needs a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/scaling}
B=target/release/frontier-nav
mkdir -p "$OUT"
for spec in "32 40" "64 20" "128 10" "256 4" "512 2"; do
  set -- $spec
  for ex in nearest-frontier oracle; do
    # The oracle grows as area^2: 40 s per 128x128 episode, so it stops there.
    [ "$ex" = oracle ] && [ "$1" -gt 128 ] && continue
    TIMEFORMAT=%R   # wall seconds, into $OUT/N.E.time
    { time "$B" explore --explorer "$ex" --env "FrontierNav-Floorplan-$1x$1-v0" --episodes "$2" \
      --seed 100000 --budget 1000000 --json > "$OUT/$1.$ex.json" 2> "$OUT/$1.$ex.err"; } \
      2> "$OUT/$1.$ex.time"
  done
done
echo "wrote $OUT"
