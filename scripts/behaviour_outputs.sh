#!/usr/bin/env bash
# Writes the outputs that must not change across a refactor into OUT_DIR, one file per command:
# explore JSON for every explorer (classical and learned, both replan modes, 200 seeds), a
# learned explorer's GIF bytes, eval global (each shipped policy, both modes), eval local,
# the demo's text and GIF, generate expert shard bytes, plot explore's PNG, and tiny train runs
# of all three trainers (checkpoint bytes, and metrics with wall-clock fields removed).
#
#   scripts/behaviour_outputs.sh BIN OUT_DIR [quick|train]
#
# `scripts/behaviour_diff.sh` runs it for a base revision and for the working tree and diffs
# the two folders. `quick` runs 40 seeds instead of 200 and skips the training runs; `train`
# runs only the training runs.
set -euo pipefail
BIN=$(realpath "$1")
OUT=$(realpath -m "$2")
QUICK=${3:-}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
mkdir -p "$OUT"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
EPS=200
[ "$QUICK" = quick ] && EPS=40
A=assets

# Wall-clock figures and the temporary folder's name, which differ from run to run.
normalise() {
  sed -E -e "s|$WORK|WORK|g" -e 's/ in [0-9.]+ s/ in T s/g' -e 's/, [0-9.]+ s \([0-9.]+ episodes\/s/, T s (R episodes\/s/g'
}

run() { # name, command...: stdout to OUT/name.txt; stderr dropped (it carries timings)
  local name=$1
  shift
  local rc=0
  "$@" >"$WORK/stdout" 2>"$WORK/stderr" || rc=$?
  normalise <"$WORK/stdout" >"$OUT/$name.txt"
  if [ "$rc" != 0 ]; then
    echo "exit $rc" >>"$OUT/$name.txt"
    grep -v 'episodes/s\|SPS' "$WORK/stderr" | normalise >>"$OUT/$name.txt" || true
  fi
}

if [ "$QUICK" != train ]; then
for replan in on-change commit; do
  for ex in nearest-frontier utility random-frontier random-walk learned-frontier; do
    run "explore-$ex-$replan" "$BIN" explore --explorer "$ex" --replan "$replan" \
      --episodes "$EPS" --seed 100000 --json
  done
  for g in nearest-frontier $A/frontier_policy.safetensors $A/global_sparse.safetensors \
    $A/global_dense_agent.safetensors; do
    run "explore-hierarchical-$(basename "$g" .safetensors)-$replan" "$BIN" explore \
      --explorer hierarchical --global "$g" --replan "$replan" --episodes "$EPS" \
      --seed 100000 --json
  done
done
run explore-utility-lambda1-text "$BIN" explore --explorer utility --lambda 1 --episodes 20 \
  --seed 100000
run explore-hierarchical-gif "$BIN" explore --explorer hierarchical --episodes 2 \
  --seed 100007 --gif "$WORK/h.gif" --json
cp "$WORK/h.gif" "$OUT/explore-hierarchical.gif"
run explore-learned-frontier-gif "$BIN" explore --explorer learned-frontier --episodes 1 \
  --seed 100003 --gif "$WORK/lf.gif" --json
cp "$WORK/lf.gif" "$OUT/explore-learned-frontier.gif"

for mode in deterministic sampled; do
  for p in $A/global_sparse.safetensors $A/global_dense_agent.safetensors \
    $A/frontier_policy.safetensors random nearest-frontier; do
    run "eval-global-$(basename "$p" .safetensors)-$mode" "$BIN" eval global --policy "$p" \
      --mode "$mode" --proposals 5000 --json
  done
done
run eval-global-plots "$BIN" eval global --policy $A/global_sparse.safetensors --mode sampled \
  --proposals 3000 --hist-episodes 20 --plots "$WORK/plots" --json
for f in "$WORK"/plots/*; do cp "$f" "$OUT/eval-global-plots-$(basename "$f")"; done

run eval-local "$BIN" eval local --policy $A/local_policy.safetensors --episodes 300 \
  --expert-episodes 40 --json
run eval-local-random "$BIN" eval local --policy random --episodes 100 --expert-episodes 20 \
  --json
run eval-local-gif "$BIN" eval local --policy $A/local_policy.safetensors --episodes 4 \
  --expert-episodes 5 --gif "$WORK/local.gif" --json
cp "$WORK/local.gif" "$OUT/eval-local.gif"

run demo "$BIN" demo --out "$WORK/demo.gif"
cp "$WORK/demo.gif" "$OUT/demo.gif"
run demo-classical "$BIN" demo --classical --seed 100011 --out "$WORK/demo-c.gif"
cp "$WORK/demo-c.gif" "$OUT/demo-classical.gif"

run generate-expert "$BIN" generate expert --episodes 60 --seed 1000 --shard-size 25 \
  --out "$WORK/expert"
(cd "$WORK/expert" && sha256sum ./*) >"$OUT/generate-expert.sha256"

run plot-explore "$BIN" plot explore \
  --explorers nearest-frontier:commit,utility,learned-frontier,hierarchical --episodes 30 \
  --out "$WORK/coverage.png"
cp "$WORK/coverage.png" "$OUT/plot-explore.png"
fi

[ "$QUICK" = quick ] && exit 0

# Tiny training runs: the saved checkpoints and the metrics without wall-clock fields.
strip_metrics() {
  python3 -c '
import json, sys
for line in open(sys.argv[1]):
    row = json.loads(line)
    row = {k: v for k, v in row.items()
           if not (k.startswith("perf/") or "sps" in k.lower() or "seconds" in k
                   or "elapsed" in k or k.endswith("_s") or k.endswith("time"))}
    print(json.dumps(row, sort_keys=True))' "$1"
}
train() { # name, args...
  local name=$1
  shift
  run "train-$name" "$BIN" train "$@" --out "$WORK/run-$name"
  for f in "$WORK/run-$name"/*; do
    case "$f" in
      *.jsonl) strip_metrics "$f" >"$OUT/train-$name-$(basename "$f")" ;;
      *) [ -f "$f" ] && cp "$f" "$OUT/train-$name-$(basename "$f")" ;;
    esac
  done
}
# The tiny configs the CLI tests train with (crates/cli/tests/local_cli.rs etc.).
DATA=$ROOT/crates/cli/tests/data
cp "$DATA/tiny_global.toml" "$WORK/global.toml"
train global global --config "$WORK/global.toml"
"$BIN" train global --out "$WORK/run-global" --resume --total-steps 768 >/dev/null 2>&1 || true
cp "$WORK/run-global/last.safetensors" "$OUT/train-global-resumed-last.safetensors"
cat "$DATA/tiny_local.toml" "$DATA/tiny_local_imitation.toml" >"$WORK/local.toml"
train local local --config "$WORK/local.toml" --total-steps 256
"$BIN" train local --config "$WORK/local.toml" --out "$WORK/run-local" --resume >/dev/null 2>&1 || true
for f in last.safetensors best.safetensors best_policy.safetensors; do
  if [ -f "$WORK/run-local/$f" ]; then cp "$WORK/run-local/$f" "$OUT/train-local-resumed-$f"; fi
done
cp "$DATA/tiny_frontier.toml" "$WORK/frontier.toml"
train frontier frontier --config "$WORK/frontier.toml"
(cd "$WORK/run-frontier/expert" && sha256sum ./*) >"$OUT/train-frontier-expert.sha256"
