#!/usr/bin/env bash
# Proves a refactor changed no behaviour: builds revision BASE (default HEAD) in a temporary
# worktree (or takes BASE_BIN, a binary already built from it), runs scripts/behaviour_outputs.sh with both binaries (both in this working tree, so
# they read the same assets/) and diffs the two output folders byte for byte.
#
#   scripts/behaviour_diff.sh [BASE] [quick]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BASE=${1:-HEAD}
QUICK=${2:-}
cd "$ROOT"
TARGET=${CARGO_TARGET_DIR:-$ROOT/target}
TMP=$(mktemp -d)
# BASE_BIN: an already built binary of BASE (skips building it again).
if [ -z "${BASE_BIN:-}" ]; then
  WT=$TMP/base
  git worktree add --detach "$WT" "$BASE" >/dev/null
  trap 'git worktree remove --force "$WT"' EXIT
  (cd "$WT" && CARGO_TARGET_DIR="$TARGET/behaviour-base" cargo build --release -q)
  BASE_BIN=$TARGET/behaviour-base/release/frontier-nav
fi
cargo build --release -q
"$ROOT/scripts/behaviour_outputs.sh" "$BASE_BIN" "$TMP/before" $QUICK
"$ROOT/scripts/behaviour_outputs.sh" "$TARGET/release/frontier-nav" "$TMP/after" $QUICK
n=$(find "$TMP/before" -type f | wc -l)
if diff -r "$TMP/before" "$TMP/after" >"$TMP/diff.txt"; then
  echo "behaviour unchanged: $n outputs identical byte for byte ($BASE vs the working tree)"
else
  head -50 "$TMP/diff.txt"
  echo "behaviour CHANGED: see $TMP/diff.txt"
  exit 1
fi
