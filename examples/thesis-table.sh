#!/usr/bin/env bash
# The thesis's runs (§4.3–4.4) over 5 seeds each: the Fig. 4 runs (eq. 1), the Fig. 5 runs
# (eqs. 2–4), the goal-reaching run (eq. 5, Fig. 26 maps) and the restricted controller
# (eq. 6, Fig. 6 maps, on top of the same seed's goal-reaching tree), each with the
# parameters of its examples/ file and seeds 1–5; then `gpc report` of every run (best score,
# the generation that found it, and per map: goal reached, time, collisions).
# docs/results.md's first table is made from this output.
# Usage: examples/thesis-table.sh [OUT_DIR (default runs/thesis)] [SEEDS (default "1 2 3 4 5")]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/thesis}
seeds=${2:-1 2 3 4 5}
gpc=${GPC:-target/release/gpc}
[ -x "$gpc" ] || cargo build --release
runs=()
for s in $seeds; do
    for x in f1-fig4-a f1-fig4-b f2-fig5-a f2-fig5-b f3-fig5-a f3-fig5-b f4-fig5-a f4-fig5-b \
        f5-goal; do
        "$gpc" evolve --config "examples/$x.toml" --seed "$s" --out "$out/$x-s$s" -q
        runs+=("$out/$x-s$s")
    done
    "$gpc" evolve --config examples/f6-restricted.toml --seed "$s" \
        --include "$out/f5-goal-s$s/best.tree" --out "$out/f6-restricted-s$s" -q
    runs+=("$out/f6-restricted-s$s")
done
"$gpc" report "${runs[@]}"
