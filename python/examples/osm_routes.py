"""Route learning on a real road network: the Helsinki extract that ships inside pyrosm.

A synthetic driver with hidden preferences (residential streets feel twice as slow, every
intersection costs 6 s, primary roads are taken gladly: 20 % off their travel time — a cost
that is not linear in the edge features) drives 300 trips between random places; mmp learns
from 200 of them and plans the other 100. Compared with shortest-distance and fastest-time
routing on the same trips. Writes osm_routes.png (the network coloured by the learned cost,
one held-out trip) when matplotlib is installed.

    pip install 'mmp[osm]'   # pyrosm
    python osm_routes.py
"""

import numpy as np
import pyrosm

import mmp
import mmp.osm

net = mmp.osm.driving_network(pyrosm.get_data("helsinki_pbf"))
f = dict(zip(net.feature_names, net.features.T))
# the hidden driver (minutes-equivalent per edge)
truth = f["time_min"] * (1.0 + 1.0 * f["residential"] - 0.2 * f["primary"]) + 0.1
print(f"Helsinki: {net.n_nodes} nodes, {len(net.edges)} directed edges")

rng = np.random.default_rng(7)
routes = []
while len(routes) < 300:
    s, t = rng.integers(net.n_nodes, size=2)
    if s == t or np.hypot(*(net.coords[s] - net.coords[t])) < 1.0:  # trips of ≥ 1 km
        continue
    try:
        nodes, _, _ = mmp.shortest_route(net.edges, truth, s, t, n_nodes=net.n_nodes)
    except ValueError:  # no route (a one-way dead end of the extract)
        continue
    routes.append(nodes.tolist())
train = net.dataset(routes[:200], true_cost=truth)
test = net.dataset(routes[200:], true_cost=truth)

model = mmp.train(train)  # the default learner; λ by cross-validation on held-out trips
learned = model.evaluate_routes(test)["mean"]
print(f"learned ({model.algorithm}, λ = {model.lam:g}): cost ratio {learned['mean_cost_ratio']:.4f}, "
      f"overlap {learned['mean_overlap']:.3f}, match rate {learned['match_rate']:.2f}")
for name, feature in (("shortest distance", "length_km"), ("fastest time", "time_min")):
    w = [1.0 if n == feature else 0.0 for n in net.feature_names]
    base = mmp.Model.linear("graph", net.feature_names, w, bias=1e-9).evaluate_routes(test)["mean"]
    print(f"{name}: cost ratio {base['mean_cost_ratio']:.4f}, overlap {base['mean_overlap']:.3f}, "
          f"match rate {base['match_rate']:.2f}")

try:
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
except ImportError:
    raise SystemExit(0)
cost = model.edge_costs(test)
route = test.routes(0)[0]
planned, _, _ = model.plan_route(test, route[0], route[-1])
fig, ax = plt.subplots(figsize=(8, 8))
segments = net.coords[net.edges]
lines = LineCollection(segments, array=np.log(cost), cmap="viridis", linewidths=1.2)
ax.add_collection(lines)
bar = fig.colorbar(lines, ax=ax, shrink=0.7)
bar.set_label("ln(learned cost per edge), model units")
ax.plot(*net.coords[route].T, color="#222222", lw=7, alpha=0.45, solid_capstyle="round", label="driver's route (held out)")
ax.plot(*net.coords[planned].T, color="#ff28a0", lw=2, label="planned (learned cost)")
ax.plot(*net.coords[route[0]], "o", color="#28dc3c", ms=10, mec="k", label="start")
ax.plot(*net.coords[route[-1]], "s", color="#e61e1e", ms=10, mec="k", label="goal")
ax.set_xlabel("km east"); ax.set_ylabel("km north"); ax.set_aspect("equal")
ax.set_title("Helsinki (pyrosm extract): a held-out trip planned with the learned cost")
ax.legend(loc="lower right")
fig.savefig("osm_routes.png", dpi=110, bbox_inches="tight")
print("wrote osm_routes.png")
