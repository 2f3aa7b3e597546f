"""Distributed training on a Dask LocalCluster of 2 worker processes: the same model as one
machine, bit for bit (subgradient and bundle, grid, tabular and graph, files and memory); a worker
killed mid-round changes nothing; a shard that cannot load names its map; checkpoints
resume; the shell command."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import mmp
from mmp import distributed as d

import dask
import distributed

# a given λ: distributed training does not cross-validate (one machine would, by default)
LAM = 0.01
ITERATIONS = 25


@pytest.fixture(scope="module")
def client():
    with dask.config.set({"distributed.deploy.lost-worker-timeout": "1h"}):  # see `three`
        cluster = distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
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


@pytest.mark.parametrize("algo", ["bundle", "subgradient"])
def test_graph_equals_one_machine_bit_for_bit(client, tmp_path, algo):
    graphs = []
    for k in range(3):
        g, _ = mmp.generate_graph(nodes=150, routes=2 + k, test_routes=1, seed=20 + k)
        graphs.append({"edges": g.edges(0), "features": g.features(0), "coords": g.coords(0),
                       "route_edges": g.route_edges(0)})
    data = mmp.GraphDataset(graphs, g.feature_names)
    data.save(tmp_path / "graphs.json")
    local = mmp.train(data, lam=LAM, algo=algo, iterations=ITERATIONS)
    assert local.kind == "graph"
    same(local, mmp.train(str(tmp_path / "graphs.json"), lam=LAM, algo=algo, iterations=ITERATIONS, client=client))
    same(local, mmp.train(data, lam=LAM, algo=algo, iterations=ITERATIONS, client=client, shards=3))


@pytest.mark.parametrize("algo", ["bundle", "subgradient"])
def test_one_graph_splits_over_shards_by_its_routes(client, tmp_path, algo):
    g, _ = mmp.generate_graph(nodes=300, routes=9, test_routes=1, seed=5)
    header = mmp._mmp.Header.of(g._inner)
    assert header.part_noun == "routes" and header.examples_per_part == [1] * 9
    assert [b - a for a, b in header.split(4)] == [3, 2, 2, 2]
    g.save(tmp_path / "g.json")
    local = mmp.train(g, lam=LAM, algo=algo, iterations=ITERATIONS)
    for source in (str(tmp_path / "g.json"), g):
        same(local, mmp.train(source, lam=LAM, algo=algo, iterations=ITERATIONS, client=client, shards=4))


def test_a_route_part_pickles_with_its_place_in_the_dataset(tmp_path):
    import json
    import pickle

    g, _ = mmp.generate_graph(nodes=200, routes=6, test_routes=1, seed=8)
    config = mmp._mmp.Config(lam=LAM)
    part = mmp._mmp.dataset_part(g._inner, 2, 5)
    back = pickle.loads(pickle.dumps(part))
    assert back.n_examples == 3
    w = np.linspace(1.0, 2.0, len(g.feature_names) + 1)
    a, b = mmp._mmp.Shard.of(part, 2, 5, 2, config), mmp._mmp.Shard.of(back, 2, 5, 2, config)
    for x, y in zip(a.plan(w), b.plan(w)):
        assert np.array_equal(x, y)
    with pytest.raises(ValueError, match=r"0\.\.7 is not a non-empty range of the 6 routes"):
        mmp._mmp.dataset_part(g._inner, 0, 7)
    # waypoint routes survive pickling (they are refused for distributed training)
    g.save(tmp_path / "g.json")
    manifest = json.loads((tmp_path / "g.json").read_text())
    manifest["graphs"][0]["waypoints"] = [[0, 5]]
    (tmp_path / "w.json").write_text(json.dumps(manifest))
    w_data = mmp.read_dataset(tmp_path / "w.json")
    again = pickle.loads(pickle.dumps(w_data))
    again.save(tmp_path / "again.json")
    assert json.loads((tmp_path / "again.json").read_text())["graphs"][0]["waypoints"] == [[0, 5]]
    with pytest.raises(ValueError, match="waypoint"):
        mmp._mmp.dataset_part(w_data._inner, 0, 2)


def test_gymnasium_dataset_equals_one_machine(client):
    from test_gymnasium import expert, make, rollout  # the Taxi test's expert demonstrations

    env = make("Taxi")
    _, _, _, _, policy = expert(env, 0.95)
    demos, _ = rollout(env, policy, 5, 0)
    data = mmp.TabularDataset.from_gymnasium(env, demos, discount=0.95)
    local = mmp.train(data, lam=LAM, iterations=10)
    same(local, mmp.train(data, lam=LAM, iterations=10, client=client))


def test_a_worker_killed_while_its_task_runs_leaves_the_model_unchanged(client, tmp_path):
    """A worker SIGKILLed while its task of round 3 is still running (checked: the future had
    not finished when the kill was sent; 400² maps make a task take tens of milliseconds)
    changes nothing: the same model as one machine."""
    data, _ = mmp.generate_nav(size=400, maps=2, paths=2, test_maps=1, seed=3)
    data.save(tmp_path / "manifest.json")
    manifest = str(tmp_path / "manifest.json")
    opts = dict(algo="bundle", lam=LAM, iterations=8)
    local = mmp.train(data, **opts)
    for attempt in range(3):
        struck = []

        def kill_running(e):
            if first_try(e, "round", 3) and not struck:
                struck.append(not e.futures[0].done())
                kill(e.client, e.placement[0])

        model = d._train(client, manifest, opts, None, None, None, 10, None,
                         on_event=kill_running)
        assert struck, "the kill was never sent"
        same(local, model)
        client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker
        if struck[0]:
            return
    pytest.fail("three kills in a row came after round 3's task had finished")


def test_a_shard_no_worker_can_read_names_the_map(client, nav, tmp_path):
    """A map missing from the storage fails to load on every worker in turn; the RoundError
    names the shard, the file and, with checkpoint=, the file to resume from."""
    data, _ = nav
    data.save(tmp_path / "manifest.json")
    os.remove(tmp_path / "map3.npy")
    ck = tmp_path / "run.ckpt"
    with pytest.raises(d.RoundError, match=r"map3\.npy") as e:
        mmp.train(str(tmp_path / "manifest.json"), lam=LAM, iterations=3, client=client,
                  checkpoint=ck)
    assert "maps 2..4" in str(e.value) and "any of the 2 workers" in str(e.value)
    assert e.value.shard.startswith("shard 1 (maps 2..4") and isinstance(e.value.cause, OSError)
    assert e.value.checkpoint == str(ck) and f'resume="{ck}"' in str(e.value)


def test_invalid_data_in_a_shard_is_raised_as_it_is(client, nav, tmp_path):
    """Invalid data is not a fault of the cluster: the library's ValueError, naming the map."""
    data, _ = nav
    data.save(tmp_path / "manifest.json")
    np.save(tmp_path / "map2.npy", -np.load(tmp_path / "map2.npy") - 1.0)
    with pytest.raises(ValueError, match=r"map2\.npy") as e:
        mmp.train(str(tmp_path / "manifest.json"), lam=LAM, iterations=3, client=client)
    assert "is -1: features must be finite and ≥ 0" in str(e.value)


