"""Shared set-up: the repository root (tests run from anywhere) and the gpc binary the
Python results are compared with (target/release/gpc, which `cargo test --release` builds;
GPC_BIN overrides)."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GPC_BIN", ROOT / "target" / "release" / "gpc"))

#: A small generated suite: quick, and with successes, collisions and timeouts among the
#: baselines and the shipped controllers.
SMALL = "gen:kind=mixed,n=6,seed=1000"


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    """Paths in the tests are the repository's."""
    monkeypatch.chdir(ROOT)


def gpc_json(*args: str):
    """The JSON the gpc binary prints for ``args``."""
    assert BIN.is_file(), f"{BIN} is missing: build it with `cargo build --release`"
    out = subprocess.run([str(BIN), *args], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)
