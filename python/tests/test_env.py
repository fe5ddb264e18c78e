"""The Gymnasium environments: Gymnasium's own checker, determinism from the seed, the vector
environment against N single ones, and the environment's episodes against the bench's."""

import gymnasium as gym
import numpy as np
import pytest
from conftest import SMALL
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import gpc


@pytest.mark.parametrize("action", ["twist", "unit", "wheels"])
def test_gymnasium_check_env_passes(action):
    env = gpc.NavEnv(SMALL, seed=0, action=action)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=1)
    assert obs.shape == (685,) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    assert 0 <= info["map"] < 6


def rollout(env, seed, steps, action_seed=7):
    """Observations, rewards and ends of ``steps`` random steps after ``reset(seed)``."""
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    out = [(obs, info["map"])]
    lo, hi = env.action_space.low, env.action_space.high
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(lo, hi))
        out.append((obs, r, term, trunc, info["map"]))
        if term or trunc:
            obs, info = env.reset()
            out.append((obs, info["map"]))
    return out


def same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert len(x) == len(y)
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)


def test_episodes_are_deterministic_from_the_reset_seed():
    a = rollout(gpc.NavEnv(SMALL, time=5), seed=3, steps=200)
    b = rollout(gpc.NavEnv(SMALL, time=5), seed=3, steps=200)
    same(a, b)
    # The constructor's seed is the first reset's.
    env = gpc.NavEnv(SMALL, seed=3, time=5)
    assert np.array_equal(env.reset()[0], a[0][0])
    # Other seeds draw other maps.
    maps = {gpc.NavEnv(SMALL).reset(seed=s)[1]["map"] for s in range(20)}
    assert len(maps) > 2
    # 5 s episodes are truncated at step 50 when nothing else ends them.
    ends = [x for x in a if len(x) == 5 and (x[2] or x[3])]
    assert ends and all(isinstance(x[1], float) for x in ends)


def test_noise_is_drawn_from_the_seed():
    a = rollout(gpc.NavEnv(SMALL, time=3, noise="real"), seed=4, steps=60)
    b = rollout(gpc.NavEnv(SMALL, time=3, noise="real"), seed=4, steps=60)
    same(a, b)
    exact = rollout(gpc.NavEnv(SMALL, time=3), seed=4, steps=60)
    assert not np.array_equal(a[1][0], exact[1][0])


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_the_vector_env_equals_n_single_envs(mode):
    n, steps = 5, 120
    kw = dict(time=4.0, reward={"step": -0.01})
    vec = gpc.VecNavEnv(n, SMALL, autoreset_mode=mode, **kw)
    ref = SyncVectorEnv(
        [lambda: gpc.NavEnv(SMALL, **kw) for _ in range(n)], autoreset_mode=mode
    )
    assert vec.single_observation_space == ref.single_observation_space
    assert vec.single_action_space == ref.single_action_space
    assert vec.observation_space == ref.observation_space
    ov, iv = vec.reset(seed=11)
    orf, irf = ref.reset(seed=11)
    np.testing.assert_array_equal(ov, orf)
    np.testing.assert_array_equal(iv["map"], irf["map"])
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(steps):
        a = rng.uniform(-1, 1, (n, 2)) * vec.single_action_space.high
        got, want = vec.step(a), ref.step(a)
        for g, w in zip(got[:4], want[:4]):
            np.testing.assert_array_equal(g, w)
        gi, wi = got[4], want[4]
        assert gi.keys() == wi.keys()
        for key in ("map", "reached", "collided"):
            if key not in wi:
                continue
            np.testing.assert_array_equal(gi["_" + key], wi["_" + key])
            m = wi["_" + key]
            np.testing.assert_array_equal(gi[key][m], wi[key][m])
        if mode == AutoresetMode.SAME_STEP and "final_obs" in wi:
            np.testing.assert_array_equal(gi["_final_obs"], wi["_final_obs"])
            for i in np.flatnonzero(wi["_final_obs"]):
                np.testing.assert_array_equal(gi["final_obs"][i], wi["final_obs"][i])
        ended += int(np.sum(got[2] | got[3]))
    # 4 s episodes: every robot ends a few episodes in 120 steps.
    assert ended >= n


def test_a_policy_in_the_env_has_its_bench_episode():
    """A policy stepped through NavEnv on each map ends as the bench says it does."""
    def policy(obs):
        # Towards the goal, slower near obstacles ahead.
        gx, gy = obs[680], obs[681]
        ahead = obs[300:380].min()
        return [min(0.3, 0.15 * ahead), np.clip(2.0 * np.arctan2(gy, gx), -3.9, 3.9)]

    b = gpc.bench(policy, SMALL, time=30)["suites"][0]["controllers"][0]
    env = gpc.NavEnv(SMALL, time=30)
    for i, m in enumerate(b["maps"]):
        obs, _ = env.reset(seed=0, options={"map": i})
        steps, done = 0, False
        while not done:
            obs, r, term, trunc, info = env.step(policy(obs))
            steps += 1
            done = term or trunc
        assert info["reached"] == m["reached"], m
        assert info["collided"] == m["collided"], m
        assert m["time"] == pytest.approx(steps * 0.1)
    outcomes = {m["outcome"] for m in b["maps"]}
    assert len(outcomes) > 1, outcomes


def test_gymnasium_make_finds_the_registered_env():
    env = gym.make("gpc/NavEnv-v0", suite=SMALL)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (685,)
