#!/usr/bin/env bash
# The thesis's two-stage structure-restricted experiment (§4.4), end to end:
#   stage 1 evolves a goal-reaching controller (eq. 5, Fig. 26 maps),
#   stage 2 freezes it under ifGrDelay and evolves the avoidance part (eq. 6, Fig. 6 maps).
# Usage: examples/two-stage.sh [OUT_DIR] [extra gpc evolve flags, e.g. --generations 5]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/two-stage}
shift || true
gpc=${GPC:-target/release/gpc}
[ -x "$gpc" ] || cargo build --release
"$gpc" evolve --config examples/f5-goal.toml --out "$out/stage1" "$@"
"$gpc" evolve --config examples/f6-restricted.toml --include "$out/stage1/best.tree" --out "$out/stage2" "$@"
"$gpc" show "$out/stage2/best.tree" --map maps/fig6-a.toml maps/fig6-b.toml maps/testing.toml \
  --time 30 --svg "$out/stage2/testing.svg" --png "$out/stage2/testing.png"
"$gpc" report "$out/stage1" "$out/stage2"
