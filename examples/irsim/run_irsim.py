#!/usr/bin/env python3
"""run_irsim: drive a gpc-compiled controller in IR-SIM 2.12 on a gpc map; report as JSON.

Owns the loop between IR-SIM and a controller's JSON-lines pipe (docs/compile.md):

1. spawn the controller (built with `gpc compile --drive twist`) and ask `{"describe": true}`;
2. convert the map to an IR-SIM world with gpc2irsim.py, with the speed limits, body and lidar
   from that description;
3. each control step: the goal in the robot frame and IR-SIM's lidar (`ranges`, counter-
   clockwise from angle_min = -120 deg, as a ROS LaserScan) go to the controller with the
   previous command (`twist`); its answer `[v, omega]` goes to `env.step`;
4. stop at the goal (gpc's rule: the centre within the goal radius, tested after each move),
   at IR-SIM's collision flag, or at the time limit; print one JSON object: reached,
   collision, time, steps, final pose, final distance.

    .venv/bin/python run_irsim.py ./controller ../../maps/fig6-a.toml --time 60

IR-SIM integrates with Euler steps (x += v cos(theta) dt, theta += omega dt), gpc along exact
arcs, so the two paths drift apart while the robot turns; README.md gives the size.
"""

import argparse
import contextlib
import dataclasses
import io
import json
import math
import os
import subprocess
import sys
import tempfile

# IR-SIM imports matplotlib; without a display, the non-interactive backend.
os.environ.setdefault("MPLBACKEND", "Agg")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gpc2irsim  # noqa: E402  (beside this file)


@dataclasses.dataclass
class RunOptions:
    """How one episode is run."""

    time_limit: float = 30.0
    # "ranges": the lidar as a LaserScan's fields; "scan": as scan with scan_order "ccw".
    route: str = "ranges"
    # Show IR-SIM's window (needs a display).
    display: bool = False
    # Also write the converted world here.
    world_out: str | None = None
    # Return the pose at the start of every step and the final pose under "poses".
    record: bool = False
    # Circles as polygons of this many sides (gpc2irsim.world_yaml); 0: IR-SIM's circles.
    circle_sides: int = 0
    # A diagnostic: replace IR-SIM's Euler step by gpc's exact arc, to tell integration from
    # everything else (the world, the scan, the protocol).
    exact_arc: bool = False
    # IR-SIM's own noise (gpc2irsim.world_yaml): lidar range and angle σ, diff-drive noise.
    lidar_std: float = 0.0
    lidar_angle_std: float = 0.0
    motion_noise: bool = False
    # The seed of NumPy's global generator, which IR-SIM's noise draws from.
    seed: int = 0


