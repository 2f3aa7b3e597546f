"""Grid datasets from NumPy: same model as the CLI on the same files, errors that name the
map and path, models that go both ways between Python and the CLI, one copy of the
features."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest

import mmp
from conftest import load_json

TRAIN = "examples/nav/train/manifest.json"
TEST_MAP = "examples/nav/test/map0.npy"


def arrays_of(repo, manifest):
    """The manifest's maps as plain NumPy dicts (what a user has in memory)."""
    m = load_json(repo / manifest)
    base = (repo / manifest).parent
    maps = []
    for e in m["maps"]:
        d = {"features": np.load(base / e["features"]), "paths": [np.array(p) for p in e["paths"]]}
        if "blocked" in e:
            d["blocked"] = np.load(base / e["blocked"])
        if "weight" in e:
            d["weight"] = e["weight"]
        maps.append(d)
    return maps, m["feature_names"], m.get("connectivity", 8)


def test_numpy_dataset_trains_to_the_cli_weights(repo, cli, tmp_path):
    maps, names, conn = arrays_of(repo, TRAIN)
    ds = mmp.GridDataset(maps, names, connectivity=conn)
    assert ds.n_maps == len(maps) and ds.feature_names == names
    for algo in ["bundle", "subgradient"]:
        py = mmp.train(ds, algo=algo, iterations=50)
        out = tmp_path / f"{algo}.json"
        cli("train", repo / TRAIN, "--algo", algo, "--iterations", 50, "-o", out, "-q")
        m = load_json(out)
        assert py.weights.tolist() == m["weights"], algo
        assert py.bias == m["bias"] and py.objective == m["objective"]
    # lists of (row, col) tuples and float64 features are accepted too
    as_lists = [
        {**d, "features": d["features"].astype(np.float64), "paths": [list(map(tuple, p)) for p in d["paths"]]}
        for d in maps
    ]
    again = mmp.train(mmp.GridDataset(as_lists, names, connectivity=conn), iterations=50)
    assert again.weights.tolist() == mmp.train(ds, iterations=50).weights.tolist()


def test_models_go_both_ways_between_python_and_the_cli(repo, cli, tmp_path):
    ds = mmp.read_dataset(repo / TRAIN)
    model = mmp.train(ds)
    p = tmp_path / "py_model.json"
    model.save(p)
    out = cli("plan", "--model", p, "--features", repo / TEST_MAP, "--start", "27,7", "--goal", "9,9")
    planned = json.loads(out.stdout)
    path, cost = model.plan(np.load(repo / TEST_MAP), (27, 7), (9, 9))
    assert path.tolist() == planned["path"] and cost == pytest.approx(planned["cost"], rel=1e-12)
    # and a CLI model loads in Python with the same numbers
    q = tmp_path / "cli_model.json"
    cli("train", repo / TRAIN, "-o", q, "-q")
    loaded = mmp.Model.load(q)
    assert loaded.weights.tolist() == model.weights.tolist() and loaded.bias == model.bias
    assert loaded.report["gap"] == model.report["gap"] and loaded.kind == "grid"
    cost_map = loaded.cost_map(np.load(repo / TEST_MAP))
    assert cost_map.shape == (32, 32) and np.all(cost_map > 0)
    assert mmp.plan(cost_map, (27, 7), (9, 9))[1] == pytest.approx(cost, rel=1e-12)


def _square(n=8, d=2):
    f = np.ones((n, n, d), dtype=np.float32)
    return {"features": f, "paths": [np.array([[0, 0], [1, 1], [2, 2]])]}


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda m: m.update(features=np.ones((8, 8), np.float32)), ["maps[1].features", "(H, W, d)"]),
        (lambda m: m["features"].__setitem__((3, 4, 1), np.nan), ["maps[1].features", "NaN"]),
        (lambda m: m["features"].__setitem__((3, 4, 0), -1.0), ["maps[1].features", "≥ 0"]),
        (lambda m: m["paths"].append(np.array([[0, 0], [0, 1], [0, 9]])), ["maps[1].paths[1][2]"]),
        (lambda m: m["paths"].append(np.array([[0, 0], [-1, 0]])), ["maps[1].paths[1][1]", "outside"]),
        (lambda m: m["paths"].append(np.array([1, 2, 3])), ["maps[1].paths[1]", "N×2"]),
        (lambda m: m.update(blocked=np.zeros((4, 4), bool)), ["maps[1].blocked", "shape"]),
        (lambda m: m.update(weight=-1.0), ["maps[1].weight"]),
    ],
)
def test_bad_arrays_raise_value_errors_naming_map_and_path(change, words):
    good, bad = _square(), _square()
    change(bad)
    with pytest.raises(ValueError) as e:
        mmp.GridDataset([good, bad], ["a", "b"])
    for w in words:
        assert w in str(e.value), str(e.value)


