#!/usr/bin/env bash
# check.sh: IR-SIM as a real client of a compiled controller (the CI step after cargo test).
#
# Creates examples/irsim/.venv with ir-sim==2.12.0 (pip) if it is missing or broken,
# compiles controllers/fig6-reacher.tree with --drive twist, runs it in gpc sim and in IR-SIM on
# maps/fig6-a.toml, and checks (check_irsim.py) that it reaches the goal in both and that the
# final positions agree within the documented tolerance. Needs python3 (with venv), a C
# compiler, and target/release/gpc (built here if missing). GPC=path overrides the binary,
# IRSIM_VENV=dir the virtual environment.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv=${IRSIM_VENV:-$here/.venv}
py=$venv/bin/python

# shellcheck source=../../.ci/venv.sh
. "$root/.ci/venv.sh"
if ! "$py" -c 'import irsim, sys; sys.exit(irsim.__version__ != "2.12.0")' 2>/dev/null; then
  make_venv "$venv" "$here/requirements.txt"
fi

cd "$root"
gpc=${GPC:-$root/target/release/gpc}
if [ ! -x "$gpc" ]; then
  cargo build --release
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
tree=controllers/fig6-reacher.tree
map=maps/fig6-a.toml
"$gpc" compile "$tree" --drive twist -o "$tmp/controller"
"$gpc" sim "$tree" --map "$map" --json --trace "$tmp/gpc.csv" >"$tmp/gpc.json"
"$gpc" scan --map "$map" --json >"$tmp/scan.json"
MPLBACKEND=Agg "$py" "$here/check_irsim.py" --controller "$tmp/controller" --map "$map" \
  --gpc-json "$tmp/gpc.json" --gpc-trace "$tmp/gpc.csv" --gpc-scan "$tmp/scan.json"
