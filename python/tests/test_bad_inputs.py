"""What a Python user meets first: every argument is converted as NumPy users expect, and
every wrong one raises TypeError/ValueError naming the argument or field (one row per
case of the first-contact report). No gymnasium needed: a toy-text-like env is built here."""

import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import mmp

TRAIN = "examples/nav/train/manifest.json"


@pytest.fixture(scope="module")
def grid():
    from conftest import REPO

    ds = mmp.read_dataset(REPO / TRAIN)
    return ds, mmp.train(ds, lam=0.01, iterations=20)


def chain():
    """0 → 1 → 2 (terminal), two actions: 0 moves on, 1 stays."""
    t = np.array([[0, 0, 1, 1.0], [0, 1, 0, 1.0], [1, 0, 2, 1.0], [1, 1, 1, 1.0]])
    f = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    return t, f


# --- arrays in the forms NumPy users pass ------------------------------------------------


def test_solve_takes_lists_ints_and_float32():
    t = [[0, 0, 1, 1], [1, 0, 2, 1]]  # ints, as lists
    r = np.ones((3, 1), np.float32)
    v, pi = mmp.solve(t, r, 0.5, terminals=[2])
    assert v.tolist() == [1.5, 1.0, 0.0] and pi.tolist() == [0, 0, -1]
    v2, _ = mmp.solve(np.array(t), [[1], [1], [1]], 0.5, terminals=np.array([2], np.int32))
    assert v2.tolist() == v.tolist()


def test_plan_and_model_methods_take_lists_ints_and_masks(grid, repo):
    ds, model = grid
    features = np.load(repo / "examples/nav/test/map0.npy")
    blocked = np.load(repo / "examples/nav/test/map0_blocked.npy")
    ref, cost = model.plan(features, (27, 7), (9, 9), blocked=blocked)
    for start, mask in [([27, 7], blocked.astype(np.int64)), (np.array([27, 7]), blocked.tolist())]:
        p, c = model.plan(features.astype(np.float64), start, [9, 9], blocked=mask)
        assert p.tolist() == ref.tolist() and c == cost
    costs = np.ones((5, 5), dtype=np.int64)  # an int cost map
    path, c = mmp.plan(costs, [0, 0], (4, 4))
    assert len(path) == 5 and c == pytest.approx(4 * np.sqrt(2))
    assert mmp.plan(costs.tolist(), (0, 0), (0, 4))[1] == pytest.approx(4.0)


def test_a_grid_model_reward_is_minus_its_cost(grid, repo):
    _, model = grid
    features = np.load(repo / "examples/nav/test/map0.npy")
    rows = features.reshape(-1, features.shape[2])
    reward = model.reward(rows)
    assert np.allclose(reward, -model.cost_map(features).reshape(-1))
    assert np.allclose(model.reward(rows.tolist()), reward)


# --- wrong arguments, named ----------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(iterations=-5), "iterations"),
        (dict(iterations=10**30), "iterations"),
        (dict(iterations=2.5), "iterations"),
        (dict(threads=-1), "threads"),
        (dict(threads=0), "threads"),
        (dict(seed=-1), "seed"),
        (dict(checkpoint_every=-1), "checkpoint_every"),
        (dict(lam="big"), "lam"),
        (dict(lam=float("nan")), "lam"),
        (dict(horizon=-3), "horizon"),
        (dict(algo=3), "algo"),
        (dict(select="yes"), "select"),
    ],
)
def test_training_options_are_range_checked_by_name(grid, kwargs, word):
    ds, _ = grid
    with pytest.raises((TypeError, ValueError), match=word):
        mmp.train(ds, **kwargs)


