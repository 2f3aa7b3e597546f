"""Python peers for `cargo bench --bench peers`: the same work done with SciPy / NumPy / CVXPY.

Each subcommand reads the inputs the Rust harness wrote into DIR and prints one JSON object
with timings (seconds, best of `repeat`) and results for the harness to check.

    python peers.py grid DIR      # scipy.sparse.csgraph.dijkstra and edsger's Dijkstra on the
                                  # prebuilt grid graph
    python peers.py vi DIR        # vectorised value iteration (scipy.sparse P, NumPy max) and
                                  # mdpsolver's modified policy iteration (C++, one thread)
    python peers.py mmp DIR       # the MMP subgradient learner in NumPy + SciPy Dijkstra
    python peers.py qp DIR        # the MMP QP built with CVXPY, solved by Clarabel
"""

import json
import sys
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

SQRT2 = np.sqrt(2.0)
MOVES = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
         (-1, -1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (1, 1, SQRT2)]


def best_of(fn, repeat):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def grid_edges(h, w, blocked=None):
    """Edge list (u, v, len) of the 8-connected grid without corner cutting."""
    idx = np.arange(h * w).reshape(h, w)
    free = np.ones((h, w), bool) if blocked is None else ~blocked
    us, vs, ls = [], [], []
    for dr, dc, ln in MOVES:
        r0, r1 = max(0, -dr), h - max(0, dr)
        c0, c1 = max(0, -dc), w - max(0, dc)
        a = idx[r0:r1, c0:c1]
        b = idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        ok = free[r0:r1, c0:c1] & free[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        if dr != 0 and dc != 0:
            ok &= free[r0 + dr:r1 + dr, c0:c1] & free[r0:r1, c0 + dc:c1 + dc]
        us.append(a[ok]); vs.append(b[ok]); ls.append(np.full(ok.sum(), ln))
    return np.concatenate(us), np.concatenate(vs), np.concatenate(ls)


def graph(cost, u, v, ln, n):
    wgt = ln * 0.5 * (cost[u] + cost[v])
    return sp.csr_matrix((wgt, (u, v)), shape=(n, n))


def cmd_grid(d):
    cost = np.load(f"{d}/costs.npy")
    h, w = cost.shape
    cfg = json.load(open(f"{d}/grid.json"))
    u, v, ln = grid_edges(h, w)
    g = graph(cost.ravel(), u, v, ln, h * w)  # prebuilt, not timed
    s, t = cfg["source"], cfg["target"]
    secs, dist = best_of(lambda: dijkstra(g, directed=True, indices=s), cfg["repeat"])
    out = {"scipy_dijkstra_full_s": secs, "dist_to_target": float(dist[t]),
           "edges": int(g.nnz)}
    try:  # edsger: Cython Dijkstra on a 4-ary heap, graph prebuilt (not timed)
        import pandas as pd
        from edsger.path import Dijkstra
        coo = g.tocoo()
        df = pd.DataFrame({"tail": coo.row.astype(np.int64), "head": coo.col.astype(np.int64),
                           "weight": coo.data})
        dj = Dijkstra(df, orientation="out", check_edges=False, permute=False)
        esecs, d2 = best_of(lambda: dj.run(vertex_idx=s, return_inf=True), cfg["repeat"])
        import edsger
        out.update({"edsger_dijkstra_full_s": esecs, "edsger_dist_to_target": float(d2[t]),
                    "edsger_version": getattr(edsger, "__version__", "?")})
    except ImportError as err:
        out["edsger_missing"] = str(err)
    return out


def cmd_vi(d):
    cfg = json.load(open(f"{d}/vi.json"))
    S, A, gamma, tol = cfg["states"], cfg["actions"], cfg["discount"], cfg["tolerance"]
    rows = np.load(f"{d}/vi_rows.npy")
    succ = np.load(f"{d}/vi_succ.npy")
    prob = np.load(f"{d}/vi_prob.npy")
    reward = np.load(f"{d}/vi_reward.npy")
    P = sp.csr_matrix((prob, (rows, succ)), shape=(S * A, S))
    R = reward.reshape(S, A)
    threshold = tol * (1 - gamma) / (2 * gamma)

    def sweep(V):
        return (R + gamma * (P @ V).reshape(S, A)).max(axis=1)

    V0 = np.zeros(S)
    secs_sweep, _ = best_of(lambda: sweep(V0), cfg["repeat"])

    def solve():
        V = np.zeros(S)
        k = 0
        while True:
            Vn = sweep(V)
            k += 1
            if np.abs(Vn - V).max() <= threshold:
                return Vn, k
            V = Vn
    secs_solve, (V, k) = best_of(solve, max(1, cfg["repeat"] // 3))
    out = {"numpy_sweep_s": secs_sweep, "numpy_solve_s": secs_solve, "sweeps": k,
           "value_sum": float(V.sum())}
    try:  # mdpsolver: modified policy iteration in C++, one thread, model built untimed
        import mdpsolver
        order = np.lexsort((succ, rows))
        r_o, s_o, p_o = rows[order].astype(np.int64), succ[order].astype(np.int64), prob[order]
        bounds = np.searchsorted(r_o, np.arange(S * A + 1))
        probs = [[p_o[bounds[x * A + a]:bounds[x * A + a + 1]].tolist() for a in range(A)]
                 for x in range(S)]
        cols = [[s_o[bounds[x * A + a]:bounds[x * A + a + 1]].tolist() for a in range(A)]
                for x in range(S)]

        def mdpsolver_solve():
            mdl = mdpsolver.model()
            mdl.mdp(discount=gamma, rewards=R.tolist(), tranMatProbs=probs, tranMatColumns=cols)
            t0 = time.perf_counter()
            mdl.solve(algorithm="mpi", tolerance=tol, parallel=False, verbose=False)
            return time.perf_counter() - t0, mdl.getRuntime() / 1000.0, mdl.getValueVector()
        best_wall, best_rt, Vm = float("inf"), float("inf"), None
        for _ in range(max(1, cfg["repeat"] // 3)):
            wall, rt, Vm = mdpsolver_solve()
            best_wall, best_rt = min(best_wall, wall), min(best_rt, rt)
        out.update({"mdpsolver_mpi_solve_s": best_wall, "mdpsolver_runtime_s": best_rt,
                    "mdpsolver_value_sum": float(np.sum(Vm)),
                    "mdpsolver_version": getattr(mdpsolver, "__version__", "?")})
    except ImportError as err:
        out["mdpsolver_missing"] = str(err)
    return out


def cmd_mmp(d):
    """The same batch subgradient learner as mmp (1/(λt) steps, box ∩ ball projection,
    best iterate), with SciPy's Dijkstra for loss-augmented planning."""
    cfg = json.load(open(f"{d}/mmp.json"))
    lam, iters, ell, eps = cfg["lambda"], cfg["iterations"], cfg["loss_scale"], cfg["epsilon"]
    maps = []
    for m in cfg["maps"]:
        phi = np.load(f"{d}/{m['features']}").astype(np.float64)
        h, w, dim = phi.shape
        blocked = np.load(f"{d}/{m['blocked']}") if m.get("blocked") else np.zeros((h, w), bool)
        u, v, ln = grid_edges(h, w, blocked)
        maps.append((phi.reshape(h * w, dim), blocked.ravel(), u, v, ln, h, w, m["paths"]))
    dim = maps[0][0].shape[1]
    lower = np.zeros(dim + 1)
    lower[0] = ell + eps

    def path_features(phi, cells, w):
        x = np.array([r * w + c for r, c in cells])
        a, b = x[:-1], x[1:]
        diag = (np.array([c[0] for c in cells[:-1]]) != np.array([c[0] for c in cells[1:]])) & \
               (np.array([c[1] for c in cells[:-1]]) != np.array([c[1] for c in cells[1:]]))
        ln = np.where(diag, SQRT2, 1.0)
        f = np.empty(dim + 1)
        f[0] = -ln.sum()
        f[1:] = -(ln[:, None] * 0.5 * (phi[a] + phi[b])).sum(axis=0)
        return f, ln, a, b

    examples = []
    for (phi, blocked, u, v, ln, h, w, paths) in maps:
        for p in paths:
            cells = [tuple(c) for c in p]
            on = np.zeros(h * w)
            on[[r * w + c for r, c in cells]] = 1.0
            fexp, _, _, _ = path_features(phi, cells, w)
            examples.append((phi, blocked, u, v, ln, h, w, cells, 1.0 - on, fexp))
    n = len(examples)

    def evaluate(theta):
        obj = 0.5 * lam * theta @ theta
        g = lam * theta.copy()
        for (phi, blocked, u, v, ln, h, w, cells, m, fexp) in examples:
            cost = theta[0] + phi @ theta[1:] - ell * m
            cost[blocked] = np.inf
            G = graph(cost, u, v, ln, h * w)
            s = cells[0][0] * w + cells[0][1]
            t = cells[-1][0] * w + cells[-1][1]
            _, pred = dijkstra(G, directed=True, indices=s, return_predecessors=True)
            path = [t]
            while path[-1] != s:
                path.append(pred[path[-1]])
            path = [(x // w, x % w) for x in reversed(path)]
            f, lnp, a, b = path_features(phi, path, w)
            loss = (lnp * 0.5 * ell * (m[a] + m[b])).sum()
            r = theta @ f + loss - theta @ fexp
            if r > 0:
                obj += r / n
                g += (f - fexp) / n
        return obj, g

    def project(y, radius):
        u = np.maximum(y, lower)
        if np.linalg.norm(u) <= radius:
            return u
        lo, hi = 0.0, 1.0
        while np.linalg.norm(np.maximum(y / (1 + hi), lower)) > radius and hi < 1e300:
            hi *= 2
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if np.linalg.norm(np.maximum(y / (1 + mid), lower)) > radius:
                lo = mid
            else:
                hi = mid
        return np.maximum(y / (1 + hi), lower)

    def train():
        theta = lower.copy()
        c0, _ = evaluate(theta)
        radius = np.sqrt(2 * c0 / lam)
        best, best_theta = np.inf, theta.copy()
        for t in range(1, iters + 1):
            obj, g = evaluate(theta)
            if obj < best:
                best, best_theta = obj, theta.copy()
            theta = project(theta - g / (lam * t), radius)
        return best, best_theta

    secs, (best, theta) = best_of(train, 1)
    return {"numpy_train_s": secs, "iterations": iters, "best_objective": best,
            "best_weights": theta.tolist()}


def cmd_qp(d):
    import cvxpy as cp
    cfg = json.load(open(f"{d}/qp.json"))
    lam, repeat = cfg["lambda"], cfg["repeat"]

    def build_and_solve():
        t0 = time.perf_counter()
        dim = cfg["dim"]
        w = cp.Variable(dim)
        xi = cp.Variable(len(cfg["examples"]))
        cons = [xi >= 0]
        n = len(cfg["examples"])
        for i, e in enumerate(cfg["examples"]):
            S = e["n_states"]
            v = cp.Variable(S)
            F = np.array(e["features"])            # rows × d
            owner = np.array(e["owner"])           # row → state
            rows, succ, prob = np.array(e["t_row"]), np.array(e["t_next"]), np.array(e["t_prob"])
            P = sp.csr_matrix((prob, (rows, succ)), shape=(F.shape[0], S))
            O = sp.csr_matrix((np.ones(len(owner)), (np.arange(len(owner)), owner)), shape=(F.shape[0], S))
            loss = np.array(e["loss"])
            cons.append(O @ v >= F @ w + loss + e["discount"] * (P @ v))
            term = np.array(e["terminals"], dtype=int)
            if len(term):
                cons.append(v[term] == 0)
            cons.append(xi[i] >= np.array(e["start"]) @ v - np.array(e["expert_counts"]) @ w)
        prob = cp.Problem(cp.Minimize(0.5 * lam * cp.sum_squares(w) + cp.sum(xi) / n), cons)
        prob.solve(solver=cp.CLARABEL)
        total = time.perf_counter() - t0
        return total, prob.solver_stats.solve_time, prob.value, w.value

    best_total, best_solve, value, w = float("inf"), float("inf"), None, None
    for _ in range(repeat):
        total, solve, value, w = build_and_solve()
        best_total, best_solve = min(best_total, total), min(best_solve, solve)
    return {"cvxpy_total_s": best_total, "clarabel_solve_s": best_solve, "objective": value,
            "weights": list(map(float, w))}


if __name__ == "__main__":
    cmd, d = sys.argv[1], sys.argv[2]
    print(json.dumps({"grid": cmd_grid, "vi": cmd_vi, "mmp": cmd_mmp, "qp": cmd_qp}[cmd](d)))
