"""What a repair costs: distributed rounds with and without a worker killed mid-round, for a
dataset in memory (the driver sends the lost shard again) and a manifest (a worker re-reads
it), on a Dask LocalCluster of 3 worker processes with one thread each.

    python bench/distributed_repair.py [SIZE] [MAPS]    # Markdown tables (default 256, 6)

Rounds are subgradient steps with tolerance 0 (every round plans every example once). The
kill is sent from the driver's round hook right after round KILL's tasks are submitted, to
the worker of shard 0; its nanny starts a new worker, which takes a shard back at a later
round (a second rebuild). Reported: the median round without a kill, the round with the
kill, the extra seconds of the whole run against the run without one, how many shards were
rebuilt, and the shard's size and build time (bytes sent or read).
"""

import os
import pickle
import signal
import statistics
import sys
import tempfile
import time

import dask
import numpy as np

import mmp
from mmp import distributed as d
from distributed import Client, LocalCluster

SIZE = int(sys.argv[1]) if len(sys.argv) > 1 else 256
MAPS = int(sys.argv[2]) if len(sys.argv) > 2 else 6
ROUNDS = 30
KILL = 10


def run(client, data, kill):
    stamps, builds = [], []

    def on_event(e):
        if e.kind == "build":
            builds.append(sorted(e.futures))
        if kill and e.kind == "round" and e.round == KILL and e.attempt == 0:
            victim = e.placement[0]
            os.kill(client.run(os.getpid, workers=[victim])[victim], signal.SIGKILL)

    def on_round(r):
        stamps.append(time.perf_counter())

    t0 = time.perf_counter()
    opts = dict(algo="subgradient", lam=0.01, iterations=ROUNDS, tolerance=0.0)
    model = d._train(client, data, opts, None, on_round, None, 10, None, on_event=on_event)
    total = time.perf_counter() - t0
    rounds = np.diff([t0] + stamps)
    return model, total, rounds, sum(len(b) for b in builds)


def main():
    tmp = tempfile.mkdtemp()
    train, _ = mmp.generate_nav(size=SIZE, maps=MAPS, paths=2, test_maps=1, seed=2)
    train.save(f"{tmp}/manifest.json")
    part = mmp._mmp.dataset_part(train._inner, 0, MAPS // 3)
    shard_bytes = len(pickle.dumps(part))
    config = mmp._mmp.Config(algo="subgradient", lam=0.01)
    t = []
    for _ in range(5):
        t0 = time.perf_counter()
        mmp._mmp.Shard.read(f"{tmp}/manifest.json", 0, MAPS // 3, 0, config)
        t.append(time.perf_counter() - t0)
    read_s = statistics.median(t)
    t = []
    for _ in range(5):
        t0 = time.perf_counter()
        mmp._mmp.Shard.of(part, 0, MAPS // 3, 0, config)
        t.append(time.perf_counter() - t0)
    build_s = statistics.median(t)
    rows = []
    with dask.config.set({"distributed.deploy.lost-worker-timeout": "1h"}):
        with LocalCluster(n_workers=3, threads_per_worker=1, processes=True,
                          dashboard_address=":0") as cluster, Client(cluster) as client:
            for source, data in [("memory", train), ("file", f"{tmp}/manifest.json")]:
                for kill in (False, True, False, True):
                    client.wait_for_workers(3, timeout=60)
                    while len(client.scheduler_info()["workers"]) != 3:
                        time.sleep(0.05)
                    model, total, rounds, rebuilt = run(client, data, kill)
                    rows.append((source, kill, total, rounds, rebuilt - 3, model))
    print(f"{MAPS} maps of {SIZE}² × 2 paths on 3 workers, {ROUNDS} subgradient rounds, "
          f"kill at round {KILL}; shard 0 = {MAPS // 3} maps, {shard_bytes / 1e6:.1f} MB "
          f"pickled, built in {build_s * 1e3:.2f} ms from memory, read and built in "
          f"{read_s * 1e3:.1f} ms from the file\n")
    print("| source | kill | run (s) | median round (s) | round with the kill (s) | "
          "extra vs no kill (s) | shards rebuilt | same model |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    base = {}
    for source, kill, total, rounds, rebuilt, model in rows:
        if not kill:
            base[source] = (total, model)
            continue
        b_total, b_model = base[source]
        same = b_model.weights.tobytes() == model.weights.tobytes()
        print(f"| {source} | round {KILL} | {total:.2f} | {statistics.median(rounds):.4f} | "
              f"{rounds[KILL - 1]:.4f} | {total - b_total:+.2f} | {rebuilt} | {same} |")
        print(f"| {source} | none | {b_total:.2f} | — | — | — | 0 | — |")


if __name__ == "__main__":
    sys.exit(main())
