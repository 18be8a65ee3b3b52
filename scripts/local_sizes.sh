#!/usr/bin/env bash
# The local policy by map size and goal distance (docs/local/sizes.md): `eval local` on submaps
# of held-out layouts (seeds 100000.., --held-out-layouts) of every family at sizes trained on
# and not, up to 128x128. Usage: scripts/local_sizes.sh POLICY [OUT_DIR] (default OUT_DIR:
# target/local-sizes); needs a release build. Prints the markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
POLICY=${1:?usage: scripts/local_sizes.sh POLICY [OUT_DIR]}
OUT=${2:-target/local-sizes}
B=target/release/frontier-nav
mkdir -p "$OUT"
# env, expert episodes (big maps give hundreds of submaps per episode)
for spec in "MiniGrid-FourRooms-v0 40" "MiniGrid-MultiRoom-N6-v0 40" \
  "FrontierNav-Floorplan-32x32-v0 8" "FrontierNav-Floorplan-48x48-v0 4" \
  "FrontierNav-Floorplan-64x64-v0 3" "FrontierNav-Floorplan-96x96-v0 2" \
  "FrontierNav-Floorplan-128x128-v0 1" "FrontierNav-Maze-31x31-v0 6" \
  "FrontierNav-Maze-47x47-v0 3" "FrontierNav-BraidMaze-63x63-v0 2" \
  "FrontierNav-Maze-95x95-v0 1" "FrontierNav-BraidMaze-127x127-v0 1"; do
  set -- $spec
  "$B" eval local --policy "$POLICY" --env "$1" --expert-episodes "$2" --episodes 500 \
    --seed 100000 --held-out-layouts --json > "$OUT/$1.json" 2> "$OUT/$1.err"
done
python3 - "$OUT" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
edges = [10, 20, 40, 80, 160, 320, 640, None]
print("| env | canvas | episodes | success | SPL | " + " | ".join(
    f"opt <= {e}" if e else "opt > 640" for e in edges) + " |")
print("|---" * (5 + len(edges)) + "|")
for f in sorted(out.glob("*.json"), key=lambda p: p.stat().st_mtime):
    v = json.loads(f.read_text())
    d = {b["optimal_max"]: b for b in v["by_distance"]}
    cells = [f"{d[e]['success_rate']:.3f} / {d[e]['spl']:.3f} ({d[e]['episodes']})"
             if e in d else "—" for e in edges]
    print(f"| {f.stem} | {v['by_side'][0]['side']} | {v['episodes']} | {v['success_rate']:.3f} "
          f"| {v['spl']:.3f} | " + " | ".join(cells) + " |")
PY
