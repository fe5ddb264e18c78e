"""The module's functions against the gpc binary: `bench` is `gpc bench --json`, `simulate`
is `gpc sim --json` (and its traces `gpc sim --trace`), Python callables are benched, errors
carry gpc's places, and `evolve` runs and stops as `gpc evolve` does."""

import json

import numpy as np
import pytest
from conftest import SMALL, gpc_json

import gpc

TREE = "controllers/recipe.tree"


def test_bench_is_the_binarys_json():
    # recipe-nav fails most episodes, so the comparison covers every outcome.
    controllers = [TREE, "controllers/recipe-nav.tree", "reactive", "dwa"]
    suites = [SMALL, "gen:kind=barn,n=3,seed=1000"]
    got = gpc.bench(controllers, suites)
    args = ["bench", *controllers]
    for s in suites:
        args += ["--suite", s]
    assert got == gpc_json(*args, "--json")
    # Several outcomes, so the comparison says something.
    kinds = {m["outcome"] for s in got["suites"] for c in s["controllers"] for m in c["maps"]}
    assert len(kinds) >= 2, kinds


def test_bench_with_time_and_noise_is_the_binarys_json():
    got = gpc.bench(gpc.load_tree(TREE), SMALL, time=40, noise="real", noise_seeds=2)
    want = gpc_json(
        "bench", TREE, "--suite", SMALL, "--time", "40", "--noise", "real",
        "--noise-seeds", "2", "--json",
    )
    # A Tree object is named by its path, as the binary names the file.
    assert got == want


def test_a_compiled_controller_is_benched_as_by_the_binary(tmp_path):
    import subprocess

    from conftest import BIN

    exe = tmp_path / "controller"
    subprocess.run([str(BIN), "compile", TREE, "-o", str(exe)], check=True, capture_output=True)
    got = gpc.bench(str(exe), SMALL, time=30)
    assert got == gpc_json("bench", str(exe), "--suite", SMALL, "--time", "30", "--json")
    # The same controller as its tree: the compiled path agrees with the JIT.
    tree = gpc.bench(TREE, SMALL, time=30)["suites"][0]["controllers"][0]["maps"]
    assert [m["time"] for m in got["suites"][0]["controllers"][0]["maps"]] == [
        m["time"] for m in tree
    ]


def test_simulate_is_the_binarys_json_and_trace():
    maps = ["maps/fig5-random.toml", "maps/barn/barn_10.json"]
    got = gpc.simulate(TREE, maps, time=20, trace=True)
    args = ["sim", TREE, "--map", *maps, "--time", "20"]
    traces = [r.pop("trace") for r in got]
    assert got == gpc_json(*args, "--json")
    # The traces are `gpc sim --trace`'s CSV, number for number (shortest round-trip text).
    import subprocess
    import tempfile

    from conftest import BIN, ROOT

    with tempfile.TemporaryDirectory() as d:
        subprocess.run([str(BIN), *args, "--trace", f"{d}/t.csv"], check=True, cwd=ROOT,
                       capture_output=True)
        for i, t in enumerate(traces):
            with open(f"{d}/t-{i}.csv") as f:
                lines = [l for l in f if not l.startswith("#")][1:]
            csv = np.array([[float(x) for x in l.split(",")] for l in lines])
            cols = ["t", "x", "y", "theta", "wheel_l", "wheel_r", "laser_min", "goal_dist"]
            for k, c in enumerate(cols):
                np.testing.assert_array_equal(t[c], csv[:, k])
            np.testing.assert_array_equal(t["contact"], csv[:, 8].astype(bool))
            assert len(t["x"]) == got[i]["episode"]["steps"] + 1


def test_a_python_callable_is_benched():
    def straight(obs):
        return np.array([0.25, 0.0], dtype=np.float32)

    class Spinner:
        resets = 0

        def reset(self):
            Spinner.resets += 1

        def __call__(self, obs):
            return [0.0, 1.0]

    r = gpc.bench([straight, gpc.Policy(Spinner(), name="spin", action="unit")], SMALL, time=20)
    straight_r, spin = r["suites"][0]["controllers"]
    assert (straight_r["controller"], spin["controller"]) == ("straight", "spin")
    # Turning on the spot never reaches a goal nor hits anything.
    assert spin["timeout"]["count"] == 6 and Spinner.resets == 6
    assert straight_r["collision"]["count"] > 0
    # The same as a compiled constant: a tree answering the same wheel speeds would do the
    # same; here the env, which shares the rules, drives it.
    env = gpc.NavEnv(SMALL, time=20)
    for i, m in enumerate(straight_r["maps"]):
        env.reset(options={"map": i})
        done = False
        while not done:
            _, _, term, trunc, info = env.step(straight(None))
            done = term or trunc
        assert info["collided"] == m["collided"] and info["reached"] == m["reached"]


