#!/usr/bin/env python3
"""Control steps per second of IR-SIM 2.12, irsim-x and gpc on the peer worlds, in one run.

Both worlds of the shared peer benchmark (`rects`, `circles`: same obstacles, start, goal and
680-beam 240° 5.6 m lidar in IR-SIM's YAML and gpc's TOML) are run from their start by each
simulator, and the table gives steps per second per control step (the lidar is cast every
step) and gpc's ratio to each peer. See README.md for set-up, method and caveats.

    python3 benches/peers/compare.py [--setup] [--worlds DIR] [--seconds S]

Each IR-SIM flavour runs in its own virtual environment (irsim-x installs a package named
`irsim` too, over IR-SIM's): `.venv` (ir-sim==2.12.0) and `.venv-x` (irsim-x), both beside this
script; `--setup` creates them. gpc runs as the release build of `examples/peer_steps.rs`.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
PEERS = {
    "IR-SIM 2.12": (".venv", ["ir-sim==2.12.0"]),
    "irsim-x": (".venv-x", ["irsim-x"]),
}
WORLDS = ("rects", "circles")


def worker(yaml_path, seconds, batch):
    """Runs inside a peer's venv: batches of up to `batch` timed `env.step()` calls from the
    start (the environment is reset, untimed, when the robot arrives), until `seconds` of
    stepping; prints the per-batch rates and the lidar scan at the start pose."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import irsim

    env = irsim.make(yaml_path, display=False, log_level="ERROR")
    scan = env.get_lidar_scan()
    first = [float(r) for r in scan["ranges"]]
    rates, total, steps = [], 0.0, 0
    while total < seconds or len(rates) < 3:
        t_batch, n = 0.0, 0
        while n < batch:
            t = time.perf_counter()
            env.step()
            t_batch += time.perf_counter() - t
            n += 1
            if env.done():
                env.reset()
                break
        rates.append(n / t_batch)
        total += t_batch
        steps += n
    print(json.dumps({
        "rates": rates,
        "steps": steps,
        "angle_min": scan["angle_min"],
        "angle_increment": scan["angle_increment"],
        "scan": first,
    }))


def run_peer(name, yaml_path, seconds, batch):
    venv, _ = PEERS[name]
    py = os.path.join(HERE, venv, "bin", "python")
    if not os.path.exists(py):
        return {"error": f"{venv} missing (run with --setup)"}
    env = dict(os.environ, MPLBACKEND="Agg")
    cmd = [py, os.path.abspath(__file__), "--worker", yaml_path,
           "--seconds", str(seconds), "--batch", str(batch)]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    lines = [l for l in p.stdout.splitlines() if l.startswith("{")]
    if p.returncode != 0 or not lines:
        return {"error": (p.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(lines[-1])


def run_gpc(toml_path, seconds):
    exe = os.path.join(REPO, "target", "release", "examples", "peer_steps")
    p = subprocess.run([exe, toml_path, "--seconds", str(seconds), "--scan"],
                       capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def setup():
    for name, (venv, pkgs) in PEERS.items():
        path = os.path.join(HERE, venv)
        print(f"setting up {name} in {path}", flush=True)
        subprocess.run([sys.executable, "-m", "venv", path], check=True)
        r = subprocess.run([os.path.join(path, "bin", "pip"), "install", "-q", *pkgs])
        if r.returncode != 0:
            print(f"  {name} did not install; the table will say so", flush=True)


def fmt(x):
    return "-" if x is None else f"{x:,.0f}" if x >= 100 else f"{x:.1f}"


def scan_diff(gpc_scan, peer):
    """gpc's start scan (leftmost beam first) against a peer's (counter-clockwise from
    −120°): largest difference over beams where both see something, and beams where only one
    does. Only meaningful when the peer's beams are gpc's (IR-SIM: 240°/679 apart)."""
    g = list(reversed(gpc_scan))
    p = peer["scan"]
    both = [abs(a - b) for a, b in zip(g, p) if a < 5.6 - 1e-9 and b < 5.6 - 1e-9]
    only = sum((a < 5.6 - 1e-9) != (b < 5.6 - 1e-9) for a, b in zip(g, p))
    return (max(both) if both else 0.0), only


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--setup", action="store_true", help="create the two venvs first")
    ap.add_argument("--worlds", default=os.path.join(REPO, "..", "shared", "benchmarks", "peers"))
    ap.add_argument("--seconds", type=float, default=6.0, help="stepping time per simulator")
    ap.add_argument("--no-build", action="store_true", help="do not build the gpc example")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--batch", type=int, default=20, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        worker(a.worker, a.seconds, a.batch)
        return
    if a.setup:
        setup()
    if not a.no_build:
        subprocess.run(["cargo", "build", "--release", "--example", "peer_steps"],
                       cwd=REPO, check=True)
    rows = []
    for w in WORLDS:
        yaml_path = os.path.join(a.worlds, f"{w}_lidar.yaml")
        toml_path = os.path.join(a.worlds, f"{w}.toml")
        res = {}
        for name in PEERS:
            print(f"{w}: {name} ...", file=sys.stderr, flush=True)
            res[name] = run_peer(name, yaml_path, a.seconds, 20)
        print(f"{w}: gpc ...", file=sys.stderr, flush=True)
        res["gpc"] = run_gpc(toml_path, a.seconds)
        rows.append((w, res))

    def rate(r, how):
        if "error" in r:
            return None
        if "rates" in r:
            v = sorted(r["rates"])
            return v[-1] if how == "best" else statistics.median(v)
        return r["steps_per_s_best"] if how == "best" else r["steps_per_s_median"]

    names = list(PEERS) + ["gpc"]
    print()
    print("Control steps per second (lidar every step); median of timed batches, best in "
          "brackets; ratios of medians.")
    head = ["world"] + names + [f"gpc / {n}" for n in PEERS]
    table = []
    for w, res in rows:
        med = {n: rate(res[n], "median") for n in names}
        best = {n: rate(res[n], "best") for n in names}
        cells = [w]
        for n in names:
            cells.append("not run" if med[n] is None else f"{fmt(med[n])} [{fmt(best[n])}]")
        for n in PEERS:
            cells.append("-" if med[n] is None else f"{med['gpc'] / med[n]:,.0f}x")
        table.append(cells)
    widths = [max(len(str(r[i])) for r in [head] + table) for i in range(len(head))]
    for r in [head] + table:
        print("  ".join(str(c).ljust(widths[i]) for i, c in enumerate(r)))
    print()
    for w, res in rows:
        for n in PEERS:
            r = res[n]
            if "error" in r:
                print(f"{w}: {n}: not run: {r['error']}")
                continue
            inc = r["angle_increment"]
            same = abs(inc - 4.18879 / 679) < 1e-6
            if same:
                d, only = scan_diff(res["gpc"]["scan"], r)
                print(f"{w}: {n}: start scan vs gpc: largest range difference {d * 1000:.2f} mm, "
                      f"{only} beams see a return in only one of them")
            else:
                print(f"{w}: {n}: beams {inc:.6f} rad apart (gpc: {4.18879 / 679:.6f}), so its "
                      "scan is not compared beam by beam")


if __name__ == "__main__":
    main()
