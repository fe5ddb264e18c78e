#!/usr/bin/env bash
# The best recipe from scratch, in two stages (as the thesis's §4.4 scheme):
#   stage 1 is the main job under tournament selection (examples/recipe-tournament.toml: the
#     `steer` template from random trees; with its seed 2 it evolves exactly
#     controllers/recipe.tree),
#   stage 2 is examples/barn-best.toml (the `sway` template: a new half-width and an
#     escape whose turn swings, trained on BARN-style worlds as well) on stage 1's best.tree.
# About 29 minutes on two idle cores (24 min 18 s from a fresh clone, after the build, when
# stage 1 ran one population instead of four: its stage2/best.tree was
# controllers/barn-best.tree; 40 min 43 s for stage 2 with other work running).
# Usage: examples/barn-best.sh [OUT_DIR] [extra gpc evolve flags]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/barn-best}
shift || true
gpc=${GPC:-target/release/gpc}
[ -x "$gpc" ] || cargo build --release
"$gpc" evolve --config examples/recipe-tournament.toml --out "$out/stage1" "$@"
"$gpc" evolve --config examples/barn-best.toml --include "$out/stage1/best.tree" --out "$out/stage2" "$@"
"$gpc" report "$out/stage1" "$out/stage2"
