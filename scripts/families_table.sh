#!/usr/bin/env bash
# Every explorer on structured families and sizes (docs/explore/families.md, README): `explore
# --json` on seeds 100000.. (never trained or validated on), on-change, a step budget large
# enough for every episode to finish. Usage: scripts/families_table.sh [OUT_DIR] (default
# target/families); needs a release build. Prints the markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/families}
B=target/release/frontier-nav
mkdir -p "$OUT"
EXPLORERS=${EXPLORERS:-"oracle nearest-frontier utility frontier-tour learned-frontier hierarchical"}
# env, episodes (every explorer the same seeds; the oracle too since its planner's caches,
# session 16: Floorplan-128's 20 episodes took it 199 s on one core, beside a training run)
for spec in "MiniGrid-FourRooms-v0 1000" "MiniGrid-MultiRoom-N6-v0 100" \
  "FrontierNav-Floorplan-32x32-v0 100" "FrontierNav-Floorplan-48x48-v0 100" \
  "FrontierNav-Floorplan-64x64-v0 100" "FrontierNav-Floorplan-96x96-v0 30" \
  "FrontierNav-Floorplan-128x128-v0 20" "FrontierNav-Maze-31x31-v0 100" \
  "FrontierNav-Maze-47x47-v0 50" "FrontierNav-Maze-63x63-v0 30" \
  "FrontierNav-BraidMaze-63x63-v0 30"; do
  set -- $spec
  for ex in $EXPLORERS; do
    n=$2
    f="$OUT/$1.$ex.json"
    [ -s "$f" ] && continue   # resumable: a finished cell is kept
    "$B" explore --explorer "$ex" --env "$1" --episodes "$n" --seed 100000 --budget 200000 \
      --json > "$f.tmp" 2> "$OUT/$1.$ex.err" && mv "$f.tmp" "$f"
  done
done
python3 - "$OUT" $EXPLORERS <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1]); explorers = sys.argv[2:]
envs = []
for f in sorted(out.glob("*.json"), key=lambda p: p.stat().st_mtime):
    e = f.name.rsplit(".", 2)[0]
    if e not in envs: envs.append(e)
print("| env | explorer | covered | steps mean | median | p90 | to 90% | to 95% | x nearest-frontier | x oracle |")
print("|---|---|---|---|---|---|---|---|---|---|")
for e in envs:
    rows = {}
    for x in explorers:
        p = out / f"{e}.{x}.json"
        if p.exists(): rows[x] = json.loads(p.read_text())
    nf = rows.get("nearest-frontier", {}).get("steps_mean")
    orc = rows.get("oracle", {}).get("steps_mean")
    for x, v in rows.items():
        s = v["steps_mean"]; full = v["covered"] == v["episodes"]
        f = lambda a: f"{a:.1f}" if a is not None else "—"
        st = v.get("steps_to", {})
        r_nf = f"{s / nf:.3f}" if full and s and nf else "—"
        r_or = f"{s / orc:.3f}" if full and s and orc else "—"
        name = e.replace("FrontierNav-", "").replace("MiniGrid-", "").replace("-v0", "")
        print(f"| {name} | {x} | {v['covered']}/{v['episodes']} | {f(s)} | {f(v['steps_median'])} | "
              f"{f(v['steps_p90'])} | {f(st.get('0.9'))} | {f(st.get('0.95'))} | {r_nf} | {r_or} |")
PY