def test_library_errors_name_keyword_arguments_not_flags(grid):
    """Ranges the library checks (not the conversion layer) come back naming the keyword
    argument a Python user passed: ``lam``, not the command line's ``--lambda``."""
    ds, _ = grid
    for kwargs, start in [
        (dict(lam=-1), "lam: -1 must be finite and > 0 for algorithm bundle"),
        (dict(algo="maxent", lam=-0.5), "lam: -0.5 must be finite and ≥ 0 for algorithm maxent"),
        (dict(step="const:5"), "step: applies to algorithm subgradient only"),
        # an option the learner does not read cannot be given (it used to be ignored)
        (dict(algo="maxent", seed=3), "seed: applies to algorithm subgradient only, not algorithm maxent"),
        (dict(algo="qp", tolerance=0.1), "tolerance: applies to algorithm bundle, subgradient and projection only"),
        (dict(algo="learch", lam=0.1), "lam: applies to algorithm bundle, subgradient, qp and maxent only"),
        (dict(algo="subgradient", step="const:500", lam=0.01), "step: constant step 500"),
        (dict(tolerance=-1.0), "tolerance: -1 must be finite"),
        (dict(algo="projection"), "algo: projection: grid datasets train with"),
    ]:
        with pytest.raises(ValueError) as e:
            mmp.train(ds, **kwargs)
        assert str(e.value).startswith(start), (kwargs, str(e.value))
        assert "--" not in str(e.value), str(e.value)


def test_other_integers_are_range_checked_by_name(grid, repo):
    ds, model = grid
    features = np.load(repo / "examples/nav/test/map0.npy")
    with pytest.raises(ValueError, match=r"start\[0\]: -1 is out of range"):
        model.plan(features, (-1, 0), (9, 9))
    with pytest.raises(ValueError, match=r"goal: expected a \(row, col\) pair, got 3 values"):
        model.plan(features, (0, 0), (9, 9, 1))
    with pytest.raises(TypeError, match="start"):
        mmp.plan(np.ones((3, 3)), "00", (1, 1))
    with pytest.raises(ValueError, match="maps: -1 is out of range"):
        mmp.generate_nav(maps=-1)
    with pytest.raises(ValueError, match="rounds: -1 is out of range"):
        mmp.dagger(ds, rounds=-1)
    with pytest.raises(ValueError, match="candidates: 0 is out of range"):
        mmp.dagger(ds, candidates=0)
    with pytest.raises(ValueError, match="window: 0 is out of range"):
        mmp.coactive(ds, window=0)


def test_map_fields_are_named(repo):
    f = np.ones((4, 4, 2), np.float32)
    ok = {"features": f, "paths": [[(0, 0), (0, 1)]]}
    with pytest.raises(TypeError, match=r"maps\[0\]\.weight"):
        mmp.GridDataset([{**ok, "weight": "x"}], ["a", "b"])
    # misspelt keys are refused, naming the key and the keys allowed
    for wrong in ["block", "true_costs", "path"]:
        with pytest.raises(ValueError, match=rf"maps\[0\]: unknown key '{wrong}' \(allowed: features, paths"):
            mmp.GridDataset([{**ok, wrong: 1}], ["a", "b"])
    with pytest.raises(TypeError, match="feature_names: expected a list of names, got the string 'ab'"):
        mmp.GridDataset([ok], "ab")
    with pytest.raises(TypeError, match=r"maps\[0\]\.features: complex values are not supported"):
        mmp.GridDataset([{**ok, "features": f.astype(np.complex64)}], ["a", "b"])
    with pytest.raises(ValueError, match=r"maps\[0\]\.paths\[0\]\[0, 0\]: 9223372036854775808 is too large"):
        mmp.GridDataset([{**ok, "paths": [np.array([[2**63, 0]], np.uint64)]}], ["a", "b"])
    with pytest.raises(ValueError, match=r"maps\[0\]\.paths\[0\]\[0, 1\]: 0.5 is not a whole number"):
        mmp.GridDataset([{**ok, "paths": [[(0, 0.5), (0, 1)]]}], ["a", "b"])
    with pytest.raises(ValueError, match=r"maps\[0\]\.blocked\[0, 0\]: 2 is not a mask value"):
        mmp.GridDataset([{**ok, "blocked": np.full((4, 4), 2)}], ["a", "b"])


