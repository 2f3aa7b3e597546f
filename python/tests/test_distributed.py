"""Distributed training on a Dask LocalCluster of 2 worker processes: the same model as one
machine, bit for bit (subgradient and bundle, grid and tabular, files and memory); a worker
killed mid-round changes nothing; a shard that cannot load names its map; checkpoints
resume; the shell command."""

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import mmp

import distributed

# a given λ: distributed training does not cross-validate (one machine would, by default)
LAM = 0.01
ITERATIONS = 25


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def nav(tmp_path_factory):
    """Generated terrain, 4 maps × 2 paths, in memory and as a manifest."""
    train, _ = mmp.generate_nav(size=40, maps=4, paths=2, test_maps=1, seed=7)
    d = tmp_path_factory.mktemp("nav")
    train.save(d / "manifest.json")
    return train, str(d / "manifest.json")


def same(a, b):
    assert a.weights.tobytes() == b.weights.tobytes(), (a.weights, b.weights)
    assert a.bias == b.bias or (np.isnan(a.bias) and np.isnan(b.bias))
    assert a.objective == b.objective
    assert a.iterations == b.iterations
    ra, rb = a.report, b.report
    for key in ["lower_bound", "gap", "oracle_calls", "examples", "expert_policy_gap"]:
        assert ra.get(key) == rb.get(key), key


@pytest.mark.parametrize("algo", ["bundle", "subgradient"])
def test_grid_equals_one_machine_bit_for_bit(client, nav, algo):
    data, manifest = nav
    local = mmp.train(data, lam=LAM, algo=algo, iterations=ITERATIONS)
    same(local, mmp.train(manifest, lam=LAM, algo=algo, iterations=ITERATIONS, client=client))
    same(local, mmp.train(data, lam=LAM, algo=algo, iterations=ITERATIONS, client=client, shards=3))


@pytest.mark.parametrize("algo", ["bundle", "subgradient"])
def test_tabular_equals_one_machine_bit_for_bit(client, repo, algo):
    path = str(repo / "examples" / "tabular.json")
    data = mmp.read_dataset(path)
    local = mmp.train(data, lam=LAM, algo=algo, iterations=ITERATIONS)
    same(local, mmp.train(path, lam=LAM, algo=algo, iterations=ITERATIONS, client=client))
    same(local, mmp.train(data, lam=LAM, algo=algo, iterations=ITERATIONS, client=client, shards=3))


def test_gymnasium_dataset_equals_one_machine(client):
    from test_gymnasium import expert, make, rollout  # the Taxi test's expert demonstrations

    env = make("Taxi")
    _, _, _, _, policy = expert(env, 0.95)
    demos, _ = rollout(env, policy, 5, 0)
    data = mmp.TabularDataset.from_gymnasium(env, demos, discount=0.95)
    local = mmp.train(data, lam=LAM, iterations=10)
    same(local, mmp.train(data, lam=LAM, iterations=10, client=client))


def test_a_worker_killed_mid_round_leaves_the_model_unchanged(client, tmp_path):
    """A worker SIGKILLed while round 3's tasks are still running (checked: at least one of
    the round's futures had not finished when the kill was sent; 400² maps make a task take
    tens of milliseconds) changes nothing: the same model as one machine."""
    from mmp import distributed as d

    data, _ = mmp.generate_nav(size=400, maps=2, paths=2, test_maps=1, seed=3)
    data.save(tmp_path / "manifest.json")
    manifest = str(tmp_path / "manifest.json")
    iterations = 8
    local = mmp.train(data, lam=LAM, algo="bundle", iterations=iterations)
    opts = dict(algo="bundle", lam=LAM, iterations=iterations)
    for attempt in range(3):
        struck = []

        def kill_one(round_index, c, futures):
            if round_index == 3 and not struck:
                running = [not f.done() for f in futures]
                pids = c.run(os.getpid)
                os.kill(pids[next(iter(pids))], signal.SIGKILL)
                struck.append(any(running))

        model = d._train(client, manifest, opts, None, None, None, 10, None, on_round=kill_one)
        assert struck, "the kill was never sent"
        same(local, model)
        client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker
        if struck[0]:
            return
    pytest.fail("three kills in a row came after round 3's tasks had finished")


def test_a_shard_that_cannot_load_names_the_map(client, nav, tmp_path):
    data, _ = nav
    data.save(tmp_path / "manifest.json")
    os.remove(tmp_path / "map3.npy")
    with pytest.raises(OSError, match=r"map3\.npy") as e:
        mmp.train(str(tmp_path / "manifest.json"), lam=LAM, iterations=3, client=client)
    assert "parts 2..4" in str(e.value)


def test_options_that_cannot_be_distributed_are_refused_before_any_work(client, nav):
    _, manifest = nav
    for kwargs, word in [
        (dict(algo="qp"), "--algo"),
        (dict(algo="maxent"), "--algo"),
        (dict(algo="subgradient", mode="online"), "--mode"),
        (dict(select=True, lam=None), "--select"),
        (dict(shards=0), "shards"),
        (dict(lam=-1.0), "--lambda"),
    ]:
        with pytest.raises(ValueError, match=word):
            mmp.train(manifest, **{"lam": LAM, "client": client, **kwargs})


def test_checkpoint_and_resume_equal_an_uninterrupted_run(client, nav, tmp_path):
    _, manifest = nav
    full = mmp.train(manifest, lam=LAM, algo="subgradient", iterations=20, client=client)
    ck = tmp_path / "run.ckpt"
    mmp.train(
        manifest, lam=LAM, algo="subgradient", iterations=8, client=client, checkpoint=ck,
        checkpoint_every=4,
    )
    resumed = mmp.train(manifest, lam=LAM, algo="subgradient", iterations=20, client=client, resume=ck)
    same(full, resumed)


def test_the_shell_command_writes_the_same_model(client, nav, tmp_path):
    data, manifest = nav
    out = tmp_path / "model.json"
    r = subprocess.run(
        [sys.executable, "-m", "mmp.distributed", "train", manifest, "-o", out,
         "--scheduler", client.scheduler.address, "--iterations", str(ITERATIONS)],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert "model written to" in r.stdout
    same(mmp.train(data, lam=LAM, iterations=ITERATIONS), mmp.Model.load(out))
    bad = subprocess.run(
        [sys.executable, "-m", "mmp.distributed", "train", manifest + ".missing", "-o", out,
         "--scheduler", client.scheduler.address],
        capture_output=True, text=True, timeout=300,
    )
    assert bad.returncode == 1 and "manifest.json.missing" in bad.stderr, bad.stderr


def test_waypoint_datasets_are_refused(client, nav):
    data, _ = nav
    maps = [{"features": data.features(k), "waypoints": [p[::5] for p in data.paths(k)]}
            for k in range(data.n_maps)]
    sparse = mmp.GridDataset(maps, data.feature_names)
    with pytest.raises(ValueError, match="waypoint"):
        mmp.train(sparse, lam=LAM, iterations=3, client=client)