def test_options_that_cannot_be_distributed_are_refused_before_any_work(client, nav):
    _, manifest = nav
    for kwargs, word in [
        (dict(algo="qp"), "^algo: qp: "),
        (dict(algo="maxent"), "^algo: maxent: "),
        (dict(algo="subgradient", mode="online"), "^mode: "),
        (dict(select=True, lam=None), "^select: "),
        (dict(signed_weights=True), "^signed_weights: not distributed yet"),
        (dict(shards=0), "^shards: 0"),
        (dict(lam=-1.0), "^lam: -1 must be finite and > 0"),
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
         "--scheduler", client.scheduler.address, "--iterations", str(ITERATIONS),
         "--worker-timeout", "30"],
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
    bad = subprocess.run(
        [sys.executable, "-m", "mmp.distributed", "train", manifest, "-o", out,
         "--scheduler", client.scheduler.address, "--worker-timeout", "-1"],
        capture_output=True, text=True, timeout=300,
    )
    assert bad.returncode == 1 and "worker_timeout: -1.0" in bad.stderr, bad.stderr


def test_waypoint_datasets_are_refused(client, nav):
    data, _ = nav
    maps = [{"features": data.features(k), "waypoints": [p[::5] for p in data.paths(k)]}
            for k in range(data.n_maps)]
    sparse = mmp.GridDataset(maps, data.feature_names)
    with pytest.raises(ValueError, match="waypoint"):
        mmp.train(sparse, lam=LAM, iterations=3, client=client)


