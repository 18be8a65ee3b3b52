#!/usr/bin/env bash
# Every explorer on MiniGrid structured families the world layer does not generate, as text
# maps exported from MiniGrid 3.2.0 (tools/minigrid_textmaps.py; seeds from 100000, MiniGrid's
# start pose), one episode per map, on-change, budget 200000 (issue 14).
# Usage: scripts/minigrid_maps_table.sh MAP_DIR [OUT_DIR] (default target/minigrid-maps);
# MAP_DIR holds FAMILY-SEED.txt files; needs a release build. Prints the markdown table (steps
# over covered maps; ratios only where every map was covered by both).
set -euo pipefail
cd "$(dirname "$0")/.."
MAPS=$1
OUT=${2:-target/minigrid-maps}
B=target/release/frontier-nav
mkdir -p "$OUT"
EXPLORERS=${EXPLORERS:-"oracle nearest-frontier utility frontier-tour learned-frontier hierarchical"}
for m in "$MAPS"/*.txt; do
  n=$(basename "$m" .txt)
  for ex in $EXPLORERS; do
    f="$OUT/$n.$ex.json"
    [ -s "$f" ] && continue
    "$B" explore --explorer "$ex" --map "$m" --episodes 1 --budget 200000 --json \
      > "$f.tmp" 2> "$OUT/$n.$ex.err" && mv "$f.tmp" "$f"
  done
done
python3 - "$OUT" $EXPLORERS <<'PY'
import json, pathlib, sys, statistics as st
out = pathlib.Path(sys.argv[1]); explorers = sys.argv[2:]
fam = {}
for f in out.glob("*.json"):
    name, ex, _ = f.name.rsplit(".", 2)
    family = name.rsplit("-", 1)[0]
    fam.setdefault(family, {}).setdefault(ex, {})[name] = json.loads(f.read_text())
print("| family (maps) | explorer | covered | steps mean | median | x nearest-frontier | x oracle |")
print("|---|---|---|---|---|---|---|")
for family in sorted(fam):
    rows = fam[family]; maps = sorted(rows.get("nearest-frontier", {}))
    def steps(ex):
        return [rows[ex][m]["steps_mean"] for m in maps
                if m in rows.get(ex, {}) and rows[ex][m]["steps_mean"] is not None]
    nf, orc = steps("nearest-frontier"), steps("oracle")
    for ex in explorers:
        if ex not in rows: continue
        s = steps(ex); cov = sum(rows[ex][m]["covered"] for m in maps if m in rows[ex])
        full = cov == len(maps) and len(s) == len(maps)
        r = lambda ref: f"{sum(s) / sum(ref):.3f}" if full and len(ref) == len(s) else "—"
        m = lambda f: f"{f(s):.1f}" if s else "—"
        print(f"| {family} ({len(maps)}) | {ex} | {cov}/{len(maps)} | {m(st.mean)} | "
              f"{m(st.median)} | {r(nf)} | {r(orc)} |")
PY
