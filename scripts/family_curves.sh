#!/usr/bin/env bash
# Coverage against low-level steps per structured family (issue 14, docs/explore/curves/):
# oracle, nearest-frontier, frontier-tour, learned-frontier and the hierarchical explorer with the
# families ensemble (`/families`) on the same evaluation seeds (from 100000), on-change, a budget every episode
# finishes in. Usage: scripts/family_curves.sh [OUT_DIR] (default docs/explore/curves); needs a
# release build.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-docs/explore/curves}
B=target/release/frontier-nav
mkdir -p "$OUT"
EXPLORERS=oracle,nearest-frontier,frontier-tour,learned-frontier/families,hierarchical/families
# env, episodes, last step on the x axis
for spec in "MiniGrid-MultiRoom-N6-v0 100 90" "FrontierNav-Floorplan-32x32-v0 50 500" \
  "FrontierNav-Floorplan-64x64-v0 20 2000" "FrontierNav-Maze-31x31-v0 50 1100" \
  "FrontierNav-BraidMaze-31x31-v0 50 800"; do
  set -- $spec
  name=$(echo "$1" | sed -e 's/^FrontierNav-//' -e 's/^MiniGrid-//' -e 's/-v0$//')
  "$B" plot explore --explorers "$EXPLORERS" --env "$1" --episodes "$2" --seed 100000 \
    --budget 200000 --steps "$3" --size 960 600 --out "$OUT/$name.png" 2> "$OUT/$name.txt"
  tail -n 1 "$OUT/$name.txt"
done
