"""Gymnasium environments on gpc's simulator: ``NavEnv`` (one robot) and ``VecNavEnv`` (N
robots stepped in Rust in one call, a ``gymnasium.vector.VectorEnv``).

An episode is a bench episode: the robot starts at a map's start, the map drawn from the
suite by the environment's seeded generator; it ends (``terminated``) at the goal or at the
first contact, and is cut (``truncated``) at the suite's episode length (100 s, 1,000 steps
of 0.1 s, on BARN). The observation, action and reward are described in docs/python.md and
in ``NavEnv``'s docstring.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _gpc

#: The default reward weights: per metre of progress, at the goal, at a collision, per step.
DEFAULT_REWARD = {"progress": 1.0, "goal": 10.0, "collision": -10.0, "step": 0.0}

#: Numbers that seed an episode's noise are drawn below this.
_SEED_BOUND = 2**63


def _weights(reward: Optional[dict]) -> list:
    w = dict(DEFAULT_REWARD)
    for k, v in (reward or {}).items():
        if k not in w:
            raise ValueError(f"reward has no weight {k!r} (it has {', '.join(w)})")
        w[k] = float(v)
    return [w["progress"], w["goal"], w["collision"], w["step"]]


def _suites(suite: Union[str, Sequence[str]]) -> list:
    return [suite] if isinstance(suite, str) else list(suite)


def _spaces(core: Any) -> tuple:
    """The observation and action spaces of one robot of ``core``."""
    beams = _gpc.GOAL
    hv, hw = core.action_high
    inf = np.inf
    low = np.concatenate([np.zeros(beams), [-inf, -inf, 0.0, -hv, -hw]]).astype(np.float32)
    high = np.concatenate(
        [np.full(beams, _gpc.LASER_RANGE), [inf, inf, inf, hv, hw]]
    ).astype(np.float32)
    obs = spaces.Box(low, high, dtype=np.float32)
    act = spaces.Box(
        np.array([-hv, -hw], np.float32), np.array([hv, hw], np.float32), dtype=np.float32
    )
    return obs, act


def _draw(rng: np.random.Generator, maps: int, noisy: bool) -> tuple:
    """An episode's map and noise seed, drawn from ``rng`` (the seed only under noise)."""
    m = int(rng.integers(maps))
    return m, int(rng.integers(_SEED_BOUND)) if noisy else 0


def _map_index(core: Any, which: Union[int, str]) -> int:
    names = core.map_names
    if isinstance(which, str):
        if which not in names:
            raise ValueError(f"suite {core.suite} has no map {which!r}")
        return names.index(which)
    return int(which)


class NavEnv(gym.Env):
    """One robot navigating to a goal on the maps of a gpc suite.

    Args:
        suite: a gpc suite: ``barn-train`` (the default), ``barn-val``, ``barn-test``,
            ``barn``, ``gen:kind=mixed,n=100,seed=1000``, a folder, a map file, a ``.txt``
            list of maps; or a list of suites, whose maps are drawn from together.
        seed: the seed of the first ``reset()`` that gives none.
        time: episode length in seconds (default: the suite's, 100 s; 300 s for the
            generated maze, trap and office suites; the longest of several suites').
        action: ``"twist"``: ``[v, ω]`` in m/s and rad/s, each bounded by the robot's
            largest ``|v|`` and ``|ω|`` (≈ 0.30 m/s and 3.9 rad/s for the default robot); or
            ``"wheels"``: ``[left, right]`` wheel speeds in rad/s, bounded by the largest
            wheel speed (≈ 6.98 rad/s); or ``"unit"``: ``[v, ω]`` as shares of their largest
            values, in [-1, 1]. A twist becomes wheel speeds, each clamped to the maximum:
            ``v`` and ``ω`` together are cut to the diamond ``|v|/v_max + |ω|/ω_max ≤ 1``.
        reward: weights overriding ``DEFAULT_REWARD``: ``progress`` per metre the goal
            distance shrinks, ``goal`` when the goal is reached, ``collision`` at the
            contact that ends an episode, ``step`` every step.
        noise: ``None`` (the exact simulator), ``"mild"``, ``"real"`` or a noise model's
            TOML file: sensor and wheel noise, latency and start jitter, each episode's
            drawn from the environment's generator.

    Observation, a ``Box`` of 685 float32: the 680 laser ranges in metres (240°, leftmost
    beam first, 5.6 m where nothing is hit), the goal in the robot frame ``[x, y, distance]``
    (metres, x forward, y to the left), and the previous command in the action's units
    (what the wheels executed in the last step; zero at the start).

    An episode starts on a map drawn uniformly from the suite by the generator seeded at
    ``reset(seed=...)`` (or ``options={"map": index or name}``); ``terminated`` is true at
    the goal or at the first contact, ``truncated`` at the episode length. ``info`` holds
    ``map`` (the map's index in the suite) and, after a step, ``reached`` and ``collided``.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        suite: Union[str, Sequence[str]] = "barn-train",
        seed: Optional[int] = None,
        *,
        time: Optional[float] = None,
        action: str = "twist",
        reward: Optional[dict] = None,
        noise: Optional[str] = None,
    ) -> None:
        super().__init__()
        self._core = _gpc.NavCore(_suites(suite), 1, time, action, _weights(reward), noise)
        self._noisy = noise not in (None, "none")
        self._seed = seed
        self._map = 0
        self.observation_space, self.action_space = _spaces(self._core)
        self.render_mode = None

    @property
    def map_names(self) -> list:
        """The suite's maps, in the order ``info["map"]`` counts them."""
        return self._core.map_names

    @property
    def max_steps(self) -> int:
        """Control steps (of 0.1 s) in a full episode."""
        return self._core.max_steps

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict] = None
    ) -> tuple:
        if seed is None and self._seed is not None:
            seed, self._seed = self._seed, None
        super().reset(seed=seed)
        m, noise_seed = _draw(self.np_random, len(self._core.map_names), self._noisy)
        if options and "map" in options:
            m = _map_index(self._core, options["map"])
        self._map = m
        obs = self._core.reset(0, m, noise_seed)
        return obs, {"map": m}

    def step(self, action: Any) -> tuple:
        obs, reward, terminated, truncated, reached, collided = self._core.step_one(
            0, float(action[0]), float(action[1])
        )
        info = {"map": self._map, "reached": reached, "collided": collided}
        return obs, reward, terminated, truncated, info


