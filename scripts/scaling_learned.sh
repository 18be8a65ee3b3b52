#!/usr/bin/env bash
# The scaling study's learned explorers (docs/explore/scaling.md): learned-frontier and
# hierarchical (shipped weights, on-change) on procedural floorplans, every episode to full
# coverage, with wall time and peak memory (GNU time), from 32x32 to 512x512 (nearest-frontier
# too). Usage: scripts/scaling_learned.sh [OUT_DIR] (default target/scaling); needs a release
# build. Prints the markdown rows; `frontier-nav plot scaling OUT_DIR` draws them
# (docs/explore/scaling.png). The 512x512 rows take about 20 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/scaling}
B=target/release/frontier-nav
mkdir -p "$OUT"
for spec in "learned-frontier 32 40" "learned-frontier 64 20" "learned-frontier 128 10" \
  "learned-frontier 256 2" "hierarchical 32 40" "hierarchical 64 10" "hierarchical 128 4" \
  "nearest-frontier 32 40" "nearest-frontier 64 20" "nearest-frontier 128 10" "nearest-frontier 256 2" \
  "hierarchical 256 2" "nearest-frontier 512 2" "learned-frontier 512 2" "hierarchical 512 2"; do
  set -- $spec
  f="$OUT/$2.$1"
  [ -s "$f.json" ] && continue
  /usr/bin/time -f "%e %M" -o "$f.time" "$B" explore --explorer "$1" \
    --env "FrontierNav-Floorplan-$2x$2-v0" --episodes "$3" --seed 100000 --budget 1000000 \
    --json > "$f.json.tmp" 2> "$f.err" && mv "$f.json.tmp" "$f.json"
done
python3 - "$OUT" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
print("| size | explorer | episodes | covered | steps mean | decisions mean | wall s / episode | ms / decision | us / step | peak RSS MiB |")
print("|---|---|---|---|---|---|---|---|---|---|")
for ex in ["nearest-frontier", "learned-frontier", "hierarchical"]:
    for n in [32, 64, 128, 256, 512]:
        f = out / f"{n}.{ex}.json"
        if not f.exists(): continue
        v = json.loads(f.read_text()); wall, rss = (out / f"{n}.{ex}.time").read_text().split()[-2:]
        e = v["episodes"]; wall = float(wall)
        dec = v["subgoals_mean"] * e; steps = v["steps_mean"] * e
        print(f"| {n}x{n} | {ex} | {e} | {v['covered']} | {v['steps_mean']:.0f} | {v['subgoals_mean']:.0f} | "
              f"{wall / e:.3f} | {1000 * wall / dec:.3f} | {1e6 * wall / steps:.1f} | {int(rss) / 1024:.0f} |")
PY
