"""gpc from Python in one screen: load a shipped controller, bench it beside a baseline and a
Python policy, and step the Gymnasium environment.

    python examples/python/quickstart.py      (from the repository's root)
"""

import numpy as np

import gpc

# A shipped controller, read and checked with its grammar.
tree = gpc.load_tree("controllers/barn-best.tree")
print(f"{tree.path}: {tree.size} nodes, grammar {tree.grammar}")


def towards_goal(obs):
    """A policy in a few lines: steer at the goal, slow down when something is close ahead."""
    gx, gy = obs[gpc.GOAL], obs[gpc.GOAL + 1]
    ahead = obs[300:380].min()
    return [min(0.3, 0.1 * ahead), float(np.clip(2.0 * np.arctan2(gy, gx), -3.8, 3.8))]


# The same structure as `gpc bench ... --json`: 50 held-out BARN worlds, 100 s episodes.
results = gpc.bench([tree, "dwa", towards_goal], "barn-test")
for c in results["suites"][0]["controllers"]:
    print(f"{c['controller']:<32} success {100 * c['success']['rate']:5.1f}%  "
          f"BARN score {c['mean_barn_score']:.3f}")

# The environment: the same worlds, observation = scan + goal + previous command.
env = gpc.NavEnv(suite="barn-train", seed=0)
obs, info = env.reset()
total, steps, done = 0.0, 0, False
while not done:
    obs, reward, terminated, truncated, info = env.step(towards_goal(obs))
    total, steps, done = total + reward, steps + 1, terminated or truncated
print(f"{env.map_names[info['map']]}: {steps} steps, reward {total:.2f}, "
      f"reached {info['reached']}, collided {info['collided']}")