def test_other_errors_are_python_exceptions(repo, tmp_path):
    ds = mmp.read_dataset(repo / TRAIN)
    with pytest.raises(ValueError, match="unknown learner"):
        mmp.train(ds, algo="sgd")
    with pytest.raises(ValueError, match="^horizon: applies to grid datasets with algorithm maxent"):
        mmp.train(ds, algo="subgradient", horizon=5)
    missing = str(tmp_path / "missing.json")
    with pytest.raises(OSError, match=re.escape(missing) + ": cannot read"):
        mmp.read_dataset(missing)
    with pytest.raises(OSError, match=re.escape(missing) + ": cannot read"):
        mmp.Model.load(missing)
    model = mmp.train(ds, iterations=3)
    with pytest.raises(ValueError, match="3 .*layers|layers.* 3"):
        model.cost_map(np.ones((4, 4, 3)))
    with pytest.raises(ValueError, match=r"cell \(9, 9\) is outside the 4×4 map"):
        mmp.plan(np.ones((4, 4)), (0, 0), (9, 9))


def test_callback_sees_iterations_and_can_stop(repo):
    ds = mmp.read_dataset(repo / TRAIN)
    seen = []

    def cb(r):
        seen.append(r)
        return r["iteration"] < 4

    m = mmp.train(ds, algo="subgradient", iterations=100, callback=cb)
    assert [r["iteration"] for r in seen] == [1, 2, 3, 4]
    assert m.iterations == 4 and len(seen[0]["weights"]) == 9
    # an exception in the callback stops training and propagates
    with pytest.raises(ZeroDivisionError):
        mmp.train(ds, callback=lambda r: 1 / 0)


def test_keyboard_interrupt_stops_training(repo):
    import os
    import signal
    import threading
    import time

    ds = mmp.read_dataset(repo / "examples/nav/train/manifest.json")
    # a shell that starts us in the background may have set SIGINT to "ignore"; a user at a
    # terminal has Python's own handler, which raises KeyboardInterrupt
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        t = time.time()
        with pytest.raises(KeyboardInterrupt):
            mmp.train(ds, algo="subgradient", iterations=1_000_000, tolerance=0.0)
        assert time.time() - t < 30
    finally:
        signal.signal(signal.SIGINT, previous)