class Controller:
    """A compiled controller behind its pipe: one request line, one answer line."""

    def __init__(self, path):
        self.proc = subprocess.Popen(
            [path], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1
        )
        self.path = path

    def ask(self, obj):
        self.proc.stdin.write(json.dumps(obj, allow_nan=False) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise SystemExit(f"{self.path}: the controller exited (status {self.proc.wait()})")
        answer = json.loads(line)
        if answer is None:
            raise SystemExit(f"{self.path}: refused a line (its message is on stderr)")
        return answer

    def close(self):
        self.proc.stdin.close()
        return self.proc.wait()


def import_irsim(display=False):
    """IR-SIM, imported quietly: at import it prints each matplotlib backend it fails to load
    on stdout, which would mix with our JSON; without a display they are of no interest."""
    with contextlib.redirect_stdout(sys.stderr if display else io.StringIO()):
        import irsim
    return irsim


def exact_arc_step(state, velocity, step_time, noise=False, alpha=None):
    """gpc's motion (src/sim/motion.rs) in IR-SIM's differential_kinematics signature: the
    chord v t sinc(omega t / 2) in the direction theta + omega t / 2, theta += omega t."""
    import numpy as np

    v, w = float(velocity[0, 0]), float(velocity[1, 0])
    x, y, theta = (float(state[i, 0]) for i in range(3))
    half = 0.5 * w * step_time
    chord = v * step_time * (math.sin(half) / half if half != 0.0 else 1.0)
    return np.array([[x + chord * math.cos(theta + half)],
                     [y + chord * math.sin(theta + half)],
                     [theta + w * step_time]])


def robot_frame(state, goal):
    """The goal in the robot frame (x forward, y left), as gpc's simulator computes it."""
    x, y, theta = (float(v) for v in state[:3])
    s, c = math.sin(theta), math.cos(theta)
    dx, dy = goal[0] - x, goal[1] - y
    return [c * dx + s * dy, -s * dx + c * dy]


def json_numbers(values):
    """IR-SIM's ranges for JSON: non-finite values as the controller's "inf"/"NaN" strings."""
    out = []
    for r in values:
        r = float(r)
        out.append(r if math.isfinite(r) else ("NaN" if r != r else ("inf" if r > 0 else "-inf")))
    return out


_EULER_STEP = []  # IR-SIM's own differential_kinematics, kept while exact_arc replaces it


def make_env(m, desc, map_path, opts):
    """The IR-SIM environment for map `m` and the controller described by `desc`."""
    irsim = import_irsim(opts.display)
    import irsim.lib.handler.kinematics_handler as handler

    if not _EULER_STEP:
        _EULER_STEP.append(handler.differential_kinematics)
    # IR-SIM looks the function up at each step: the choice holds until the next make_env.
    handler.differential_kinematics = exact_arc_step if opts.exact_arc else _EULER_STEP[0]
    noise = {"lidar_std": opts.lidar_std, "lidar_angle_std": opts.lidar_angle_std,
             "motion": opts.motion_noise}
    yaml = gpc2irsim.world_yaml(m, desc, map_path, circle_sides=opts.circle_sides, noise=noise)
    import numpy as np

    np.random.seed(opts.seed)
    with tempfile.TemporaryDirectory() as tmp:
        world = opts.world_out or os.path.join(tmp, "world.yaml")
        with open(world, "w") as f:
            f.write(yaml)
        return irsim.make(world, display=opts.display, log_level="ERROR")


def run(controller_path, map_path, opts=None):
    """One episode of the controller in IR-SIM on the map; the result as a dict."""
    opts = opts or RunOptions()
    ctl = Controller(controller_path)
    desc = ctl.ask({"describe": True})
    if desc.get("output") != "twist":
        raise SystemExit(
            f"{controller_path}: answers {desc.get('output')}; compile it with --drive twist"
        )
    m = gpc2irsim.load_map(map_path)
    for key, mine, theirs in gpc2irsim.robot_mismatches(m, desc):
        print(f"warning: {map_path}: robot.{key} = {mine}, the controller's is {theirs}",
              file=sys.stderr)
    env = make_env(m, desc, map_path, opts)
    robot = env.robot
    goal = [float(v) for v in m["goal"]["at"]]
    goal_radius = float(m["goal"].get("radius", 0.25))
    dt = float(desc["dt"])
    steps_max = math.ceil(opts.time_limit / dt - 1e-9)

    def distance():
        s = robot.state
        return math.hypot(goal[0] - float(s[0, 0]), goal[1] - float(s[1, 0]))

    # A fresh process starts with its timers cleared, as an episode does; in1 starts at 0.
    prev = [0.0, 0.0]
    poses = []
    k = 0
    reached, collision = distance() <= goal_radius, False
    while not reached and not collision and k < steps_max:
        if opts.record:
            poses.append([float(v) for v in robot.state[:3, 0]])
        scan = env.get_lidar_scan()
        line = {"twist": prev, "goal": robot_frame(robot.state[:, 0], goal), "dt": dt}
        if opts.route == "ranges":
            line.update(
                ranges=json_numbers(scan["ranges"]),
                angle_min=float(scan["angle_min"]),
                angle_max=float(scan["angle_max"]),
                angle_increment=float(scan["angle_increment"]),
                range_min=float(scan["range_min"]),
                range_max=float(scan["range_max"]),
            )
        else:
            line.update(scan=json_numbers(scan["ranges"]), scan_order="ccw")
        v, w = ctl.ask(line)
        env.step([v, w])
        if opts.display:
            env.render()
        prev = [v, w]
        k += 1
        reached = distance() <= goal_radius
        collision = bool(robot.collision_flag)
    s = robot.state[:3, 0]
    status = ctl.close()
    if opts.display:
        env.end(0)
    final = [float(v) for v in s]
    return {
        **({"poses": poses + [final]} if opts.record else {}),
        "controller": desc.get("source"),
        "map": map_path,
        "route": opts.route,
        "reached": reached,
        "collision": collision,
        "time": k * dt if reached else None,
        "steps": k,
        "final_pose": final,
        "final_distance": distance(),
        "controller_status": status,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("controller", help="built with gpc compile --drive twist")
    ap.add_argument("map", help="a gpc map (.toml)")
    ap.add_argument("--time", type=float, default=30.0, help="time limit in seconds (30)")
    ap.add_argument("--route", choices=["ranges", "scan"], default="ranges",
                    help="send the lidar as a LaserScan's ranges (default) or as scan with "
                         "scan_order ccw; both read the same beams")
    ap.add_argument("--circle-sides", type=int, default=0, metavar="N",
                    help="circles as N-gons (e.g. 720) instead of IR-SIM's 64-gon circles")
    ap.add_argument("--exact-arc", action="store_true",
                    help="diagnostic: move along gpc's exact arcs instead of Euler steps")
    ap.add_argument("--lidar-std", type=float, default=0.0, metavar="M",
                    help="IR-SIM's lidar range noise, σ in metres (0: off)")
    ap.add_argument("--lidar-angle-std", type=float, default=0.0, metavar="RAD",
                    help="IR-SIM's lidar angle noise, σ in radians (0: off)")
    ap.add_argument("--motion-noise", action="store_true", help="IR-SIM's diff-drive noise")
    ap.add_argument("--seed", type=int, default=0, help="seed of IR-SIM's noise (0)")
    ap.add_argument("--display", action="store_true", help="show IR-SIM's window")
    ap.add_argument("--world-out", help="also keep the converted IR-SIM world here")
    a = ap.parse_args(argv)
    opts = RunOptions(time_limit=a.time, route=a.route, display=a.display,
                      world_out=a.world_out, circle_sides=a.circle_sides,
                      exact_arc=a.exact_arc, lidar_std=a.lidar_std,
                      lidar_angle_std=a.lidar_angle_std, motion_noise=a.motion_noise,
                      seed=a.seed)
    print(json.dumps(run(a.controller, a.map, opts)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
