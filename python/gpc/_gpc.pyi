"""The native module of gpc (Rust, PyO3): gpc's loaders, simulator, bench and evolution, and
the native half of the Gymnasium environments. Use it through the package ``gpc``."""

import os
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, os.PathLike[str]]

#: Length of an observation: 680 ranges, the goal (3), the previous command (2).
OBS_LEN: int
#: Where the goal ``[x, y, distance]`` starts in an observation (after the 680 ranges).
GOAL: int
#: Where the previous command starts in an observation.
PREVIOUS: int
#: The laser's range (m): a beam that hits nothing reads this.
LASER_RANGE: float
#: ``gpc <version>``.
VERSION: str

class GpcError(Exception):
    """An error gpc reports: a bad grammar, tree, map, experiment or suite, or a file that
    cannot be read. ``str()`` is gpc's message (with ``--> path:line:col``, the line and a
    caret where it has a place)."""

    #: Every place: ``(path, line, col, message)``, lines and columns from 1.
    locations: list[tuple[str, int, int, str]]
    #: The first place's file, line and column; ``None`` when the error has no place.
    path: Optional[str]
    line: Optional[int]
    col: Optional[int]

class Grammar:
    """A grammar (``.cfg``), checked."""

    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    def summary(self) -> str:
        """``gpc check``'s report: productions per subset, inputs, minDS/maxDS."""

class Tree:
    """A controller tree (``.tree``) with its grammar."""

    @property
    def path(self) -> str: ...
    @property
    def expression(self) -> str:
        """The expression on one line."""
    @property
    def size(self) -> int:
        """Nodes of the expression."""
    @property
    def grammar(self) -> str:
        """The grammar's name."""
    @property
    def fitness(self) -> Optional[float]: ...
    @property
    def generation(self) -> Optional[int]: ...

class Policy:
    """A Python callable ``observation -> action`` for ``bench`` and ``simulate``.

    The observation is ``NavEnv``'s (685 float32); the action two numbers in the units of
    ``action``: ``"twist"`` (``[v, ω]``, m/s and rad/s), ``"unit"`` (``[v, ω]`` as shares of
    their largest values) or ``"wheels"`` (rad/s). A callable with a ``reset()`` method has
    it called before each episode. ``name`` (default: the callable's ``__name__``) names it
    in bench results."""

    def __init__(
        self, func: Callable[[npt.NDArray[np.float32]], Any], name: Optional[str] = None,
        action: str = "twist",
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def action(self) -> str: ...

class NavCore:
    """``n`` robots on the maps of suites, stepped in one call; the engine of ``NavEnv``
    and ``VecNavEnv``. ``reward`` is ``[progress, goal, collision, step]``."""

    def __init__(
        self, suites: list[str], n: int, time: Optional[float], action: str,
        reward: Sequence[float], noise: Optional[str],
    ) -> None: ...
    @property
    def suite(self) -> str: ...
    @property
    def time_limit(self) -> float: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def map_names(self) -> list[str]: ...
    @property
    def action_high(self) -> tuple[float, float]: ...
    @property
    def max_steps(self) -> int: ...
    def reset(self, env: int, map: int, seed: int) -> npt.NDArray[np.float32]:
        """Robot ``env`` at the start of map ``map`` (noise drawn from ``seed``)."""
    def step_one(
        self, env: int, a0: float, a1: float
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, bool, bool]:
        """One step of robot ``env``: observation, reward, terminated, truncated, reached,
        collided."""
    def step(
        self, actions: npt.NDArray[np.float64], resets: npt.NDArray[np.int64],
        seeds: npt.NDArray[np.uint64],
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_],
               npt.NDArray[np.bool_], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """Every robot at once; robot ``i`` restarts on map ``resets[i]`` where that is
        ``>= 0`` instead of stepping."""

def load_grammar(path: _Path) -> Grammar:
    """Loads and checks a grammar; raises ``GpcError`` with every error located."""

def load_tree(path: _Path, grammar: Optional[_Path] = None) -> Tree:
    """Loads a tree with the grammar its header names (or ``grammar``)."""

def load_map(path: _Path) -> dict[str, Any]:
    """Loads and checks a map (TOML, BARN JSON, map_server YAML): name, size, start, goal,
    goal_radius, robot."""

def suite_maps(spec: str) -> list[dict[str, Any]]:
    """The maps of a suite, described as ``load_map`` describes one."""

def scan(map: _Path, pose: tuple[float, float, float]) -> npt.NDArray[np.float64]:
    """The 680 laser ranges (m) at ``pose`` ``(x, y, theta)``, leftmost beam first."""

def bench(
    controllers: list[Any], suites: list[str], time: Optional[float] = None,
    engine: str = "jit", noise: Optional[str] = None, noise_seeds: int = 5,
) -> str:
    """``gpc bench --json``'s text."""

def simulate(
    controller: Any, maps: list[str], time: float = 30.0, trace: bool = False,
    engine: str = "jit",
) -> tuple[str, list[Optional[dict[str, npt.NDArray[Any]]]]]:
    """``gpc sim --json``'s text, and each episode's trace columns when asked for."""

def evolve(
    out: Optional[str], stamp: str, config: Optional[str] = None,
    settings: Optional[str] = None, resume: Optional[str] = None,
    seed: Optional[int] = None, population: Optional[int] = None,
    generations: Optional[int] = None, force: bool = False,
    callback: Optional[Callable[[str], Any]] = None,
) -> str:
    """Runs an evolution; ``callback`` gets each generation's statistics as JSON text."""
