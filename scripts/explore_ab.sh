#!/usr/bin/env bash
# A/B of two frontier-nav binaries on the learned explorers (docs/explore/throughput.md): for
# each family, `explore --json` from seed 100000 with both, whether the JSON is byte-identical,
# and each one's episodes/s from stderr. Usage: scripts/explore_ab.sh OLD_BINARY NEW_BINARY
# (build the old one from an earlier commit, e.g. `git worktree`, and copy it out first).
set -euo pipefail
A=$1
B=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
echo "| env | explorer | episodes | JSON | old episodes/s | new episodes/s | new / old |"
echo "|---|---|---|---|---|---|---|"
for env in MiniGrid-FourRooms-v0 MiniGrid-MultiRoom-N6-v0 FrontierNav-Floorplan-32x32-v0 \
  FrontierNav-Floorplan-48x48-v0 FrontierNav-Maze-31x31-v0 FrontierNav-BraidMaze-63x63-v0; do
  for e in learned-frontier hierarchical; do
    n=200
    [ "$e" = hierarchical ] && n=100
    "$A" explore --explorer "$e" --env "$env" --episodes $n --seed 100000 --json > "$T/a.json" 2> "$T/a.err"
    "$B" explore --explorer "$e" --env "$env" --episodes $n --seed 100000 --json > "$T/b.json" 2> "$T/b.err"
    same=differs
    cmp -s "$T/a.json" "$T/b.json" && same=identical
    ra=$(grep -o '([0-9.]* episodes/s' "$T/a.err" | tr -d '(' | cut -d' ' -f1)
    rb=$(grep -o '([0-9.]* episodes/s' "$T/b.err" | tr -d '(' | cut -d' ' -f1)
    echo "| $env | $e | $n | $same | $ra | $rb | $(python3 -c "print(f'{$rb / $ra:.2f}x')") |"
  done
done
