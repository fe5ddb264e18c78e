"""gpc from Python: grammar-guided genetic programming of mobile-robot controllers, its
deterministic 2D simulator (680-beam laser, exact collisions, 10 Hz control), benches on
BARN and generated suites, and Gymnasium environments on that simulator.

- ``load_grammar``, ``load_tree``, ``load_map``, ``suite``: gpc's files, checked; errors
  raise ``GpcError`` with gpc's located message.
- ``simulate(controller, maps)``: one episode per map, as ``gpc sim --json``; traces as
  NumPy arrays on request.
- ``bench(controllers, suites)``: the same dicts and lists as ``gpc bench --json``.
- ``evolve(config)``: a run of ``gpc evolve``, with a callback per generation.
- ``NavEnv``, ``VecNavEnv``: the Gymnasium environments (docs/python.md).

A controller is a ``.tree`` path or ``Tree``, a run directory, ``"reactive"`` or ``"dwa"``,
a controller compiled by ``gpc compile``, a ``Policy``, or any callable from an observation
(``NavEnv``'s) to an action (``[v, ω]``; ``Policy(fn, action="wheels")`` for wheel speeds).
"""

from __future__ import annotations

import json
import os
import sys
import time as _time
from typing import Any, Callable, Optional, Sequence, Union

from . import _gpc
from ._gpc import (
    GOAL,
    LASER_RANGE,
    OBS_LEN,
    PREVIOUS,
    GpcError,
    Grammar,
    Policy,
    Tree,
    load_grammar,
    load_map,
    load_tree,
    scan,
)
from .env import DEFAULT_REWARD, NavEnv, VecNavEnv

__all__ = [
    "DEFAULT_REWARD",
    "GOAL",
    "LASER_RANGE",
    "OBS_LEN",
    "PREVIOUS",
    "GpcError",
    "Grammar",
    "NavEnv",
    "Policy",
    "Tree",
    "VecNavEnv",
    "bench",
    "evolve",
    "load_grammar",
    "load_map",
    "load_tree",
    "scan",
    "simulate",
    "suite",
]

#: The gpc library this module was built from (``gpc 0.1.0``).
VERSION: str = _gpc.VERSION
__version__ = VERSION.split()[-1]

PathLike = Union[str, "os.PathLike[str]"]


def suite(spec: str) -> list:
    """The maps of a suite (``barn-test``, ``gen:kind=maze,n=5``, a folder, a map, a
    ``.txt`` list), each described as a dict: name, size, start, goal, goal_radius, robot."""
    return _gpc.suite_maps(spec)


def _listed(x: Any) -> list:
    """A list or tuple as a list; anything else as the list of it alone."""
    return list(x) if isinstance(x, (list, tuple)) else [x]


def bench(
    controllers: Any,
    suites: Union[str, Sequence[str]],
    time: Optional[float] = None,
    *,
    engine: str = "jit",
    noise: Optional[str] = None,
    noise_seeds: int = 5,
) -> dict:
    """Benches every controller on every suite, exactly as ``gpc bench CONTROLLERS --suite
    SUITE ... --json`` does, and returns that JSON as dicts and lists.

    Args:
        controllers: one controller or a list of them (see the module's docstring).
        suites: one suite or a list (``barn-test``, ``gen:kind=mixed,n=50,seed=1000``, ...).
        time: episode length in seconds (default: each suite's, 100 s; 300 s for mazes,
            traps and offices).
        engine: ``jit``, ``interp`` or ``auto``, for trees.
        noise: ``None``, ``"mild"``, ``"real"`` or a noise model's TOML file; each map is
            then run ``noise_seeds`` times.

    A policy's exception is raised again once the suite's episodes are over.
    """
    text = _gpc.bench(
        _listed(controllers), _listed(suites), time, engine, noise, noise_seeds
    )
    return json.loads(text)


def simulate(
    controller: Any,
    maps: Union[PathLike, Sequence[PathLike]],
    time: float = 30.0,
    *,
    trace: bool = False,
    engine: str = "jit",
) -> list:
    """One episode of ``controller`` on each map file, as ``gpc sim CONTROLLER --map MAPS
    --time TIME --json`` prints them: a list of ``{"map": name, "episode": metrics}``.

    With ``trace=True`` each item also has ``"trace"``: a dict of NumPy arrays, one entry
    per control step and a final one (``t``, ``x``, ``y``, ``theta``, ``wheel_l``,
    ``wheel_r``, ``laser_min``, ``goal_dist``, ``contact``), as ``gpc sim --trace`` writes.
    """
    paths = [os.fspath(m) for m in _listed(maps)]
    text, traces = _gpc.simulate(controller, paths, time, trace, engine)
    rows = json.loads(text)
    if trace:
        for r, t in zip(rows, traces):
            r["trace"] = t
    return rows


def _progress(stats: dict) -> None:
    print(
        f"\rgen {stats['generation']}  best {stats['best_so_far']:.4f}  "
        f"mean {stats['mean']:.4f}  {stats['wall_seconds']:.1f} s",
        end="",
        file=sys.stderr,
        flush=True,
    )


def evolve(
    config: Union[PathLike, dict, None] = None,
    *,
    out: Optional[PathLike] = None,
    resume: Optional[PathLike] = None,
    seed: Optional[int] = None,
    population: Optional[int] = None,
    generations: Optional[int] = None,
    force: bool = False,
    progress: bool = True,
    callback: Optional[Callable[[dict], Any]] = None,
) -> str:
    """Runs ``gpc evolve`` and returns the run directory.

    Args:
        config: an experiment file (TOML), a dict of an experiment file's keys (paths
            relative to the working directory), or ``None`` for the embedded recipe.
        out: the run directory (default ``runs/NAME-YYYYMMDD-HHMMSS``); it must be new or
            empty unless ``force``.
        resume: continue the run in this directory instead (``generations``: the new
            total).
        seed, population, generations: override the experiment's.
        progress: print a line per generation to stderr.
        callback: called after every generation with its statistics (a ``stats.csv`` row
            as a dict); answering ``False`` stops the run there, to be continued with
            ``resume``.

    The same seed gives the same run. Ctrl-C raises ``KeyboardInterrupt`` after the
    generation under way; the run directory then resumes exactly.
    """
    settings = json.dumps(config) if isinstance(config, dict) else None
    path = None if config is None or isinstance(config, dict) else os.fspath(config)

    def each(text: str) -> Any:
        stats = json.loads(text)
        if progress:
            _progress(stats)
        return callback(stats) if callback else None

    # The default run directory's time stamp, in UTC as gpc evolve writes it.
    stamp = _time.strftime("%Y%m%d-%H%M%S", _time.gmtime())
    try:
        return _gpc.evolve(
            None if out is None else os.fspath(out),
            stamp,
            path,
            settings,
            None if resume is None else os.fspath(resume),
            seed,
            population,
            generations,
            force,
            each,
        )
    finally:
        if progress:
            print(file=sys.stderr)

