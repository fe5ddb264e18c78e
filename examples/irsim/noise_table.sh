#!/usr/bin/env bash
# noise_table.sh: the shipped controllers in IR-SIM with IR-SIM's own lidar and motion noise,
# beside gpc's bench with gpc's range noise of the same σ, on the same generated maps: an
# outside check that gpc's noise means what IR-SIM's does (docs/results.md, "Under noise").
#
#   examples/irsim/noise_table.sh [MAPS (30)] [WORK_DIR]
#
# MAPS cluttered maps of 6–10 m (`gpc map gen`, circles and boxes, seeds 5000…), 100 s
# episodes, success = reached without a collision. Columns: exact; lidar σ = 1 cm and 5 cm
# (IR-SIM: its lidar's Gaussian range noise, angle noise off; gpc: `[laser] sigma`); IR-SIM's
# diff-drive noise. Needs examples/irsim/.venv (check.sh makes it), target/release/gpc and a
# C compiler. Not part of CI: 10 maps take about 13 minutes on 2 cores, 30 about 40.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
n=${1:-30}
work=${2:-$(mktemp -d)}
gpc=${GPC:-$root/target/release/gpc}
py=${IRSIM_VENV:-$here/.venv}/bin/python
mkdir -p "$work/maps" "$work/bin"
for k in $(seq 0 $((n - 1))); do
  side=$((6 + k % 5))
  kind=$([ $((k % 2)) = 0 ] && echo circles || echo boxes)
  "$gpc" map gen --kind "$kind" --seed $((5000 + k)) --size "$side,$side" \
    --obstacles $((2 * side)) -o "$work/maps/m$k.toml" >/dev/null
done
controllers="barn-best recipe hand-freeheading"
for c in $controllers; do
  "$gpc" compile "$root/controllers/$c.tree" --drive twist -o "$work/bin/$c" >/dev/null
done
for s in 0.01 0.05; do
  printf '[laser]\nsigma = %s\n' "$s" >"$work/range-$s.toml"
done
# One IR-SIM column: successes out of n for controller $1 with run_irsim.py's flags $2...
irsim() {
  local c=$1 ok=0
  shift
  for k in $(seq 0 $((n - 1))); do
    out=$("$py" "$here/run_irsim.py" "$work/bin/$c" "$work/maps/m$k.toml" --time 100 \
      --seed "$k" "$@")
    if echo "$out" | grep -q '"reached": true' && echo "$out" | grep -q '"collision": false'; then
      ok=$((ok + 1))
    fi
  done
  echo "$ok/$n"
}
# gpc's success count on the same maps under noise file $2 (or exact).
gpcbench() {
  local c=$1
  shift
  "$gpc" bench "$root/controllers/$c.tree" --suite "$work/maps" --time 100 --json "$@" |
    "$py" -c 'import json, sys
c = json.load(sys.stdin)["suites"][0]["controllers"][0]
print(str(c["success"]["count"]) + "/" + str(c["episodes"]))'
}
echo "| controller (IR-SIM, gpc) | exact | lidar σ = 1 cm | lidar σ = 5 cm | motion noise (IR-SIM) |"
echo "|---|---|---|---|---|"
for c in $controllers; do
  e="$(irsim "$c"), $(gpcbench "$c")"
  s1="$(irsim "$c" --lidar-std 0.01), $(gpcbench "$c" --noise "$work/range-0.01.toml" --noise-seeds 1)"
  s5="$(irsim "$c" --lidar-std 0.05), $(gpcbench "$c" --noise "$work/range-0.05.toml" --noise-seeds 1)"
  mo="$(irsim "$c" --motion-noise)"
  echo "| $c.tree | $e | $s1 | $s5 | $mo |"
done