def test_tabular_arrays_are_validated_as_arrays():
    t, f = chain()
    demos = [[(0, 0), (1, 0)]]
    base = dict(terminals=[2])
    mmp.TabularDataset(t, f, 0.9, demos, **base)  # fine
    bad_t = t.copy()
    bad_t[2, 3] = np.nan
    with pytest.raises(ValueError, match=r"transitions\[2\]\[3\]: probability nan is not finite"):
        mmp.TabularDataset(bad_t, f, 0.9, demos, **base)
    bad_f = f.copy()
    bad_f[3, 1] = np.inf
    with pytest.raises(ValueError, match=r"features\[3, 1\]: inf is not finite"):
        mmp.TabularDataset(t, bad_f, 0.9, demos, **base)
    with pytest.raises(ValueError, match="discount: nan is not finite"):
        mmp.TabularDataset(t, f, float("nan"), demos, **base)
    with pytest.raises(ValueError, match="loss_scale: inf is not finite"):
        mmp.TabularDataset(t, f, 0.9, demos, loss_scale=float("inf"), **base)
    frac = t.copy()
    frac[0, 2] = 1.5
    with pytest.raises(ValueError, match=r"transitions\[0\]\[2\]: next state 1.5 is not a non-negative integer"):
        mmp.TabularDataset(frac, f, 0.9, demos, **base)
    with pytest.raises(ValueError, match=r"demos\[0\]\[1\] state: 1.5 is not a whole number"):
        mmp.TabularDataset(t, f, 0.9, [[(0, 0), (1.5, 0)]], **base)
    # one episode given without its list: named, with what was expected
    with pytest.raises(TypeError, match=r"demos\[0\]\[0\]: expected a \(state, action\) pair, got 0"):
        mmp.TabularDataset(t, f, 0.9, [(0, 0), (1, 0)], **base)
    # a demonstrated action the transitions do not have is named as such
    with pytest.raises(ValueError, match=r"action 7"):
        mmp.TabularDataset(t, f, 0.9, [[(0, 7)]], **base)
    with pytest.raises(TypeError, match="features: complex values are not supported"):
        mmp.TabularDataset(t, f.astype(complex), 0.9, demos, **base)


class ToyEnv:
    """A gymnasium-like toy-text environment: P[s][a] = [(p, s', r, done)]."""

    def __init__(self):
        self.P = {
            0: {0: [(1.0, 1, 0.0, False)], 1: [(1.0, 0, 0.0, False)]},
            1: {0: [(1.0, 1, 1.0, True)], 1: [(1.0, 0, 0.0, False)]},
        }
        self.unwrapped = self


def test_gym_tables_for_solve_and_bad_gym_features():
    env = ToyEnv()
    table = mmp.gym.transition_table(env)
    assert table.n_states == 3 and table.n_actions == 2 and table.terminals.tolist() == [2]
    assert table.reward[1, 0] == 1.0 and table.reward[0].tolist() == [0.0, 0.0]
    v, pi = mmp.solve(table.transitions, table.reward, 0.9, terminals=table.terminals)
    assert pi.tolist()[:2] == [0, 0] and v[0] == pytest.approx(0.9)
    with pytest.raises(ValueError, match="features: expected a 2-D array"):
        mmp.TabularDataset.from_gymnasium(env, [[(0, 0), (1, 0)]], features=np.ones(3))


def test_unsupported_npy_dtypes_are_named(tmp_path, cli, grid):
    _, model = grid
    np.save(tmp_path / "f16.npy", np.ones((4, 4, 8), np.float16))
    m = tmp_path / "m.json"
    model.save(m)
    out = cli("plan", "--model", m, "--features", tmp_path / "f16.npy", "--start", "0,0",
              "--goal", "1,1", ok=False)
    assert out.returncode == 1 and "dtype float16 (<f2) is not supported: use float32 or float64" in out.stderr
    # and from Python: arrays of float16 are converted (they are numbers)
    assert model.cost_map(np.ones((4, 4, 8), np.float16)).shape == (4, 4)


def test_the_cli_range_checks_negative_numbers(cli, repo):
    out = cli("train", repo / "examples/tabular.json", "-o", "/tmp/never.json", "--iterations", "-5", ok=False)
    assert out.returncode == 2
    assert "invalid value '-5' for '--iterations" in out.stderr and "-- -5" not in out.stderr


# --- callbacks ------------------------------------------------------------------------------


def test_every_learner_calls_the_callback(grid):
    ds, _ = grid
    seen = []

    def record(r):
        seen.append(r["phase"])

    from conftest import REPO

    tab = mmp.read_dataset(REPO / "examples/tabular.json")
    mmp.train(tab, algo="qp", callback=record)
    assert seen and set(seen) == {"waiting"}
    with pytest.raises(ZeroDivisionError):
        mmp.train(tab, algo="qp", callback=lambda r: 1 / 0)


