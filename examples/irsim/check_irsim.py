#!/usr/bin/env python3
"""check_irsim: the IR-SIM client test that check.sh runs (CI, after cargo test).

Owns the comparison of one episode in gpc sim with the same compiled controller in IR-SIM.
Checks, each a failure if it does not hold:

- the converted world is right side up: IR-SIM's first lidar scan, reversed, is gpc's scan at
  the start pose (up to IR-SIM's 64-gon circles, `SCAN_TOLERANCE`);
- the controller reaches the goal without a collision in gpc sim and in IR-SIM;
- the two lidar routes (`ranges`, and `scan` with scan_order "ccw") give the same episode;
- the final positions agree within `FINAL_TOLERANCE`;
- with circles as 720-gons and gpc's exact arcs in place of IR-SIM's Euler step, the whole path
  agrees within `EXACT_TOLERANCE`: the converter, the scan order, the goal's frame and the
  twist conversions are right, and what is left above is integration and circle geometry.

Also measured (README.md has the figures): the drift of Euler integration alone, open loop
(gpc's own commands replayed with Euler steps) and closed loop (720-gon circles, Euler).
Prints one JSON object and `irsim: N passed, N failed`; exits 1 if a check fails.
"""

import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_irsim  # noqa: E402

# IR-SIM's circles are 64-gons inscribed in the circle: a beam reads up to
# r (1 - cos(pi/64)) = 0.42 mm longer for r = 0.35 m, more where it grazes (measured 1.6 mm on
# fig6-a's first scan); walls and boxes agree to 1e-9 m.
SCAN_TOLERANCE = 0.01
# Final positions of gpc sim and IR-SIM (m). Measured on fig6-a with
# controllers/fig6-reacher.tree: 12.8 mm (README.md); four times that is left for another
# libm or shapely, a tenth of what a mirrored scan or a wrongly scaled robot gives.
FINAL_TOLERANCE = 0.05
# IR-SIM with exact arcs and 720-gon circles against gpc sim, at every step (m): measured
# 4 µm, from the 720-gons' 3 µm.
EXACT_TOLERANCE = 0.001
CIRCLE_SIDES = 720


def read_trace(path):
    """gpc sim --trace: the rows after the `#` comment lines, as floats."""
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(rows)]


def euler_replay(trace, desc):
    """gpc's own commands replayed with IR-SIM's Euler step, against gpc's exact-arc poses:
    the largest and the final position difference (m), integration alone, open loop."""
    r = desc["robot"]
    x, y, th = trace[0]["x"], trace[0]["y"], trace[0]["theta"]
    dt = desc["dt"]
    worst = 0.0
    for row, nxt in zip(trace, trace[1:]):
        v = r["wheel_radius"] * 0.5 * (row["wheel_l"] + row["wheel_r"])
        w = r["wheel_radius"] * (row["wheel_r"] - row["wheel_l"]) / r["axle_length"]
        x, y, th = x + v * math.cos(th) * dt, y + v * math.sin(th) * dt, th + w * dt
        worst = max(worst, math.hypot(x - nxt["x"], y - nxt["y"]))
    return {"max": worst, "final": math.hypot(x - trace[-1]["x"], y - trace[-1]["y"])}


def apart(res, trace):
    """Position differences of an IR-SIM run and gpc's trace: largest at a common step, final."""
    d = [math.hypot(p[0] - r["x"], p[1] - r["y"]) for p, r in zip(res["poses"], trace)]
    last = res["poses"][-1]
    final = math.hypot(last[0] - trace[-1]["x"], last[1] - trace[-1]["y"])
    return {"max": max(d + [final]), "final": final, "steps": res["steps"]}


def first_scan(controller, map_path, desc, circle_sides):
    """IR-SIM's lidar at the map's start, as a list (counter-clockwise)."""
    m = run_irsim.gpc2irsim.load_map(map_path)
    env = run_irsim.make_env(m, desc, map_path, run_irsim.RunOptions(circle_sides=circle_sides))
    return [float(x) for x in env.get_lidar_scan()["ranges"]]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", required=True, help="compiled with --drive twist")
    ap.add_argument("--map", required=True)
    ap.add_argument("--gpc-json", required=True, help="gpc sim --json of the same tree")
    ap.add_argument("--gpc-trace", required=True, help="gpc sim --trace of the same tree")
    ap.add_argument("--gpc-scan", required=True, help="gpc scan --json at the map's start")
    ap.add_argument("--time", type=float, default=60.0)
    a = ap.parse_args(argv)

    checks = []

    def check(name, ok, detail):
        checks.append({"check": name, "ok": bool(ok), "detail": detail})

    with open(a.gpc_json) as f:
        gpc = json.load(f)[0]["episode"]
    trace = read_trace(a.gpc_trace)
    with open(a.gpc_scan) as f:
        gpc_scan = json.load(f)
    ctl = run_irsim.Controller(a.controller)
    desc = ctl.ask({"describe": True})
    ctl.close()

    ranges = first_scan(a.controller, a.map, desc, 0)
    diff = max(abs(p - q) for p, q in zip(reversed(ranges), gpc_scan))
    mirrored = max(abs(p - q) for p, q in zip(ranges, gpc_scan))
    check("first scan, reversed, is gpc's", len(ranges) == len(gpc_scan)
          and diff <= SCAN_TOLERANCE, {"max_diff_m": diff, "if_not_reversed_m": mirrored})

    def episode(**kw):
        opts = run_irsim.RunOptions(time_limit=a.time, record=True, **kw)
        return run_irsim.run(a.controller, a.map, opts)

    plain = episode()
    by_scan = episode(route="scan")
    euler720 = episode(circle_sides=CIRCLE_SIDES)
    exact = episode(circle_sides=CIRCLE_SIDES, exact_arc=True)

    gp = gpc["final_pose"]
    check("gpc sim reaches the goal without a collision",
          gpc["reached"] and gpc["collisions"] == 0,
          {"time": gpc["time_to_goal"], "steps": gpc["steps"], "collisions": gpc["collisions"],
           "final_pose": [gp["x"], gp["y"], gp["theta"]]})
    check("IR-SIM reaches the goal without a collision",
          plain["reached"] and not plain["collision"],
          {k: plain[k] for k in ("time", "steps", "collision", "final_pose")})
    check("ranges and scan_order ccw give the same episode",
          by_scan == {**plain, "route": "scan"},
          {"scan_route_final_pose": by_scan["final_pose"]})
    drift = apart(plain, trace)
    check(f"final positions within {FINAL_TOLERANCE} m", drift["final"] <= FINAL_TOLERANCE, drift)
    exact_drift = apart(exact, trace)
    check(f"exact arcs and {CIRCLE_SIDES}-gons: every step within {EXACT_TOLERANCE} m",
          exact["reached"] and exact_drift["max"] <= EXACT_TOLERANCE, exact_drift)

    failed = [c for c in checks if not c["ok"]]
    report = {
        "map": a.map,
        "controller": desc.get("source"),
        "checks": checks,
        "drift_m": {
            "irsim_vs_gpc": drift,
            "euler_alone_open_loop": euler_replay(trace, desc),
            f"euler_alone_closed_loop_{CIRCLE_SIDES}_gons": apart(euler720, trace),
            f"exact_arc_{CIRCLE_SIDES}_gons": exact_drift,
        },
    }
    print(json.dumps(report, indent=2))
    print(f"irsim: {len(checks) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
