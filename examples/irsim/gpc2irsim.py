#!/usr/bin/env python3
"""gpc2irsim: a gpc map (TOML, docs/semantics.md "Maps") as an IR-SIM 2.12 world (YAML).

Owns the translation of the map format into IR-SIM's world, robot, lidar and obstacle keys.
Every robot number (body radius, speed limits, lidar layout and offset) comes from a compiled
controller's `{"describe": true}` reply, never from a copy of gpc's defaults, so the world fits
the controller it is made for:

    python3 gpc2irsim.py maps/fig6-a.toml --controller ./controller -o fig6-a.yaml

Obstacles: boxes become rectangles, circles circles (IR-SIM makes them 64-gons inscribed in
the circle, so a beam can read up to r(1 - cos(pi/64)) = 0.12 % of r longer), polygons
polygons, walls and the border walls open or closed line strings. IR-SIM's robot is a
differential drive whose `vel_min`/`vel_max` are set to the controller's v and omega limits:
IR-SIM's default of 1 rad/s would clip the controller's turns.
"""

import argparse
import json
import math
import subprocess
import sys
import tomllib

# The map format's robot table (src/sim/map.rs, RobotSection): the names only, no values.
ROBOT_KEYS = ("wheel_radius", "axle_length", "body_radius", "max_wheel_speed", "laser_offset")


class MapError(Exception):
    """A map this converter cannot translate; the message names the file and the key."""


def describe(controller):
    """The controller's self-description: one `{"describe": true}` line through its pipe."""
    out = subprocess.run(
        [controller],
        input='{"describe": true}\n',
        capture_output=True,
        text=True,
        check=False,
    )
    line = out.stdout.strip().splitlines()[:1]
    if out.returncode != 0 or not line or line[0] == "null":
        raise SystemExit(
            f"{controller}: no description (compile it with a gpc that answers "
            f'{{"describe": true}}): {out.stderr.strip()}'
        )
    return json.loads(line[0])


