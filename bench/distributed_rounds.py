"""Time per distributed round against workers and examples, and the engine's per-round
overhead, on a Dask LocalCluster (worker processes, one thread each).

    python bench/distributed_rounds.py [SIZE]     # prints a Markdown table (default 128)

Rounds are subgradient steps with tolerance 0 (every round plans every example once and the
driver's step is negligible); the median of rounds 2..N is reported. "one machine" is
mmp.train in this process (rayon over the machine's cores).
"""

import os
import statistics
import sys
import tempfile
import time

import numpy as np

import mmp
from mmp import distributed as d
from distributed import Client, LocalCluster

SIZE = int(sys.argv[1]) if len(sys.argv) > 1 else 128
ROUNDS = 12


def per_round(run):
    stamps = []
    run(lambda r: stamps.append(time.perf_counter()))
    gaps = np.diff(stamps)[1:]
    return statistics.median(gaps)


def main():
    tmp = tempfile.mkdtemp()
    data = {}
    for maps in (2, 4, 8):
        train, _ = mmp.generate_nav(size=SIZE, maps=maps, paths=4, test_maps=1, seed=1)
        path = f"{tmp}/m{maps}/manifest.json"
        os.makedirs(os.path.dirname(path))
        train.save(path)
        data[maps * 4] = (train, path)
    # one map without paths: a shard that plans nothing (the engine's round trip alone)
    empty, _ = mmp.generate_nav(size=16, maps=1, paths=1, test_maps=1, seed=1)
    e = mmp.GridDataset([{"features": empty.features(0), "paths": []}], empty.feature_names)
    os.makedirs(f"{tmp}/empty")
    e.save(f"{tmp}/empty/manifest.json")
    rows = []
    opts = dict(algo="subgradient", iterations=ROUNDS, tolerance=0.0)
    for n, (train, _) in data.items():
        t = per_round(lambda cb: mmp.train(train, callback=cb, **opts))
        rows.append(("one machine (2 threads)", n, t))
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as c, Client(c) as client:
            for n, (_, path) in data.items():
                t = per_round(lambda cb: mmp.train(path, client=client, callback=cb, **opts))
                rows.append((f"dask, {workers} worker{'s' if workers > 1 else ''}", n, t))
            # engine overhead: one round of tasks on empty shards, one per worker
            specs = [d._Spec(i, 0, 1, 0, f"{tmp}/empty/manifest.json") for i in range(workers)]
            rounds = d._Rounds(client, "bench", specs, opts)
            w = np.ones(9)
            rounds._map(d._plan_task, w)  # build the shards
            ts = []
            for _ in range(50):
                t0 = time.perf_counter()
                rounds._map(d._plan_task, w)
                ts.append(time.perf_counter() - t0)
            rows.append((f"dask, {workers} worker{'s' if workers > 1 else ''}: empty shards", 0,
                         statistics.median(ts)))
            rounds.close()
    print(f"| setting | examples ({SIZE}² maps, 4 paths each) | seconds per round |")
    print("|---|---:|---:|")
    for name, n, t in rows:
        print(f"| {name} | {n} | {t:.4f} |")


if __name__ == "__main__":
    sys.exit(main())
