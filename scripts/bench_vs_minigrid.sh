#!/usr/bin/env bash
# Measures MiniGrid's own FourRooms throughput (reference bench.py) and ours in the same run,
# and prints the ratio. Needs a Python venv with MiniGrid:
#   python3 -m venv /tmp/mg && /tmp/mg/bin/pip install minigrid==3.2.0 gymnasium==1.4.0 numpy==2.4.6
# Usage: scripts/bench_vs_minigrid.sh [PYTHON] [BENCH_PY]
set -euo pipefail
cd "$(dirname "$0")/.."
py=${1:-/tmp/mg/bin/python}
bench_py=${2:-../shared/reference/minigrid/bench.py}
cargo build --release -q -p frontier-nav
mg=$("$py" "$bench_py" --runs 3 | tail -n 1 | awk '{print $2}')
ours=$(./target/release/frontier-nav bench env --env MiniGrid-FourRooms-v0 --steps 10000000 --json)
echo "minigrid_steps_per_s_single $mg"
echo "frontier_nav $ours"
python3 - "$mg" "$ours" <<'PY'
import json, sys
mg = float(sys.argv[1]); ours = json.loads(sys.argv[2])
print(f"ratio_single {ours['steps_per_s_single'] / mg:.0f}x  ratio_vec {ours['steps_per_s_vec'] / mg:.0f}x")
PY