# ---- faults: workers killed, added, or all gone --------------------------------------------
#
# A cluster of 3 worker processes (nannies restart a killed one, at a new address). Each
# scenario trains with the kills sent from the driver's round hook at fixed rounds, for a
# dataset in memory and the same dataset as a manifest on shared storage, REPEATS times
# each (a race would show), and every run must end with the one-machine model bit for bit.

REPEATS = int(os.environ.get("MMP_DASK_REPEATS", "10"))
FAULT_OPTS = dict(algo="subgradient", lam=LAM, iterations=10)


@pytest.fixture(scope="module")
def three():
    # LocalCluster closes a nanny whose worker name is missing 15 s after a removal (its
    # "lost-worker-timeout"): with a kill every second that can strike a worker being
    # restarted. A real cluster has no such rule; the tests need the nannies to stay.
    with dask.config.set({"distributed.deploy.lost-worker-timeout": "1h"}):
        cluster = distributed.LocalCluster(
            n_workers=3, threads_per_worker=1, processes=True, dashboard_address=":0"
        )
        c = distributed.Client(cluster)
        yield cluster, c
        c.close()
        cluster.close()


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """6 maps of 24² × 2 paths, in memory and as a manifest, and the one-machine model."""
    train, _ = mmp.generate_nav(size=24, maps=6, paths=2, test_maps=1, seed=11)
    path = tmp_path_factory.mktemp("small") / "manifest.json"
    train.save(path)
    return {"memory": train, "file": str(path)}, mmp.train(train, **FAULT_OPTS)


def kill(client, address):
    """SIGKILLs the worker process at `address` (its nanny starts a new one elsewhere)."""
    pid = client.run(os.getpid, workers=[address])[address]
    os.kill(pid, signal.SIGKILL)


def healthy(cluster, client, n, gone=()):
    """Waits until the scheduler lists exactly `n` workers, none of them in `gone`."""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        live = set(client.scheduler_info()["workers"])
        if len(live) == n and not live & set(gone):
            return sorted(live)
        time.sleep(0.05)
    pytest.fail(f"the cluster did not come back to {n} workers: {sorted(live)}")


def run_with(three, data, hook, shards=None, settle=True):
    """One distributed training with `hook(event, state)` called at every event; with
    `settle`, waits until the cluster is back to 3 workers, none of them killed."""
    cluster, client = three
    state = {"killed": [], "events": []}
    state["start"] = healthy(cluster, client, 3, gone=())

    def on_event(e):
        state["events"].append((e.kind, e.round, e.attempt, sorted(e.futures), list(e.placement)))
        hook(e, state)

    model = d._train(client, data, dict(FAULT_OPTS), shards, None, None, 10, None,
                     on_event=on_event)
    if settle:
        healthy(cluster, client, 3, gone=state["killed"])
    return model, state


def first_try(e, kind, round_index):
    return e.kind == kind and e.round == round_index and e.attempt == 0


def kill_one(e, s):
    if first_try(e, "round", 3):
        s["killed"].append(e.placement[0])
        kill(e.client, e.placement[0])


def kill_two_of_three(e, s):
    """Two of the three original workers, at rounds 3 and 6."""
    if first_try(e, "round", 3) or first_try(e, "round", 6):
        victim = next(w for w in e.placement if w in s["start"] and w not in s["killed"])
        s["killed"].append(victim)
        kill(e.client, victim)


def kill_every_holder(e, s):
    """Shard 0's worker at round 3, then the worker its copy was rebuilt on at round 5: no
    worker holds the shard any more, the driver's copy (or the file) is all that is left."""
    if first_try(e, "round", 3) or first_try(e, "round", 5):
        holder = e.placement[0]
        assert holder not in s["killed"]
        s["killed"].append(holder)
        kill(e.client, holder)


def kill_during_rebuild(e, s):
    """Shard 0's worker at round 3, then the worker rebuilding it while its build runs."""
    if first_try(e, "round", 3):
        s["killed"].append(e.placement[0])
        kill(e.client, e.placement[0])
    elif e.kind == "build" and 0 in e.futures and len(s["killed"]) == 1:
        s["rebuild_running"] = not e.futures[0].done()
        s["killed"].append(e.placement[0])
        kill(e.client, e.placement[0])


def builds_of(state, shard):
    return sum(1 for kind, _, _, shards, _ in state["events"] if kind == "build" and shard in shards)