def test_a_falsy_numpy_scalar_stops(grid):
    ds, _ = grid
    m = mmp.train(ds, algo="subgradient", lam=0.01, iterations=100,
                  callback=lambda r: np.bool_(r["iteration"] < 3))
    assert m.iterations == 3


def test_threads_per_call(grid):
    ds, _ = grid
    a = mmp.train(ds, lam=0.01, iterations=10, threads=1)
    b = mmp.train(ds, lam=0.01, iterations=10, threads=2)
    assert a.weights.tolist() == b.weights.tolist()


# --- Ctrl-C in long calls ------------------------------------------------------------------


@pytest.mark.parametrize("call", ["generate_nav", "solve"])
def test_ctrl_c_interrupts_long_calls_within_a_second(call):
    if call == "generate_nav":
        run = lambda: mmp.generate_nav(size=1024, maps=3, paths=8, test_maps=1)  # noqa: E731
    else:
        n = 300  # a 300² slippery grid world, 4 actions: 360 000 state-actions
        s = np.arange(n * n)
        rows = []
        for a, (dr, dc) in enumerate([(-1, 0), (1, 0), (0, -1), (0, 1)]):
            r, c = np.divmod(s, n)
            r2, c2 = np.clip(r + dr, 0, n - 1), np.clip(c + dc, 0, n - 1)
            rows.append(np.stack([s, np.full_like(s, a), r2 * n + c2, np.full(s.shape, 0.7)], 1))
            rows.append(np.stack([s, np.full_like(s, a), s, np.full(s.shape, 0.3)], 1))
        t = np.concatenate(rows).astype(float)
        reward = -np.ones((n * n, 4))
        run = lambda: mmp.solve(t, reward, 0.99)  # noqa: E731
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    started = threading.Event()

    def interrupt():
        started.wait()
        time.sleep(0.3)
        os.kill(os.getpid(), signal.SIGINT)

    killer = threading.Thread(target=interrupt)
    killer.start()
    try:
        started.set()
        t0 = time.time()
        with pytest.raises(KeyboardInterrupt):
            run()
        assert time.time() - t0 < 1.5, time.time() - t0
    finally:
        killer.join()
        signal.signal(signal.SIGINT, previous)


def test_a_model_reward_on_a_dataset_is_what_mmp_reward_writes(grid, cli, tmp_path):
    from conftest import REPO

    ds, model = grid
    held_out = mmp.read_dataset(REPO / "examples/nav/test/manifest.json")
    (cost,) = model.reward(held_out)
    m = tmp_path / "m.json"
    model.save(m)
    cli("reward", "--model", m, REPO / "examples/nav/test/manifest.json", "-o", tmp_path / "c.npy")
    assert np.array_equal(np.load(tmp_path / "c.npy"), cost)
    assert np.array_equal(cost, model.cost_map(np.load(REPO / "examples/nav/test/map0.npy"),
                                                np.load(REPO / "examples/nav/test/map0_blocked.npy")))


def test_waypoint_runs_cannot_be_checkpointed(grid, tmp_path):
    """Waypoint demonstrations are completed anew each round: the library refuses a
    checkpoint for them before any work, naming the keyword, and writes nothing."""
    ds, _ = grid
    maps = [{"features": ds.features(k), "waypoints": [p[::6] for p in ds.paths(k)]}
            for k in range(ds.n_maps)]
    sparse = mmp.GridDataset(maps, ds.feature_names)
    ck = tmp_path / "run.ckpt"
    with pytest.raises(ValueError, match="^checkpoint: the dataset has waypoint demonstrations"):
        mmp.train(sparse, lam=0.01, iterations=3, checkpoint=ck)
    assert not ck.exists()


def test_the_training_options_are_one_list():
    """``mmp.train``'s signature, the conversion table and the extension's ``Config`` name the
    same training options in the same order (and each has its default in ``train``)."""
    import inspect
    import re

    table = list(mmp._TRAINING_OPTIONS)
    params = list(inspect.signature(mmp.train).parameters)
    assert params[1 : 1 + len(table)] == table, params
    config = re.findall(r"(\w+)=", mmp._mmp.Config.__text_signature__)
    assert config == table, config