class VecNavEnv(VectorEnv):
    """``n`` robots, each a ``NavEnv`` of its own, stepped together in Rust (in parallel,
    without the GIL): a ``gymnasium.vector.VectorEnv`` equal, step for step, to a
    ``gymnasium.vector.SyncVectorEnv`` of ``n`` ``NavEnv``\\ s with the same arguments
    (robot ``i`` seeded with ``seed + i``).

    ``autoreset_mode`` is Gymnasium's ``NEXT_STEP`` (the default: the step after an
    episode's end resets that robot, ignoring its action, with reward 0) or ``SAME_STEP``
    (an ended robot is reset in the same step; its last observation and info are in
    ``infos["final_obs"]`` and ``infos["final_info"]``). The other arguments are
    ``NavEnv``'s.
    """

    def __init__(
        self,
        n: int,
        suite: Union[str, Sequence[str]] = "barn-train",
        seed: Optional[int] = None,
        *,
        time: Optional[float] = None,
        action: str = "twist",
        reward: Optional[dict] = None,
        noise: Optional[str] = None,
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
    ) -> None:
        self._core = _gpc.NavCore(_suites(suite), n, time, action, _weights(reward), noise)
        self._noisy = noise not in (None, "none")
        self._seed = seed
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError("autoreset_mode must be NEXT_STEP or SAME_STEP")
        self.metadata = {"autoreset_mode": mode}
        self.num_envs = n
        self.single_observation_space, self.single_action_space = _spaces(self._core)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.render_mode = None
        self._rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self._maps = np.zeros(n, dtype=int)
        self._autoreset = np.zeros(n, dtype=bool)

    @property
    def map_names(self) -> list:
        return self._core.map_names

    def _start(self, i: int) -> tuple:
        """Draws robot ``i``'s next episode: its map and noise seed."""
        return _draw(self._rngs[i], len(self._core.map_names), self._noisy)

    def reset(
        self,
        *,
        seed: Union[int, Sequence[Optional[int]], None] = None,
        options: Optional[dict] = None,
    ) -> tuple:
        if seed is None and self._seed is not None:
            seed, self._seed = self._seed, None
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
        rows = []
        for i, s in enumerate(seeds):
            self._rngs[i] = seeding.np_random(s)[0]
            m, noise_seed = self._start(i)
            if options and "map" in options:
                m = _map_index(self._core, options["map"])
            self._maps[i] = m
            rows.append(self._core.reset(i, m, noise_seed))
        self._autoreset[:] = False
        mask = np.ones(self.num_envs, dtype=bool)
        return np.stack(rows), {"map": self._maps.copy(), "_map": mask}

    def step(self, actions: Any) -> tuple:
        n = self.num_envs
        a = np.asarray(actions, dtype=np.float64).reshape(n, 2)
        resets = np.full(n, -1, dtype=np.int64)
        seeds = np.zeros(n, dtype=np.uint64)
        for i in np.flatnonzero(self._autoreset):
            resets[i], seeds[i] = self._start(i)
        obs, rew, term, trunc, reached, collided = self._core.step(a, resets, seeds)
        restarted = resets >= 0
        self._maps[restarted] = resets[restarted]
        stepped = ~restarted
        infos = {"map": self._maps.copy(), "_map": np.ones(n, dtype=bool)}
        if stepped.any():
            # As Gymnasium batches infos: a key only when some robot's info has it.
            infos.update(
                reached=reached, _reached=stepped, collided=collided, _collided=stepped.copy()
            )
        done = term | trunc
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            self._reset_ended(done, obs, infos)
        else:
            self._autoreset = done
        return obs, rew, term, trunc, infos

    def _reset_ended(self, done: np.ndarray, obs: np.ndarray, infos: dict) -> None:
        """``SAME_STEP``: resets the robots whose episode ended in this step, in place, and
        puts their last observation and info in ``infos`` as Gymnasium's vector API has
        them."""
        if not done.any():
            return
        n = self.num_envs
        final_obs = np.full(n, None, dtype=object)
        final_info = {}
        for key in ("map", "reached", "collided"):
            final_info[key], final_info["_" + key] = infos[key].copy(), done.copy()
        for i in np.flatnonzero(done):
            final_obs[i] = obs[i].copy()
            m, noise_seed = self._start(i)
            self._maps[i] = m
            obs[i] = self._core.reset(i, m, noise_seed)
        infos["map"] = self._maps.copy()
        for key in ("reached", "collided"):
            if key in infos:
                infos["_" + key] &= ~done
                if not infos["_" + key].any():
                    del infos[key], infos["_" + key]
        infos.update(
            final_obs=final_obs, _final_obs=done.copy(), final_info=final_info,
            _final_info=done.copy(),
        )


# `gymnasium.make("gpc/NavEnv-v0", suite=...)` finds it (once, however often gpc is imported).
if "gpc/NavEnv-v0" not in gym.registry:
    gym.register(id="gpc/NavEnv-v0", entry_point="gpc.env:NavEnv")
