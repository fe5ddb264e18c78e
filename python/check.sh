#!/usr/bin/env bash
# check.sh: the Python package's CI step (after cargo test --release, which builds
# target/release/gpc, the binary the tests compare with).
#
# Creates python/.venv with maturin, NumPy, Gymnasium and pytest (pip) if it is missing or
# broken, builds the wheel into target/wheels (sharing target/ with the workspace), installs
# it, runs the pytest suite python/tests and the README's example. PY_VENV=dir overrides the
# virtual environment.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
venv=${PY_VENV:-$here/.venv}
py=$venv/bin/python

# shellcheck source=../.ci/venv.sh
. "$root/.ci/venv.sh"
if ! "$py" -c 'import maturin, numpy, gymnasium, pytest' 2>/dev/null; then
  make_venv "$venv" "$here/requirements-test.txt"
fi

cd "$root"
"$venv/bin/maturin" build --release --quiet -m python/Cargo.toml --out target/wheels
wheel=$(ls -t target/wheels/gpc-*-abi3-*.whl | head -n 1)
"$py" -m pip install -q --disable-pip-version-check --no-deps --force-reinstall "$wheel"
# From the root, where no folder named gpc shadows the installed package.
"$venv/bin/pytest" -q -p no:cacheprovider python/tests
"$py" examples/python/quickstart.py
