"""A learned baseline: PPO (Stable-Baselines3) trained in gpc's simulator on BARN's training
worlds and generated training maps, chosen on the validation suites, and benched with
``gpc.bench`` beside the reactive and DWA baselines and the shipped evolved controllers on
the test suites it never saw. Not part of CI (it needs PyTorch); docs/results.md has its
figures and budget.

    python3 -m venv /tmp/ppo-venv
    /tmp/ppo-venv/bin/pip install ./python stable-baselines3
    /tmp/ppo-venv/bin/python examples/python/train_ppo.py --minutes 25 --out runs/ppo

The suites are those of ``examples/barn-best.toml`` (training, validation, test), so the
learned and the evolved controllers see the same kinds of worlds. Every ``--eval-every``
steps the current policy is benched on the validation suites; the one with the most
validation successes (then the higher BARN score) is kept and benched on the test suites.
Writes ``OUT/best.zip`` (the policy), ``OUT/vecnormalize.pkl`` (its observation scaling),
``OUT/validation.jsonl`` and ``OUT/bench.json`` (``gpc bench --json``'s structure).
"""

import argparse
import json
import os
import time

import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

import gpc

TRAIN = ["barn-train", "gen:kind=barn,n=300,seed=1", "gen:kind=mixed,n=300,seed=1,size=8x8,obstacles=20"]
VALIDATION = ["barn-val", "gen:kind=barn,n=50,seed=600", "gen:kind=mixed,n=50,seed=600,size=8x8,obstacles=20"]
TEST = ["barn-test", "gen:kind=mixed,n=50,seed=1000,size=8x8,obstacles=20", "gen:kind=barn,n=100,seed=1000"]
OTHERS = ["reactive", "dwa", "controllers/barn-best.tree", "controllers/recipe.tree"]


class Sb3Vec(VecEnv):
    """``gpc.VecNavEnv`` (same-step autoreset) as a Stable-Baselines3 ``VecEnv``."""

    def __init__(self, env: gpc.VecNavEnv):
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.env, self._actions = env, None

    def reset(self):
        return self.env.reset()[0]

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, infos = self.env.step(self._actions)
        done = term | trunc
        out = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(done):
            out[i] = {
                "terminal_observation": infos["final_obs"][i],
                "TimeLimit.truncated": bool(trunc[i] and not term[i]),
                "is_success": bool(infos["final_info"]["reached"][i]),
            }
        return obs, rew.astype(np.float32), done, out

    def close(self):
        pass

    def get_attr(self, name, indices=None):
        return [getattr(self.env, name)] * len(self._indices(indices))

    def set_attr(self, name, value, indices=None):
        setattr(self.env, name, value)

    def env_method(self, name, *args, indices=None, **kwargs):
        return [getattr(self.env, name)(*args, **kwargs)] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._indices(indices))

    def seed(self, seed=None):
        self.env.reset(seed=seed)
        return [seed] * self.num_envs

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else indices


def as_policy(model: PPO, norm: VecNormalize, name: str) -> gpc.Policy:
    """The trained network as a gpc policy: the observation scaled as in training."""

    def act(obs):
        a, _ = model.predict(norm.normalize_obs(obs[None, :]), deterministic=True)
        return a[0]

    return gpc.Policy(act, name=name, action="unit")


def score(bench: dict) -> tuple:
    """Validation successes over all suites, then the mean BARN score."""
    cs = [s["controllers"][0] for s in bench["suites"]]
    return (sum(c["success"]["count"] for c in cs), np.mean([c["mean_barn_score"] for c in cs]))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="runs/ppo")
    p.add_argument("--minutes", type=float, default=25.0, help="training wall-time budget")
    p.add_argument("--steps", type=int, default=50_000_000, help="step budget (whichever first)")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--eval-every", type=int, default=1_000_000)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    # One PyTorch thread: its spinning worker threads and the simulator's (Rayon) fight over
    # few cores, and PPO trained 13 times slower on 2 cores with PyTorch's default of 2.
    torch.set_num_threads(1)
    vec = gpc.VecNavEnv(a.envs, TRAIN, seed=a.seed, action="unit", reward={"step": -0.01},
                        autoreset_mode=AutoresetMode.SAME_STEP)
    env = VecNormalize(Sb3Vec(vec), norm_obs=True, norm_reward=True, gamma=0.99)
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=2048, n_epochs=5, learning_rate=3e-4,
                gamma=0.99, ent_coef=0.0, seed=a.seed, verbose=0,
                policy_kwargs=dict(net_arch=[128, 128]))
    start, done, best, log = time.time(), 0, None, open(os.path.join(a.out, "validation.jsonl"), "w")
    while done < a.steps and time.time() - start < 60 * a.minutes:
        model.learn(a.eval_every, reset_num_timesteps=False)
        done = model.num_timesteps
        env.training = False
        v = gpc.bench(as_policy(model, env, "ppo"), VALIDATION)
        env.training = True
        s = score(v)
        row = {"steps": done, "minutes": (time.time() - start) / 60, "successes": int(s[0]),
               "barn_score": float(s[1])}
        print(json.dumps(row), flush=True)
        log.write(json.dumps(row) + "\n")
        log.flush()
        if best is None or s > best:
            best = s
            model.save(os.path.join(a.out, "best.zip"))
            env.save(os.path.join(a.out, "vecnormalize.pkl"))
    chosen = PPO.load(os.path.join(a.out, "best.zip"))
    norm = VecNormalize.load(os.path.join(a.out, "vecnormalize.pkl"), Sb3Vec(vec))
    norm.training = False
    results = gpc.bench([as_policy(chosen, norm, "ppo"), *OTHERS], TEST)
    with open(os.path.join(a.out, "bench.json"), "w") as f:
        json.dump(results, f, indent=1)
    print(f"trained {done:,} steps in {(time.time() - start) / 60:.1f} min; test suites:")
    for s in results["suites"]:
        print(s["suite"])
        for c in s["controllers"]:
            print(f"  {c['controller']:<28} success {100 * c['success']['rate']:5.1f}%  "
                  f"BARN {c['mean_barn_score'] or 0:.3f}")


if __name__ == "__main__":
    main()
