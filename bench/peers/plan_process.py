"""`mmp plan` as a whole process (file loading, cost map, search, output) against SciPy's
one-to-all query alone on the same 1024² map (graph prebuilt, not timed).

Writes DIR/features.npy (1024 × 1024 × 4 float32, seeded) and DIR/model.json (cost
1 + 9·φ₀), times `MMP plan` corner to corner and SciPy's query in alternation (12 rounds,
MMP_PLAN_ROUNDS to change), checks that the path cost equals SciPy's distance to 1e-9, and
prints the minima, the medians and their ratios.

Run: bench/peers/.venv/bin/python bench/peers/plan_process.py [MMP] [DIR]
     (MMP defaults to target/release/mmp; build it with `cargo build --release`)
"""

import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from scipy.sparse.csgraph import dijkstra

sys.path.insert(0, os.path.dirname(__file__))
from peers import best_of, graph, grid_edges  # noqa: E402

mmp = sys.argv[1] if len(sys.argv) > 1 else "target/release/mmp"
d = sys.argv[2] if len(sys.argv) > 2 else "target/peers/plan"
os.makedirs(d, exist_ok=True)
n = 1024
phi = np.random.default_rng(1).random((n, n, 4), dtype=np.float32)
np.save(f"{d}/features.npy", phi)
json.dump({"format": "mmp-model/1", "feature_names": ["a", "b", "c", "d"],
           "weights": [9, 0, 0, 0], "bias": 1}, open(f"{d}/model.json", "w"))
args = [mmp, "plan", "--model", f"{d}/model.json", "--features", f"{d}/features.npy",
        "--start", "0,0", "--goal", f"{n - 1},{n - 1}"]
cost = 1.0 + 9.0 * phi[:, :, 0].astype(np.float64).ravel()
u, v, ln = grid_edges(n, n)
g = graph(cost, u, v, ln, n * n)
# the two sides alternate, one mmp process and one SciPy query per round, so that a slow
# stretch of a shared machine slows both
rounds = int(os.environ.get("MMP_PLAN_ROUNDS", "12"))
times, queries, out, dist = [], [], None, None
for _ in range(rounds):
    t = time.perf_counter()
    out = subprocess.run(args, stdout=subprocess.PIPE, check=True).stdout
    times.append(time.perf_counter() - t)
    t = time.perf_counter()
    dist = dijkstra(g, directed=True, indices=0)
    queries.append(time.perf_counter() - t)
cost_mmp = json.loads(out)["cost"]
assert abs(dist[-1] - cost_mmp) <= 1e-9 * cost_mmp, (dist[-1], cost_mmp)
print(f"mmp plan (whole process): min {min(times) * 1e3:.1f} ms, "
      f"median {statistics.median(times) * 1e3:.1f} ms; path cost {cost_mmp:.9f}")
print(f"scipy.sparse.csgraph.dijkstra (query alone): min {min(queries) * 1e3:.1f} ms, "
      f"median {statistics.median(queries) * 1e3:.1f} ms; ratio of the minima "
      f"{min(queries) / min(times):.2f}x, of the medians "
      f"{statistics.median(queries) / statistics.median(times):.2f}x ({rounds} rounds)")
