"""Throughput of gpc's Gymnasium environments (docs/performance.md, "From Python").

    python examples/python/bench_env.py [--envs 64] [--world maps/barn/barn_1.json]

Prints four figures, each the median of five timed rounds:

- robot-steps per second of ``VecNavEnv(64)`` on all cores (full 680-beam observations),
  and on one core (``RAYON_NUM_THREADS=1``, in a child process);
- microseconds per ``NavEnv.step`` call, simulation included: an upper bound on its Python
  overhead;
- microseconds per ``NavEnv.step`` call with the native step replaced by a stub that
  answers at once: the Python side's own cost (the wrapper, the call into the module is
  the stub's).

Every robot drives the same gentle curve from the world's start, so the single robot and the
64 do the same work per step; an episode that ends is restarted (those restart steps are not
counted as robot-steps).
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import gpc

#: The command every robot drives: 0.2 m/s, turning left at 0.2 rad/s.
ACTION = (0.2, 0.2)


def vec_rate(world: str, n: int, steps: int) -> float:
    """Robot-steps per second of ``VecNavEnv(n)`` over ``steps`` batched steps."""
    env = gpc.VecNavEnv(n, world, seed=0)
    env.reset()
    a = np.tile(np.array(ACTION), (n, 1))
    rates = []
    for _ in range(5):
        stepped = 0
        t = time.perf_counter()
        for _ in range(steps):
            infos = env.step(a)[4]
            stepped += int(infos["_reached"].sum()) if "_reached" in infos else 0
        rates.append(stepped / (time.perf_counter() - t))
    return statistics.median(rates)


def single_step_us(world: str, steps: int) -> float:
    """Microseconds per ``NavEnv.step`` call."""
    env = gpc.NavEnv(world, seed=0)
    env.reset()
    a = np.array(ACTION, dtype=np.float32)
    times = []
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        times.append((time.perf_counter() - t) / steps * 1e6)
    return statistics.median(times)


class _Stub:
    """Stands in for the native core: answers a step with its last answer at once."""

    def __init__(self, core, answer):
        self.core, self.answer = core, answer

    def step_one(self, env, a0, a1):
        return self.answer

    def __getattr__(self, name):
        return getattr(self.core, name)


def python_side_us(world: str, steps: int) -> float:
    """Microseconds per ``NavEnv.step`` call with the simulation stubbed out."""
    env = gpc.NavEnv(world, seed=0)
    env.reset()
    a = np.array(ACTION, dtype=np.float32)
    env._core = _Stub(env._core, env._core.step_one(0, *ACTION))
    times = []
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(steps):
            env.step(a)
        times.append((time.perf_counter() - t) / steps * 1e6)
    return statistics.median(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--world", default="maps/barn/barn_1.json")
    p.add_argument("--steps", type=int, default=300, help="batched steps per round")
    p.add_argument("--one-core", action="store_true", help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.one_core:
        print(vec_rate(a.world, a.envs, a.steps))
        return
    rate = vec_rate(a.world, a.envs, a.steps)
    child = subprocess.run(
        [sys.executable, __file__, "--one-core", "--envs", str(a.envs), "--world", a.world,
         "--steps", str(a.steps)],
        env={**os.environ, "RAYON_NUM_THREADS": "1"}, capture_output=True, text=True,
        check=True,
    )
    one = float(child.stdout)
    single = single_step_us(a.world, a.steps * 10)
    stub = python_side_us(a.world, a.steps * 10)
    print(f"world {a.world}, {os.cpu_count()} cores")
    print(f"VecNavEnv({a.envs}), all cores: {rate:,.0f} robot-steps/s")
    print(f"VecNavEnv({a.envs}), one core:  {one:,.0f} robot-steps/s")
    print(f"NavEnv.step: {single:.2f} us a call, simulation included")
    print(f"NavEnv.step, native step stubbed: {stub:.2f} us a call")


if __name__ == "__main__":
    main()