def test_large_map_is_copied_at_most_once(tmp_path):
    """A 4096²×8 float32 map (512 MiB): building the dataset and training add at most one copy
    of the features (plus per-cell planning buffers, a fraction of it). Measured in a fresh
    interpreter: the peak RSS of this one has been raised by earlier tests."""
    script = """
import resource, numpy as np, mmp
rss = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
n, d = 4096, 8
features = np.random.default_rng(0).random((n, n, d), dtype=np.float32)
path = np.array([[i, i] for i in range(0, 200)])
before = rss()
ds = mmp.GridDataset([{"features": features, "paths": [path]}], [f"f{j}" for j in range(d)])
after_dataset = rss()
model = mmp.train(ds, lam=0.01, iterations=2)
print(features.nbytes, before, after_dataset, rss(), model.iterations)
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    size, before, after_dataset, after_train, iterations = map(int, out.stdout.split())
    print(f"features {size / 2**20:.0f} MiB; peak RSS +{(after_dataset - before) / 2**20:.0f} MiB "
          f"after the dataset, +{(after_train - before) / 2**20:.0f} MiB after training")
    # the features themselves are in `before` (generated first): the measure is real
    assert before >= size
    assert after_dataset - before <= 1.05 * size
    # training adds per-cell buffers (cost map, margin map, search state), not feature copies
    assert after_train - before <= 2.0 * size
    assert iterations == 2


def test_generated_terrain():
    train, held_out = mmp.generate_nav(size=32, maps=1, paths=2, test_maps=1, seed=2)
    assert train.n_examples == 2 and held_out.n_maps == 1
    assert train.features(0).shape == (32, 32, 8) and train.features(0).dtype == np.float32
    with pytest.raises(ValueError, match="size|memory|GiB"):
        mmp.generate_nav(size=1_000_000)


def test_waypoint_datasets_train_as_the_cli_does(cli, tmp_path):
    import pickle

    train, _ = mmp.generate_nav(size=32, maps=2, paths=3, test_maps=1, seed=2)
    maps = []
    for k in range(train.n_maps):
        sparse = [np.vstack([p[::6], p[-1:]]) for p in train.paths(k)]
        maps.append({"features": train.features(k), "waypoints": sparse})
    ds = mmp.GridDataset(maps, train.feature_names)
    assert ds.n_examples == 6
    again = pickle.loads(pickle.dumps(ds._inner))
    ds.save(tmp_path / "manifest.json")
    manifest = load_json(tmp_path / "manifest.json")
    assert len(manifest["maps"][0]["waypoints"]) == 3
    py = mmp.train(ds, iterations=40)
    assert py.report["latent"]["waypoint_demos"] == 6
    # the default learner of waypoint data is latent MaxEnt (no completions); an MMP
    # learner completes them by CCCP
    assert py.algorithm == "maxent" and py.report["latent"]["rounds"] == []
    cccp = mmp.train(ds, algo="bundle", lam=0.01, iterations=40)
    assert cccp.algorithm == "bundle" and len(cccp.report["latent"]["rounds"]) >= 1
    cli("train", tmp_path / "manifest.json", "--iterations", 40, "-o", tmp_path / "m.json", "-q")
    assert np.array_equal(py.weights, mmp.Model.load(tmp_path / "m.json").weights)
    assert np.array_equal(mmp.train(mmp.GridDataset._wrap(again), iterations=40).weights, py.weights)
    with pytest.raises(ValueError, match=r"maps\[0\]\.waypoints\[0\]\[1\]"):
        mmp.GridDataset(
            [{"features": train.features(0), "waypoints": [[(1, 1), (1, 1)]]}], train.feature_names
        )


def test_dagger_and_coactive_from_python(cli, repo, tmp_path):
    train, test = mmp.generate_nav(size=32, maps=2, paths=2, test_maps=1, seed=5)
    seen = []
    model, rounds = mmp.dagger(train, test, rounds=2, every=6, callback=seen.append)
    assert [r["round"] for r in rounds] == [0, 1, 2] and len(seen) == 3
    assert rounds[0]["expert_paths"] == 4 and rounds[2]["expert_paths"] > rounds[1]["expert_paths"]
    assert all(r["held_out"] >= 1.0 - 1e-9 for r in rounds)
    # later rounds keep λ per original path: λ_r = λ₀·n₀/n_r
    assert all(abs(r["lambda"] - rounds[0]["lambda"] * 4 / r["aggregate"]) < 1e-12 for r in rounds)
    with pytest.raises(ValueError, match="queries"):
        mmp.dagger(train, rounds=1, queries="sideways")
    # the same loop as the command line, on the same files
    for name, ds in [("train", train), ("test", test)]:
        (tmp_path / name).mkdir()
        ds.save(tmp_path / name / "manifest.json")
    cli("interactive", tmp_path / "train" / "manifest.json", "--mode", "dagger", "--rounds", 2,
        "--every", 6, "--test", tmp_path / "test" / "manifest.json", "-o", tmp_path / "d.json", "-q")
    assert np.array_equal(mmp.Model.load(tmp_path / "d.json").weights, model.weights)
    # with weights of either sign, as `--signed-weights` runs it
    signed, _ = mmp.dagger(train, test, rounds=1, every=6, signed_weights=True)
    cli("interactive", tmp_path / "train" / "manifest.json", "--mode", "dagger", "--rounds", 1,
        "--every", 6, "--test", tmp_path / "test" / "manifest.json", "--signed-weights",
        "-o", tmp_path / "ds.json", "-q")
    assert signed.cost_floor is not None and model.cost_floor is None
    assert np.array_equal(mmp.Model.load(tmp_path / "ds.json").weights, signed.weights)
    # random queries as they come (`--candidates 1`) rather than the most doubted of 16 each
    plain, _ = mmp.dagger(train, test, rounds=1, every=6, candidates=1)
    cli("interactive", tmp_path / "train" / "manifest.json", "--mode", "dagger", "--rounds", 1,
        "--every", 6, "--test", tmp_path / "test" / "manifest.json", "--candidates", 1,
        "-o", tmp_path / "d1.json", "-q")
    assert np.array_equal(mmp.Model.load(tmp_path / "d1.json").weights, plain.weights)
    assert mmp.Model.load(tmp_path / "d1.json").report["dagger"]["candidates"] == 1
    assert model.report["dagger"]["candidates"] == 16
    with pytest.raises(ValueError, match="candidates 4: applies to fresh queries only"):
        mmp.dagger(train, rounds=1, queries="original", candidates=4)
    co_signed, signed_rounds = mmp.coactive(train, rounds=20, signed_weights=True)
    assert co_signed.cost_floor is not None
    assert signed_rounds[-1]["averaged"] == np.concatenate([[co_signed.bias], co_signed.weights]).tolist()
    co, co_rounds = mmp.coactive(train, rounds=40, callback=lambda r: r["round"] < 10)
    assert len(co_rounds) == 10 and co.algorithm == "coactive"
    # stopped after round 10: the model is that round's averaged iterate (bias first), and
    # the first 10 rounds are those of an uninterrupted run
    assert np.concatenate([[co.bias], co.weights]).tolist() == co_rounds[-1]["averaged"]
    _, all_rounds = mmp.coactive(train, rounds=40)
    assert [r["weights"] for r in all_rounds[:10]] == [r["weights"] for r in co_rounds]
    with pytest.raises(ValueError, match="^step 0: must be finite and > 0"):
        mmp.coactive(train, rounds=3, step=0.0)
    with pytest.raises(ValueError, match="dataset: interactive learning takes grid or graph datasets"):
        mmp.coactive(mmp.read_dataset(repo / "examples" / "tabular.json"))


def test_signed_weights_learn_a_track_bonus_as_the_cli_does(cli, tmp_path):
    """A cost that falls with a feature (tracks cheaper than open ground): signed weights give
    the track a negative weight, with the same model as `mmp train --signed-weights`."""
    rng = np.random.default_rng(5)
    maps = []
    for _ in range(3):
        rough = rng.random((20, 20)) ** 3
        track = np.zeros((20, 20))
        track[rng.integers(2, 18), :] = 1.0
        track[:, rng.integers(2, 18)] = 1.0
        cost = 1.0 + 4.0 * rough - 0.8 * track
        maps.append({"features": np.stack([rough, track], axis=-1), "true_cost": cost})
    # the expert: the cheapest paths under the true cost
    paths = [
        [mmp.plan(m["true_cost"], a, b)[0] for a, b in [((0, 0), (19, 19)), ((0, 19), (19, 0))]]
        for m in maps
    ]
    ds = mmp.GridDataset([{**m, "paths": p} for m, p in zip(maps, paths)], ["rough", "track"])
    model = mmp.train(ds, lam=1e-3, signed_weights=True)
    assert model.weights[1] < 0 < model.weights[0]
    assert model.cost_floor is not None and model.cost_floor > 1.0
    assert mmp.train(ds, lam=1e-3).cost_floor is None  # λ given: not cross-validated
    assert mmp.train(ds, lam=1e-3, signed_weights=False).cost_floor is None
    # λ and the signs chosen by cross-validation (6 paths): signed, as the CLI chooses
    auto = mmp.train(ds)
    assert auto.report["sign_selection"]["signed"] is True and auto.cost_floor is not None
    # the CLI trains the same model on the same data written out
    (tmp_path / "data").mkdir()
    ds.save(tmp_path / "data" / "manifest.json")
    out = tmp_path / "cli.json"
    cli("train", tmp_path / "data" / "manifest.json", "--lambda", "0.001", "--signed-weights", "-o", out, "-q")
    m = load_json(out)
    assert m["weights"] == model.weights.tolist() and m["cost_floor"] == model.cost_floor
    # the reward of feature rows is minus the floored cost, as the planner sees it
    rows = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 50.0]])
    raw = model.bias + rows @ model.weights
    assert raw[2] < model.cost_floor
    assert model.reward(rows).tolist() == (-np.maximum(raw, model.cost_floor)).tolist()
    with pytest.raises(TypeError, match="signed_weights: expected True, False or None"):
        mmp.train(ds, signed_weights="yes")
    with pytest.raises(ValueError, match="signed_weights: applies to the linear learners, not algorithm learch"):
        mmp.train(ds, algo="learch", signed_weights=True)