@pytest.mark.parametrize("source", ["memory", "file"])
@pytest.mark.parametrize(
    "hook, kills",
    [(kill_one, 1), (kill_two_of_three, 2), (kill_every_holder, 2), (kill_during_rebuild, 2)],
    ids=["one", "two-of-three", "every-holder", "during-rebuild"],
)
def test_killed_workers_leave_the_model_unchanged(three, small, source, hook, kills):
    datasets, local = small
    running = []
    for repeat in range(REPEATS):
        model, state = run_with(three, datasets[source], hook)
        assert len(state["killed"]) == kills, (repeat, state["killed"])
        same(local, model)
        # shard 0's killed workers: it was rebuilt elsewhere each time
        if hook is not kill_two_of_three:
            assert builds_of(state, 0) >= 1 + kills
        if hook is kill_during_rebuild:
            assert builds_of(state, 0) >= 3, state["events"]
            running.append(state["rebuild_running"])
    if hook is kill_during_rebuild:  # the kill must land mid-build at least sometimes
        assert any(running), f"every kill came after the rebuild had finished: {running}"


@pytest.mark.parametrize("source", ["memory", "file"])
def test_a_worker_that_joins_takes_shards(three, small, source):
    """6 shards on 3 workers; a 4th worker joins at round 3 and takes one from the busiest;
    it leaves again after the run (a retirement, not a kill)."""
    cluster, client = three
    datasets, local = small

    def join(e, s):
        if first_try(e, "round", 3):
            before = set(e.client.scheduler_info()["workers"])
            cluster.scale(4)
            e.client.wait_for_workers(4, timeout=60)
            s["joined"] = (set(e.client.scheduler_info()["workers"]) - before).pop()

    for repeat in range(REPEATS):
        model, state = run_with(three, datasets[source], join, shards=6, settle=False)
        same(local, model)
        later = [p for kind, r, _, _, p in state["events"] if kind == "round" and r > 3]
        assert later and all(p.count(state["joined"]) == 1 for p in later), (repeat, later)
        assert all(max(p.count(w) for w in set(p)) == 2 for p in later)
        cluster.scale(3)
        healthy(cluster, client, 3)


def test_no_workers_left_raises_round_error_within_the_timeout_and_resume_recovers(
    small, tmp_path
):
    """All workers retired at round 4: RoundError after worker_timeout (1 s), naming the
    checkpoint; with workers back, resume= finishes with the one-machine model."""
    datasets, local = small
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    client = distributed.Client(cluster)
    ck = tmp_path / "run.ckpt"
    try:
        stamps = {}

        def leave(e):
            if first_try(e, "round", 4) and "gone" not in stamps:
                cluster.scale(0)
                while client.scheduler_info()["workers"]:
                    time.sleep(0.02)
                stamps["gone"] = time.monotonic()

        with pytest.raises(d.RoundError, match="no worker for 1 s") as e:
            d._train(client, datasets["file"], dict(FAULT_OPTS), None, None, str(ck), 2, None,
                     worker_timeout=1.0, on_event=leave)
        waited = time.monotonic() - stamps["gone"]
        assert 1.0 <= waited < 10.0, waited
        assert e.value.shard is None and e.value.checkpoint == str(ck)
        assert f'resume="{ck}"' in str(e.value) and ck.exists()
        cluster.scale(2)
        client.wait_for_workers(2, timeout=60)
        resumed = mmp.train(datasets["memory"], client=client, resume=ck, **FAULT_OPTS)
        same(local, resumed)
    finally:
        client.close()
        cluster.close()


def test_worker_timeout_is_checked(client, nav):
    _, manifest = nav
    for bad, kind in [(-1.0, ValueError), (float("nan"), ValueError), ("5", TypeError)]:
        with pytest.raises(kind, match="worker_timeout"):
            mmp.train(manifest, lam=LAM, client=client, worker_timeout=bad)
    with pytest.raises(ValueError, match="worker_timeout.*only with client="):
        mmp.train(manifest, lam=LAM, worker_timeout=5.0)
    with pytest.raises(ValueError, match="shards.*only with client="):
        mmp.train(manifest, lam=LAM, shards=2)