def load_map(path):
    """The map file as a dict (TOML), with a located error if it is not TOML."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise MapError(f"{path}: {e}") from e


def robot_mismatches(m, desc):
    """The map's `[robot]` values that differ from the controller's robot (key, map, controller).

    gpc sim drives the map's robot; the controller was compiled for describe's. If they differ,
    the controller should be compiled with `gpc compile --robot MAP`."""
    robot = m.get("robot", {})
    out = []
    for key in ROBOT_KEYS:
        if key in robot and robot[key] != desc["robot"][key]:
            out.append((key, robot[key], desc["robot"][key]))
    return out


def bounds(m, path):
    world = m.get("world")
    if world is None:
        raise MapError(f"{path}: no [world] table")
    if "size" in world:
        w, h = world["size"]
        return [0.0, 0.0, float(w), float(h)]
    if "bounds" in world:
        return [float(x) for x in world["bounds"]]
    raise MapError(f"{path}: world: missing size or bounds")


def num(x):
    """A number as YAML, shortest round-trip (repr), so nothing is rounded on the way."""
    return repr(float(x))


def nums(v):
    return "[" + ", ".join(num(x) for x in v) + "]"


def circle_polygon(center, radius, sides):
    """A circle as a regular polygon with its vertices on the circle (beams read at most
    radius (1 - cos(pi/sides)) longer than off the true circle)."""
    return [
        [center[0] + radius * math.cos(2 * math.pi * i / sides),
         center[1] + radius * math.sin(2 * math.pi * i / sides)]
        for i in range(sides)
    ]


def world_yaml(m, desc, path="<map>", dt=None, circle_sides=0, noise=None):
    """The IR-SIM YAML for map `m` (a dict) and the controller described by `desc`.

    `circle_sides` > 0 writes circles as polygons of that many sides instead of IR-SIM's
    circles (64-gons), so that IR-SIM's lidar reads them as gpc's exact discs do. `noise`
    (a dict, optional) turns on IR-SIM's own noise: `lidar_std` (m) and `lidar_angle_std`
    (rad) of its lidar's Gaussian range and angle noise, `motion` (bool) its diff-drive's."""
    noise = noise or {}
    lidar_std = float(noise.get("lidar_std", 0.0))
    lidar_angle_std = float(noise.get("lidar_angle_std", 0.0))
    lidar_noisy = lidar_std > 0.0 or lidar_angle_std > 0.0
    x0, y0, x1, y1 = bounds(m, path)
    robot = m.get("robot", {})
    if "start" not in robot:
        raise MapError(f"{path}: robot.start: missing")
    if "goal" not in m or "at" not in m["goal"]:
        raise MapError(f"{path}: goal.at: missing")
    start = robot["start"]
    goal = m["goal"]["at"]
    goal_radius = m["goal"].get("radius", 0.25)
    r = desc["robot"]
    lim = desc["limits"]
    scan = desc["scan"]
    dt = desc["dt"] if dt is None else dt
    # IR-SIM spreads `number` beams evenly from -angle_range/2 (first) to +angle_range/2: gpc's
    # beams in the other order (describe: angle_first is the leftmost).
    angle_range = scan["angle_first"] - scan["angle_last"]
    lines = [
        f"# IR-SIM world converted from {path} by gpc2irsim.py for {desc.get('source') or 'a gpc controller'}.",
        "world:",
        f"  width: {num(x1 - x0)}",
        f"  height: {num(y1 - y0)}",
        f"  offset: {nums([x0, y0])}",
        f"  step_time: {num(dt)}",
        f"  sample_time: {num(dt)}",
        "  collision_mode: 'stop'",
        "  control_mode: 'auto'",
        "",
        "robot:",
        "  - kinematics: {name: 'diff'" + (", noise: True}" if noise.get("motion") else "}"),
        f"    shape: {{name: 'circle', radius: {num(r['body_radius'])}}}",
        f"    state: {nums(start)}",
        f"    goal: {nums([goal[0], goal[1], 0.0])}",
        f"    goal_threshold: {num(goal_radius)}",
        # The controller's limits (describe), not IR-SIM's default 1 m/s and 1 rad/s.
        f"    vel_max: {nums([lim['v'], lim['omega']])}",
        f"    vel_min: {nums([-lim['v'], -lim['omega']])}",
        "    sensors:",
        "      - name: 'lidar2d'",
        "        range_min: 0.0",
        f"        range_max: {num(scan['range'])}",
        f"        angle_range: {num(angle_range)}",
        f"        number: {int(scan['beams'])}",
        f"        noise: {lidar_noisy}",
        *([f"        std: {num(lidar_std)}", f"        angle_std: {num(lidar_angle_std)}"]
          if lidar_noisy else []),
        f"        offset: {nums([r['laser_offset'][0], r['laser_offset'][1], 0.0])}",
        "",
        "obstacle:",
    ]
    count = 0

    def add(shape, state):
        nonlocal count
        count += 1
        lines.append(f"  - shape: {shape}")
        lines.append(f"    state: {nums(state)}")

    if m["world"].get("walls", False):
        border = [[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]
        add("{name: 'linestring', vertices: " + nums2(border) + "}", [0, 0, 0])
    for b in m.get("box", []):
        sx, sy = b["size"]
        add(f"{{name: 'rectangle', length: {num(sx)}, width: {num(sy)}}}",
            [b["center"][0], b["center"][1], b.get("angle", 0.0)])
    for c in m.get("circle", []):
        if circle_sides > 0:
            pts = circle_polygon(c["center"], c["radius"], circle_sides)
            add("{name: 'polygon', vertices: " + nums2(pts) + "}", [0, 0, 0])
        else:
            add(f"{{name: 'circle', radius: {num(c['radius'])}}}",
                [c["center"][0], c["center"][1], 0])
    for p in m.get("polygon", []):
        add("{name: 'polygon', vertices: " + nums2(p["points"]) + "}", [0, 0, 0])
    for w in m.get("wall", []):
        add("{name: 'linestring', vertices: " + nums2(w["points"]) + "}", [0, 0, 0])
    if count == 0:
        lines[-1] = "obstacle: []"
    return "\n".join(lines) + "\n"


def nums2(points):
    return "[" + ", ".join(nums(p) for p in points) + "]"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", help="a gpc map (.toml)")
    ap.add_argument("--controller", required=True,
                    help="a controller compiled by gpc compile (its describe gives the robot)")
    ap.add_argument("-o", "--output", help="the YAML file (default: stdout)")
    ap.add_argument("--circle-sides", type=int, default=0, metavar="N",
                    help="circles as N-gons (e.g. 720) instead of IR-SIM's 64-gon circles")
    a = ap.parse_args(argv)
    desc = describe(a.controller)
    try:
        m = load_map(a.map)
        text = world_yaml(m, desc, a.map, circle_sides=a.circle_sides)
    except MapError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for key, mine, theirs in robot_mismatches(m, desc):
        print(f"warning: {a.map}: robot.{key} = {mine}, but the controller was compiled for "
              f"{theirs}; compile it with `gpc compile --robot {a.map}`", file=sys.stderr)
    if a.output:
        with open(a.output, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