def test_a_policys_exception_is_raised_and_a_bad_answer_named():
    def broken(obs):
        raise RuntimeError("policy bug")

    with pytest.raises(RuntimeError, match="policy bug"):
        gpc.bench(broken, SMALL, time=5)
    with pytest.raises(ValueError, match="two numbers"):
        gpc.simulate(lambda o: [1.0, 2.0, 3.0], "maps/fig5-random.toml", time=2)
    with pytest.raises(TypeError):
        gpc.bench([42], SMALL)


def test_errors_carry_gpcs_places(tmp_path):
    bad = tmp_path / "bad.cfg"
    good = (gpc.load_grammar("grammars/nav.cfg").path).read_text()
    lines = good.splitlines()
    # A production naming a non-terminal that does not exist, on a known line.
    k = next(i for i, l in enumerate(lines) if "::=" in l)
    lines.insert(k + 1, "R ::= nosuchop R;")
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(gpc.GpcError) as e:
        gpc.load_grammar(bad)
    err = e.value
    assert err.path == str(bad) and err.line == k + 2 and err.col >= 1
    assert f"--> {bad}:{k + 2}:" in str(err)
    assert all(len(p) == 4 for p in err.locations)

    m = tmp_path / "bad.toml"
    m.write_text('name = "x"\n[world]\nsize = [4.0, "a"]\n')
    with pytest.raises(gpc.GpcError) as e:
        gpc.load_map(m)
    assert (e.value.line, e.value.col) == (3, 14)

    t = tmp_path / "bad.tree"
    t.write_text('# gpc tree\ngrammar = "nav"\n---\nplusNumber(wheels, nosuch)\n')
    with pytest.raises(gpc.GpcError) as e:
        gpc.load_tree(t, grammar="grammars/nav.cfg")
    assert e.value.line == 4

    with pytest.raises(gpc.GpcError, match="unknown key"):
        gpc.bench("dwa", "gen:kind=mixed,bogus=1")
    with pytest.raises(gpc.GpcError) as e:
        gpc.load_map(tmp_path / "missing.toml")
    assert e.value.line is None and "missing.toml" in str(e.value)


def test_evolve_runs_reports_each_generation_and_is_deterministic(tmp_path):
    settings = {
        "name": "tiny",
        "grammar": "grammars/nav.cfg",
        "maps": ["maps/fig5-random.toml"],
        "population": 8,
        "generations": 3,
        "t_sim": 5.0,
        "seed": 4,
    }
    seen = []
    out = gpc.evolve(settings, out=tmp_path / "a", progress=False, callback=seen.append)
    assert [s["generation"] for s in seen] == [1, 2, 3]
    best = (tmp_path / "a" / "best.tree").read_text()
    gpc.evolve(settings, out=tmp_path / "b", progress=False)
    assert (tmp_path / "b" / "best.tree").read_text() == best
    assert out == str(tmp_path / "a")
    assert gpc.load_tree(tmp_path / "a" / "best.tree").generation is not None
    # A callback answering False stops the run; resume continues it to the same end.
    gpc.evolve(settings, out=tmp_path / "c", progress=False, callback=lambda s: False)
    stats = (tmp_path / "c" / "stats.csv").read_text().splitlines()
    assert len(stats) == 3  # header, generation 0, generation 1
    gpc.evolve(resume=tmp_path / "c", progress=False)
    assert (tmp_path / "c" / "best.tree").read_text() == best
    with pytest.raises(gpc.GpcError, match="population"):
        gpc.evolve({**settings, "population": 0}, out=tmp_path / "d", progress=False)


def test_loaders_describe_what_they_load():
    g = gpc.load_grammar("grammars/nav.cfg")
    assert g.name == "nav" and "minDS" in g.summary()
    t = gpc.load_tree(TREE)
    assert t.size > 10 and str(t).startswith("plusMinus(")
    m = gpc.load_map("maps/barn/barn_10.json")
    assert m["name"] == "barn_10" and len(m["start"]) == 3
    assert [x["name"] for x in gpc.suite("gen:kind=maze,n=2,seed=5")] == [
        x["name"] for x in gpc.suite("gen:kind=maze,n=2,seed=5")
    ]
    s = gpc.scan("maps/fig5-random.toml", (0.6, 0.6, 0.785))
    ref = gpc_json("scan", "--map", "maps/fig5-random.toml", "--pose", "0.6,0.6,0.785", "--json")
    np.testing.assert_array_equal(s, np.array(ref))
    assert json.loads(json.dumps(gpc.DEFAULT_REWARD))["goal"] == 10.0