def test_placement_spreads_lost_shards_and_feeds_joining_workers():
    """The placement rule alone (no cluster): holders kept, a lost worker's shards spread
    over the least loaded survivors, a joining worker takes shards only from workers that
    hold 2 or more than it, and nothing moves otherwise."""
    place = d._placement
    # first placement: round robin
    assert place([None] * 5, ["a", "b", "c"], True) == ["a", "b", "c", "a", "b"]
    # 4 shards per worker; "d" dies: its 4 shards go to 4 different survivors
    home = [w for w in "abcde" for _ in range(4)]
    survivors = ["a", "b", "c", "e"]
    lost = [i for i, w in enumerate(home) if w == "d"]
    without_d = [None if w == "d" else w for w in home]
    for rebalance in (False, True):  # 5, 5, 5, 5: nothing to rebalance
        placed = place(without_d, survivors, rebalance)
        assert sorted(placed[i] for i in lost) == survivors
        assert all(placed[i] == home[i] for i in range(len(home)) if i not in lost)
    # a worker "f" that joined takes shards from the busiest until counts differ by < 2
    survived = place(without_d, survivors, False)
    placed = place(survived, survivors + ["f"], True)
    counts = sorted(placed.count(w) for w in survivors + ["f"])
    assert counts == [4, 4, 4, 4, 4]
    moved = [i for i in range(20) if placed[i] != survived[i]]
    assert len(moved) == 4 and all(placed[i] == "f" for i in moved)
    # balanced within 1: nothing moves; holders that are gone are replaced, never kept
    assert place(["a", "a", "b"], ["a", "b"], True) == ["a", "a", "b"]
    assert place(["a", "a", "b"], ["a", "b", "c"], True) == ["a", "c", "b"]  # 2 vs 0: moves
    assert place(["a", "a", "b"], ["a", "b", "c"], False) == ["a", "a", "b"]
    assert "x" not in place(["x", "x"], ["a"], True)
    with pytest.raises(ValueError, match="no live worker"):
        place([None], [], True)


def test_a_task_that_keeps_raising_is_tried_elsewhere_then_named(client, nav):
    """A task that raises (not invalid data) is tried again, on the other worker first, and
    after RETRIES + 1 failures the RoundError names the shard and carries the exception."""
    _, manifest = nav
    spec = d._Spec(0, "maps", 0, 2, 0, manifest)
    rounds = d._Rounds(client, "retry-test", [spec], dict(FAULT_OPTS), retries=2)
    try:
        rounds._map(d._constants_task)  # built on one worker
        first = rounds.home[0]
        seen = []

        def boom(run, index):  # pickled by value: nested
            raise RuntimeError("the planner fell over")

        def record(e):
            if e.kind == "round":
                seen.append(e.placement[0])

        rounds.on_event = record
        with pytest.raises(d.RoundError, match="could not be planned on 3 tries: "
                           "RuntimeError: the planner fell over") as e:
            rounds._map(boom)
        assert e.value.shard == spec.describe() and isinstance(e.value.cause, RuntimeError)
        assert e.value.checkpoint is None and "pass checkpoint=" in str(e.value)
        assert seen[0] == first and seen[1] != first, seen  # the second try went elsewhere
        # a task that raises once and then succeeds: retried elsewhere (rebuilt there)

        def once(run, index):
            import os
            marker = f"/tmp/mmp-flaky-{os.getppid()}-{run}"
            if not os.path.exists(marker):
                open(marker, "w").close()
                raise RuntimeError("transient")
            os.remove(marker)
            return d._held(run, index).constants()

        seen.clear()
        [(weights, _)] = rounds._map(once)
        assert len(weights) == 4 and len(seen) == 2 and seen[0] != seen[1], seen
        assert rounds.home[0] == seen[1]
    finally:
        rounds.close()


def test_a_shard_that_kills_every_worker_it_runs_on_is_named(three, small):
    """A task that kills its worker (as running out of memory would) is redone on another
    worker, and after MAX_LOSSES deaths in one round the RoundError names the shard."""
    cluster, client = three
    datasets, _ = small
    healthy(cluster, client, 3)
    spec = d._Spec(0, "maps", 0, 2, 0, datasets["file"])
    rounds = d._Rounds(client, "oom-test", [spec], dict(FAULT_OPTS))
    try:
        rounds._map(d._constants_task)
        seen = []
        rounds.on_event = lambda e: seen.append(e.placement[0]) if e.kind == "round" else None

        def die(run, index):
            import os
            import signal
            os.kill(os.getpid(), signal.SIGKILL)

        with pytest.raises(d.RoundError, match="its worker was lost 3 times") as e:
            rounds._map(die)
        assert e.value.shard == spec.describe() and len(seen) == d.MAX_LOSSES
        assert len(set(seen)) == d.MAX_LOSSES, seen  # each try on a fresh worker
    finally:
        rounds.close()
    healthy(cluster, client, 3, gone=seen)
