"""Maximum Margin Planning: learn a planner's cost function from expert demonstrations.

NumPy in and out, on the Rust library `mmp` (the same code and files as the `mmp` command).
From the repository's root:

>>> import mmp, numpy as np
>>> data = mmp.read_dataset("examples/nav/train/manifest.json")
>>> model = mmp.train(data)                      # `mmp train`'s defaults (bundle learner)
>>> features = np.load("examples/nav/test/map0.npy")
>>> path, cost = model.plan(features, (27, 7), (9, 9))
>>> path[0].tolist(), path[-1].tolist()
([27, 7], [9, 9])

Datasets: :class:`GridDataset` (feature maps and expert paths), :class:`TabularDataset`
(an MDP and demonstrations, also from a gymnasium toy-text environment; :mod:`mmp.gym`
turns one into the arrays :func:`solve` takes), :class:`GraphDataset` (road networks and
other directed graphs with demonstrated routes, also from networkx). Arguments are converted as NumPy users
expect (lists, ints, float32, bool masks); anything else raises ``TypeError`` or
``ValueError`` naming the argument. Errors from the library are ``ValueError`` for bad
input and ``OSError`` for files, with the library's messages.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _convert as _c
from . import _mmp, gym
from ._mmp import Model

__all__ = [
    "GridDataset",
    "TabularDataset",
    "GraphDataset",
    "Model",
    "read_dataset",
    "train",
    "plan",
    "shortest_route",
    "Graph",
    "solve",
    "generate_nav",
    "generate_graph",
    "dagger",
    "coactive",
    "gym",
]

PathLike = Union[str, "os.PathLike[str]"]


def _field(m: Any, name: str, default: Any = None) -> Any:
    """`m[name]` for mappings, `m.name` otherwise; `default` when absent or None."""
    if isinstance(m, Mapping):
        v = m.get(name, None)
    else:
        v = getattr(m, name, None)
    return default if v is None else v


def _cells(p: Any, what: str) -> np.ndarray:
    if isinstance(p, (list, tuple)) and len(p) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    a = _c.array(p, what, "int64", (2,), "N×2 (row, col) cells")
    if a.shape[1] != 2:
        raise ValueError(f"{what}: expected N×2 (row, col) cells, got shape {a.shape}")
    return a


_MAP_KEYS = ("features", "paths", "blocked", "weight", "true_cost", "waypoints")


class _Dataset:
    """What both dataset kinds share: the wrapped library dataset, its size and its file."""

    _inner: Any

    @classmethod
    def _wrap(cls, inner: Any) -> Any:
        ds = cls.__new__(cls)
        ds._inner = inner
        return ds

    @property
    def n_examples(self) -> int:
        """Number of learner examples (grid paths, tabular examples, graph routes)."""
        return self._inner.n_examples

    def save(self, path: PathLike) -> None:
        """Writes the dataset in its format (a grid or graph manifest with ``.npy`` arrays
        beside it, or one ``mmp-tabular/1`` file)."""
        self._inner.save(str(path))


class GridDataset(_Dataset):
    """Feature maps with expert paths (the ``mmp-grid/1`` format in memory).

    ``maps`` is a list of dicts (or objects with these attributes):

    * ``features``: ``(H, W, d)`` float32 or float64 array, finite and ≥ 0 (float32 is used
      as is; float64 is converted once);
    * ``paths``: list of expert paths, each an ``N×2`` integer array (or list) of
      ``(row, col)`` cells, start first, consecutive cells adjacent;
    * ``blocked`` (optional): ``(H, W)`` bool array of impassable cells;
    * ``weight`` (optional, default 1): the map's weight in the objective;
    * ``true_cost`` (optional): ``(H, W)`` hidden cost, > 0, for evaluation;
    * ``waypoints`` (optional, beside or instead of ``paths``): sparse demonstrations, each
      an ``N×2`` array of ordered cells, start first and goal last, consecutive cells not
      necessarily adjacent; the default learner (``maxent``) learns them by their
      likelihood, the MMP learners complete them (see ``mmp train``'s waypoints).

    Errors (``ValueError``) name the map and path: ``maps[2].paths[0][5]: ...``.
    """

    def __init__(
        self,
        maps: Sequence[Any],
        feature_names: Sequence[str],
        connectivity: int = 8,
    ) -> None:
        feats, paths, blocked, weights, costs, waypoints = [], [], [], [], [], []
        feature_names = _c.names(feature_names, "feature_names")
        if isinstance(maps, Mapping) or isinstance(maps, (str, bytes)):
            raise TypeError("maps: expected a list of maps (dicts or objects), got one mapping")
        for k, m in enumerate(maps):
            what = f"maps[{k}]"
            if isinstance(m, Mapping):
                _c.keys(m, what, _MAP_KEYS)
            f = _field(m, "features")
            if f is None:
                raise ValueError(f"{what}: missing 'features'")
            feats.append(_c.array(f, f"{what}.features", "float", (3,), "(H, W, d)"))
            ps = _field(m, "paths", [])
            paths.append([_cells(p, f"{what}.paths[{i}]") for i, p in enumerate(ps)])
            ws = _field(m, "waypoints", [])
            waypoints.append([_cells(w, f"{what}.waypoints[{i}]") for i, w in enumerate(ws)])
            b = _field(m, "blocked")
            blocked.append(None if b is None else _c.array(b, f"{what}.blocked", "bool", (2,), "(H, W) mask"))
            weights.append(_c.number(_field(m, "weight", 1.0), f"{what}.weight"))
            tc = _field(m, "true_cost")
            costs.append(None if tc is None else _c.array(tc, f"{what}.true_cost", "float64", (2,), "(H, W)"))
        self._inner = _mmp.GridData(
            feature_names,
            _c.integer(connectivity, "connectivity"),
            feats,
            paths,
            blocked,
            weights,
            costs,
            waypoints,
        )

    @property
    def feature_names(self) -> list:
        return self._inner.feature_names

    @property
    def n_maps(self) -> int:
        return self._inner.n_maps

    def features(self, k: int) -> np.ndarray:
        """The ``(H, W, d)`` float32 features of map ``k`` (a copy)."""
        return self._inner.features(k)

    def paths(self, k: int) -> list:
        """The expert paths of map ``k``, each ``(N, 2)`` int64."""
        return self._inner.paths(k)

    def __repr__(self) -> str:
        return (
            f"mmp.GridDataset({self.n_maps} maps, {self.n_examples} paths, "
            f"features={self.feature_names})"
        )


def _transition_rows(transitions: Any) -> Tuple[np.ndarray, Optional[int], Optional[int]]:
    t = _c.array(transitions, "transitions", "float64", (2, 3), "(s, a, s', p) rows or S×A×S")
    if t.ndim == 3:
        _c.finite(t, "transitions")
        s, a, s2 = np.nonzero(t)
        rows = np.stack([s, a, s2, t[s, a, s2]], axis=1)
        return rows, t.shape[0], t.shape[1]
    if t.shape[1] != 4:
        raise ValueError(
            f"transitions: expected (s, a, s', p) rows (K×4) or a dense S×A×S array, got shape {t.shape}"
        )
    ids = t[:, :3]
    bad = ~np.isfinite(ids) | (ids != np.round(ids)) | (ids < 0)
    if bad.any():
        i, j = (int(x) for x in np.argwhere(bad)[0])
        what = ("state", "action", "next state")[j]
        raise ValueError(f"transitions[{i}][{j}]: {what} {t[i, j]} is not a non-negative integer")
    bad_p = ~np.isfinite(t[:, 3])
    if bad_p.any():
        i = int(np.argmax(bad_p))
        raise ValueError(f"transitions[{i}][3]: probability {t[i, 3]} is not finite")
    return t, None, None


def _demos(demos: Any) -> list:
    """Episodes of (state, action) pairs of non-negative integers."""
    if isinstance(demos, (str, bytes)) or not isinstance(demos, Iterable):
        raise TypeError(f"demos: expected a list of episodes, got {type(demos).__name__}")
    out = []
    for i, d in enumerate(demos):
        if isinstance(d, (str, bytes)) or not isinstance(d, Iterable):
            raise TypeError(
                f"demos[{i}]: expected an episode (a sequence of (state, action) pairs), got "
                f"{d!r}; demos is a list of episodes"
            )
        ep = []
        for j, pair in enumerate(d):
            if isinstance(pair, (str, bytes)) or not isinstance(pair, Iterable):
                raise TypeError(
                    f"demos[{i}][{j}]: expected a (state, action) pair, got {pair!r}; demos is "
                    "a list of episodes, each a list of pairs"
                )
            pair = list(pair)
            if len(pair) != 2:
                raise ValueError(f"demos[{i}][{j}]: expected a (state, action) pair, got {len(pair)} values")
            ep.append([_c.integer(pair[0], f"demos[{i}][{j}] state"), _c.integer(pair[1], f"demos[{i}][{j}] action")])
        out.append(ep)
    return out


class TabularDataset(_Dataset):
    """An MDP with demonstrations (the ``mmp-tabular/1`` format in memory), one example.

    * ``transitions``: ``(s, a, s', p)`` rows (``K×4``) or a dense ``S×A×S`` array;
    * ``features``: ``(S·A, d)`` (row ``s·A + a``) or ``(S, d)`` state features;
    * ``demos``: list of episodes, each a sequence of ``(state, action)`` pairs;
    * ``terminals``: absorbing states (value 0, no actions taken);
    * ``start``: start distribution (default: the demos' first states);
    * ``loss`` / ``loss_scale``: the margin's loss (``"state"`` or ``"action"``, DESIGN §1).

    Several examples: :func:`read_dataset` on a file. Errors (``ValueError``) name the field.
    """

    def __init__(
        self,
        transitions: Any,
        features: Any,
        discount: float,
        demos: Sequence[Sequence[Tuple[int, int]]],
        *,
        n_states: Optional[int] = None,
        n_actions: Optional[int] = None,
        terminals: Optional[Iterable[int]] = (),
        start: Optional[Sequence[float]] = None,
        loss: str = "state",
        loss_scale: float = 1.0,
        weight: float = 1.0,
    ) -> None:
        rows, ds, da = _transition_rows(transitions)
        f = _c.array(features, "features", "float64", (2,), "(S·A, d) or (S, d)")
        _c.finite(f, "features")
        discount = _c.number(discount, "discount")
        loss_scale = _c.number(loss_scale, "loss_scale")
        weight = _c.number(weight, "weight")
        if not isinstance(loss, str):
            raise TypeError(f"loss: expected \"state\" or \"action\", got {loss!r}")
        demo_list = _demos(demos)
        term = []
        if terminals is not None:
            ids = terminals if isinstance(terminals, np.ndarray) else list(terminals)
            term = _c.array(ids, "terminals", "int64", (1,)).tolist()
        for i, x in enumerate(term):
            if x < 0:
                raise ValueError(f"terminals[{i}]: {x} is negative")
        seen_s = [s for d in demo_list for s, _ in d]
        if n_states is None:
            cands = [ds] if ds is not None else []
            if rows.size:
                cands.append(int(max(rows[:, 0].max(), rows[:, 2].max())) + 1)
            cands += [max(seen_s) + 1] if seen_s else []
            cands += [max(term, default=-1) + 1]
            n_states = max(c for c in cands if c is not None)
        # the actions are the transitions' (a demonstrated action they lack is the
        # library's error, named with its demo)
        if n_actions is None:
            cands = [da] if da is not None else []
            if rows.size:
                cands.append(int(rows[:, 1].max()) + 1)
            n_actions = max(cands) if cands else 1
        n_states = _c.integer(n_states, "n_states", minimum=1)
        n_actions = _c.integer(n_actions, "n_actions", minimum=1)
        example: dict = {
            "n_states": n_states,
            "n_actions": n_actions,
            "transitions": [[int(r[0]), int(r[1]), int(r[2]), float(r[3])] for r in rows],
            "discount": discount,
            "terminals": [int(x) for x in term],
            "demos": demo_list,
            "weight": weight,
        }
        key = "state_features" if f.shape[0] == n_states and n_actions > 1 else "features"
        example[key] = f.tolist()
        if start is not None:
            st = _c.array(start, "start", "float64", (1,))
            _c.finite(st, "start")
            example["start"] = st.tolist()
        doc = {
            "format": "mmp-tabular/1",
            "loss": {"kind": loss, "scale": loss_scale},
            "examples": [example],
        }
        self._inner = _mmp.TabularData.from_json(json.dumps(doc), "<TabularDataset>")

    @classmethod
    def from_gymnasium(
        cls,
        env: Any,
        demos: Sequence[Sequence[Tuple[int, int]]],
        features: Optional[Any] = None,
        discount: float = 0.95,
        loss: str = "action",
        loss_scale: float = 1.0,
    ) -> "TabularDataset":
        """A dataset from a gymnasium toy-text environment (FrozenLake, Taxi, CliffWalking…).

        Reads the transition table ``env.unwrapped.P`` (``P[s][a] = [(p, s', r, done), …]``).
        States are the environment's observation ids; every ``done`` transition goes to one
        absorbing terminal numbered after them (state ``S``). Default features: the expected
        one-hot of each distinct reward value, ``f(s, a)_j = Σ p·[r = r_j]``, so the true reward
        is representable (weights = the reward values). ``demos`` are ``(obs, action)``
        episodes, e.g. collected with the environment's own ``step``;
        :func:`mmp.gym.transition_table` gives the same MDP as arrays for :func:`solve`.

        What to expect: :func:`train` chooses λ by cross-validation when there are at least 5
        episodes (on FrozenLake 8×8, 100 episodes: a policy 97 % as good as the expert's,
        where a fixed λ = 0.01 is no better than random); with fewer, give ``lam`` (small
        values, 1e-4…1e-5, suit rewards of this size) or ``select=True``. A trained model
        that disagrees with most demonstrated actions comes with a ``UserWarning``. On
        deterministic FrozenLake with every episode from one start, the max-margin objective
        is met by a reward that makes falling in a hole cheap; ``algo="maxent"`` recovers the
        goal there (BENCHMARKS.md, gymnasium).
        """
        from . import _gym

        table, n_states, n_actions, default_features, _ = _gym.transition_table(env)
        f = (
            default_features
            if features is None
            else _c.array(features, "features", "float64", (2,), "(S, d) or (S·A, d)")
        )
        if f.shape[0] not in (n_states, (n_states + 1) * n_actions, n_states * n_actions):
            raise ValueError(
                f"features: {f.shape[0]} rows, expected {n_states} (states) or "
                f"{(n_states + 1) * n_actions} (state-actions, with the terminal)"
            )
        if f.shape[0] == n_states:
            f = np.vstack([np.repeat(f, n_actions, axis=0), np.zeros((n_actions, f.shape[1]))])
        elif f.shape[0] == n_states * n_actions:
            f = np.vstack([f, np.zeros((n_actions, f.shape[1]))])
        return cls(
            table,
            f,
            discount,
            demos,
            n_states=n_states + 1,
            n_actions=n_actions,
            terminals=[n_states],
            loss=loss,
            loss_scale=loss_scale,
        )

    def shape(self, k: int = 0) -> Tuple[int, int, int]:
        """(states, actions, feature dimension) of example ``k``."""
        return self._inner.shape(k)

    def __repr__(self) -> str:
        s, a, d = self.shape(0)
        return f"mmp.TabularDataset({self.n_examples} examples; example 0: {s} states, {a} actions, {d} features)"


_GRAPH_KEYS = (
    "edges", "features", "n_nodes", "coords", "routes", "route_edges", "weight", "true_cost",
)


def _index_lists(value: Any, what: str) -> list:
    """A list of routes, each a list of nonnegative ints (nodes or edges)."""
    if isinstance(value, np.ndarray) and value.ndim == 2:
        value = list(value)
    out = []
    for i, r in enumerate(value):
        a = _c.array(r, f"{what}[{i}]", "int64", (1,), "a list of ids")
        if a.size and a.min() < 0:
            j = int(np.argmax(a < 0))
            raise ValueError(f"{what}[{i}][{j}]: {int(a[j])} is negative (ids are ≥ 0)")
        out.append([int(x) for x in a])
    return out


class GraphDataset(_Dataset):
    """Directed graphs with edge features and demonstrated routes (the ``mmp-graph/1``
    format in memory, DESIGN §2b): road networks and trips, or any graph a planner routes on.

    ``graphs`` is a list of dicts (or objects with these attributes):

    * ``edges``: ``(E, 2)`` integer array of (from-node, to-node) ids (a two-way road is two
      edges; parallel edges allowed);
    * ``features``: ``(E, d)`` float array, finite and ≥ 0, one row per edge (put the length
      among them, named ``length`` or ``length_<unit>``, for length-weighted overlaps);
    * ``routes``: demonstrations as node lists (consecutive nodes joined by exactly one edge)
      and/or ``route_edges``: as edge-index lists (needed across parallel edges);
    * ``n_nodes`` (optional, default the largest id + 1), ``coords`` (optional ``(N, 2)``
      node positions: A* and pictures), ``weight`` (default 1), ``true_cost`` (optional
      ``(E,)``, > 0: the cost ratio of evaluation).

    The cost of an edge is ``bias + weights·φ(e)``; the loss Hamming over edges.
    :meth:`from_networkx` builds one from a networkx graph. Errors (``ValueError``) name the
    graph, field and index: ``graphs[0].routes[2][4]: no edge from node 7 to node 9``.
    """

    node_ids: Optional[list]

    def __init__(self, graphs: Sequence[Any], feature_names: Sequence[str]) -> None:
        feature_names = _c.names(feature_names, "feature_names")
        if isinstance(graphs, Mapping) or isinstance(graphs, (str, bytes)):
            raise TypeError("graphs: expected a list of graphs (dicts or objects), got one mapping")
        cols: dict = {k: [] for k in _GRAPH_KEYS}
        for k, g in enumerate(graphs):
            what = f"graphs[{k}]"
            if isinstance(g, Mapping):
                _c.keys(g, what, _GRAPH_KEYS)
            e = _field(g, "edges")
            f = _field(g, "features")
            if e is None or f is None:
                raise ValueError(f"{what}: missing {'edges' if e is None else 'features'}")
            cols["edges"].append(_c.array(e, f"{what}.edges", "int64", (2,), "(E, 2) node ids"))
            fa = _c.array(f, f"{what}.features", "float64", (2,), "(E, d)")
            _c.finite(fa, f"{what}.features")
            cols["features"].append(fa)
            n = _field(g, "n_nodes")
            cols["n_nodes"].append(_c.integer(n, f"{what}.n_nodes", allow_none=True))
            c = _field(g, "coords")
            cols["coords"].append(None if c is None else _c.array(c, f"{what}.coords", "float64", (2,), "(N, 2)"))
            cols["routes"].append(_index_lists(_field(g, "routes", []), f"{what}.routes"))
            cols["route_edges"].append(_index_lists(_field(g, "route_edges", []), f"{what}.route_edges"))
            cols["weight"].append(_c.number(_field(g, "weight", 1.0), f"{what}.weight"))
            t = _field(g, "true_cost")
            cols["true_cost"].append(None if t is None else _c.array(t, f"{what}.true_cost", "float64", (1,), "(E,)"))
        self._inner = _mmp.GraphData(
            feature_names, cols["edges"], cols["features"], cols["n_nodes"], cols["coords"],
            cols["routes"], cols["route_edges"], cols["weight"], cols["true_cost"],
        )
        self.node_ids = None

    @classmethod
    def _wrap(cls, inner: Any) -> Any:
        ds = super()._wrap(inner)
        ds.node_ids = None
        return ds

    @classmethod
    def from_networkx(
        cls,
        graph: Any,
        features: Sequence[str],
        routes: Sequence[Sequence[Any]] = (),
        *,
        coords: Optional[Tuple[str, str]] = ("x", "y"),
        true_cost: Optional[str] = None,
        weight: float = 1.0,
    ) -> "GraphDataset":
        """A one-graph dataset from a networkx ``DiGraph`` or ``MultiDiGraph`` (an undirected
        graph becomes both directions of each edge).

        ``features``: edge attribute names, each present on every edge with a number ≥ 0
        (the model's feature names); ``routes``: node lists in the graph's own node ids, or,
        across parallel edges of a MultiDiGraph, lists of ``(u, v, key)`` edges;
        ``coords``: the node attributes of the position (osmnx's and pyrosm's ``x``/``y``;
        ignored unless every node has both; ``None``: none); ``true_cost``: an edge
        attribute with a hidden cost (> 0) for evaluation.

        Nodes are numbered in ``graph.nodes`` order; ``dataset.node_ids[i]`` is node i's id
        in ``graph``, :meth:`node_index` the reverse.
        """
        if not hasattr(graph, "is_directed"):
            raise TypeError(f"graph: expected a networkx graph, got {type(graph).__name__}")
        features = _c.names(features, "features")
        if not graph.is_directed():
            graph = graph.to_directed()
        multi = graph.is_multigraph()
        ids = list(graph.nodes)
        index = {v: i for i, v in enumerate(ids)}
        edge_list = list(graph.edges(keys=True, data=True)) if multi else [
            (u, v, None, d) for u, v, d in graph.edges(data=True)
        ]
        edges = np.empty((len(edge_list), 2), dtype=np.int64)
        feats = np.empty((len(edge_list), len(features)), dtype=np.float64)
        truth = np.empty(len(edge_list)) if true_cost is not None else None
        edge_of: dict = {}
        for e, (u, v, key, data) in enumerate(edge_list):
            edges[e] = (index[u], index[v])
            edge_of[(u, v, key)] = e
            for j, name in enumerate(features):
                if name not in data:
                    raise ValueError(f"edge ({u!r}, {v!r}{'' if key is None else f', {key!r}'}): no attribute {name!r}")
                feats[e, j] = _c.number(data[name], f"edge ({u!r}, {v!r}).{name}")
            if truth is not None:
                if true_cost not in data:
                    raise ValueError(f"edge ({u!r}, {v!r}): no attribute {true_cost!r} (true_cost)")
                truth[e] = _c.number(data[true_cost], f"edge ({u!r}, {v!r}).{true_cost}")
        route_edges = []
        for p, r in enumerate(routes):
            r = list(r)
            if r and isinstance(r[0], tuple) and len(r[0]) == 3:
                try:
                    route_edges.append([edge_of[tuple(t)] for t in r])
                except KeyError as err:
                    raise ValueError(f"routes[{p}]: no edge {err.args[0]!r} in the graph") from None
                continue
            out = []
            for i in range(1, len(r)):
                u, v = r[i - 1], r[i]
                if u not in index or v not in index:
                    bad = u if u not in index else v
                    raise ValueError(f"routes[{p}][{i}]: node {bad!r} is not in the graph")
                if multi:
                    keys = list(graph[u][v]) if graph.has_edge(u, v) else []
                else:
                    keys = [None] if graph.has_edge(u, v) else []
                if not keys:
                    raise ValueError(f"routes[{p}][{i}]: no edge from node {u!r} to node {v!r}")
                if len(keys) > 1:
                    raise ValueError(
                        f"routes[{p}][{i}]: {len(keys)} parallel edges lead from node {u!r} to node {v!r}: "
                        "give the route as (u, v, key) edges"
                    )
                out.append(edge_of[(u, v, keys[0])])
            if len(r) < 2:
                raise ValueError(f"routes[{p}]: {len(r)} nodes: a route needs the start and the goal at least")
            route_edges.append(out)
        xy = None
        if coords is not None:
            cx, cy = coords
            attrs = graph.nodes
            if all(cx in attrs[v] and cy in attrs[v] for v in ids):
                xy = np.array([[float(attrs[v][cx]), float(attrs[v][cy])] for v in ids])
        ds = cls(
            [{"edges": edges, "features": feats, "n_nodes": len(ids), "coords": xy,
              "route_edges": route_edges, "weight": weight, "true_cost": truth}],
            features,
        )
        ds.node_ids = ids
        return ds

    def node_index(self, node: Any) -> int:
        """The index of a networkx node id (datasets built by :meth:`from_networkx`)."""
        if self.node_ids is None:
            raise ValueError("node_index: this dataset was not built from a networkx graph; its nodes are 0..N-1")
        try:
            return self.node_ids.index(node)
        except ValueError:
            raise ValueError(f"node {node!r} is not in the graph") from None

    @property
    def feature_names(self) -> list:
        return self._inner.feature_names

    @property
    def n_graphs(self) -> int:
        return self._inner.n_graphs

    def shape(self, k: int = 0) -> Tuple[int, int]:
        """(nodes, edges) of graph ``k``."""
        return self._inner.shape(_c.integer(k, "k"))

    def edges(self, k: int = 0) -> np.ndarray:
        """The ``(E, 2)`` int64 (from-node, to-node) edges of graph ``k``."""
        return self._inner.edges(_c.integer(k, "k"))

    def features(self, k: int = 0) -> np.ndarray:
        """The ``(E, d)`` float64 edge features of graph ``k`` (a copy)."""
        return self._inner.features(_c.integer(k, "k"))

    def coords(self, k: int = 0) -> Optional[np.ndarray]:
        """The ``(N, 2)`` node coordinates of graph ``k``, or None."""
        return self._inner.coords(_c.integer(k, "k"))

    def routes(self, k: int = 0) -> list:
        """The demonstrated routes of graph ``k`` as node lists."""
        return self._inner.routes(_c.integer(k, "k"))

    def route_edges(self, k: int = 0) -> list:
        """The demonstrated routes of graph ``k`` as edge lists."""
        return self._inner.route_edges(_c.integer(k, "k"))

    def __repr__(self) -> str:
        n, e = self.shape(0)
        return (
            f"mmp.GraphDataset({self.n_graphs} graph(s), {self.n_examples} routes; graph 0: "
            f"{n} nodes, {e} edges; features={self.feature_names})"
        )


Dataset = Union[GridDataset, TabularDataset, GraphDataset]


def read_dataset(path: PathLike) -> Union[GridDataset, TabularDataset, GraphDataset]:
    """Reads a grid manifest (``mmp-grid/1``) as a :class:`GridDataset`, a tabular dataset
    (``mmp-tabular/1``) as a :class:`TabularDataset` or a graph manifest (``mmp-graph/1``)
    as a :class:`GraphDataset` (check with ``isinstance``)."""
    inner = _mmp.read_dataset(str(path))
    if isinstance(inner, _mmp.GridData):
        return GridDataset._wrap(inner)
    if isinstance(inner, _mmp.GraphData):
        return GraphDataset._wrap(inner)
    return TabularDataset._wrap(inner)


def train(
    dataset: Union[Dataset, PathLike],
    algo: Optional[str] = None,
    lam: Optional[float] = None,
    loss: Optional[str] = None,
    loss_scale: Optional[float] = None,
    iterations: Optional[int] = None,
    horizon: Optional[int] = None,
    tolerance: Optional[float] = None,
    threads: Optional[int] = None,
    seed: Optional[int] = None,
    step: Optional[str] = None,
    mode: Optional[str] = None,
    select: bool = False,
    signed_weights: Optional[bool] = None,
    callback: Optional[Callable[[dict], Any]] = None,
    checkpoint: Optional[PathLike] = None,
    checkpoint_every: int = 10,
    resume: Optional[PathLike] = None,
    client: Any = None,
    shards: Optional[int] = None,
    worker_timeout: Optional[float] = None,
) -> Model:
    """Learns a cost (grid, graph) or reward (tabular) model; ``mmp train``'s defaults throughout.

    ``algo``: ``bundle`` (default, certified gap), ``subgradient``, ``qp``, ``maxent``,
    ``projection``, ``learch``; on grid datasets with waypoint demonstrations the default is
    ``maxent``, which learns them by their likelihood (latent MaxEnt) where the others
    complete them (CCCP). ``lam``: λ of λ/2‖w‖², fixed. By default the MMP learners
    (bundle, subgradient, qp) choose it by 5-fold cross-validation when the data has at least
    5 paths, routes, examples or demonstrations to hold out and the choice is estimated at ≤ 60 s on
    one core, and use 0.01 otherwise (``model.lambda_choice`` says which); ``select=True``
    cross-validates whatever it costs. ``learch`` without ``iterations`` chooses its number
    of trees (10–500; on graphs 0–200, boosting on the linear model) and step (η, η/5) by
    the same cross-validation under the same conditions (``model.report["trees_choice"]``),
    else fits 500 (graphs: 50). ``signed_weights=True`` (grid and graph data; not ``learch``,
    not with ``client=``) lets weights take either sign — a cost that falls with a feature,
    such as tracks cheaper than open ground — with the cost kept ≥ ℓ + ε over the training
    features' range (complement features, folded back); the model then has a cost floor
    (``model.cost_floor``) below which no cell or edge is costed on maps outside that range.
    ``False`` keeps every weight ≥ 0; ``None`` (default) lets the cross-validation that
    chooses λ choose the signs too on grid and graph data (the lower held-out score;
    ``model.report["sign_selection"]``), and is nonnegative when λ is not chosen so.
    ``learch_step`` defaults to 0.5 (graphs 0.02),
    ``learch_margin`` to 0.5 (graphs 0). ``callback(record)`` receives each iteration as a dict
    (``phase`` ``"iteration"``, ``weights`` and the fields of ``mmp train --log``'s lines:
    iteration, objective, best_objective, lower_bound, gap, mean_loss, step_size,
    subgradient_norm, oracle_calls; a number that is not finite yet, such as the gap before
    the first lower bound, is ``None``) and, while a learner without iterations of its own
    solves (``qp``, every 50 ms) or λ is being chosen, ``{"phase": "waiting", "elapsed_s":
    …}``; returning ``False`` (or any falsy value but ``None``, e.g. ``np.False_``) stops
    training, an exception it raises propagates. ``threads``: the planning threads of this
    call (a pool of its own; calls may differ). ``checkpoint``: save the learner's state there
    every ``checkpoint_every`` iterations (bundle, subgradient); ``resume``: continue from
    such a file (the result equals an uninterrupted run). The GIL is released while training;
    Ctrl-C raises ``KeyboardInterrupt`` promptly. Options that do not apply to ``algo`` or to
    the data raise ``ValueError`` before any work.

    ``client``: a ``distributed.Client``; the examples are then planned on its workers, in
    ``shards`` parts (default: one per worker), and the model is the one this function
    computes on one machine, bit for bit (see :mod:`mmp.distributed`). ``dataset`` may then
    be a dataset file, which the workers read themselves. Workers may die, leave or join
    mid-run: their shards are rebuilt elsewhere and the model does not change; a round with
    no live worker for ``worker_timeout`` seconds (default 60) raises
    :class:`mmp.distributed.RoundError`, as does a shard that cannot be planned anywhere.
    """
    opts = _checked_options(locals())
    checkpoint_every = _c.integer(checkpoint_every, "checkpoint_every", minimum=1)
    ckpt = None if checkpoint is None else str(checkpoint)
    res = None if resume is None else str(resume)
    if client is not None:
        from . import distributed

        timeout = _c.number(worker_timeout, "worker_timeout", allow_none=True)
        return distributed._train(
            client, dataset, opts, shards, callback, ckpt, checkpoint_every, res, timeout
        )
    for name, value in (("shards", shards), ("worker_timeout", worker_timeout)):
        if value is not None:
            raise ValueError(f"{name}: {value!r}: only with client= (distributed training)")
    config = _mmp.Config(**opts)
    if isinstance(dataset, (str, os.PathLike)):
        dataset = read_dataset(dataset)
    inner = getattr(dataset, "_inner", None)
    if inner is None:
        raise ValueError("dataset: expected an mmp.GridDataset, mmp.TabularDataset, mmp.GraphDataset or a file")
    return _mmp.train(inner, config, callback, ckpt, checkpoint_every, res)


def _flag(name: str, allow_none: bool = False) -> Callable[[Any], Optional[bool]]:
    def check(value: Any) -> Optional[bool]:
        if value is None and allow_none:
            return None
        if not isinstance(value, (bool, np.bool_)):
            expected = "True, False or None" if allow_none else "True or False"
            raise TypeError(f"{name}: expected {expected}, got {value!r}")
        return bool(value)

    return check


# The training options of `train` (its signature spells them for users) with the conversion
# and range check of each, by name: the one list that `_options`, `_checked_options` and
# `_mmp.Config` (which takes them as keywords) agree on (`tests/test_api.py` checks it).
_TRAINING_OPTIONS: Mapping[str, Callable[[Any], Any]] = {
    "algo": lambda v: _c.text(v, "algo"),
    "lam": lambda v: _c.number(v, "lam", allow_none=True),
    "loss": lambda v: _c.text(v, "loss"),
    "loss_scale": lambda v: _c.number(v, "loss_scale", allow_none=True),
    "iterations": lambda v: _c.integer(v, "iterations", minimum=1, allow_none=True),
    "horizon": lambda v: _c.integer(v, "horizon", minimum=1, allow_none=True),
    "tolerance": lambda v: _c.number(v, "tolerance", allow_none=True),
    "threads": lambda v: _c.integer(v, "threads", minimum=1, maximum=4096, allow_none=True),
    "seed": lambda v: _c.integer(v, "seed", allow_none=True),
    "step": lambda v: _c.text(v, "step"),
    "mode": lambda v: _c.text(v, "mode"),
    "select": _flag("select"),
    "signed_weights": _flag("signed_weights", allow_none=True),
}


def _options(values: Mapping[str, Any]) -> dict:
    """The configuration's keyword arguments, for building the same Config on a worker."""
    return {k: values[k] for k in _TRAINING_OPTIONS}


def _checked_options(values: Mapping[str, Any]) -> dict:
    """:func:`_options` with every value converted and range-checked by name."""
    return {k: convert(values[k]) for k, convert in _TRAINING_OPTIONS.items()}


def dagger(
    dataset: Union[GridDataset, GraphDataset],
    test: Optional[Union[GridDataset, GraphDataset]] = None,
    rounds: int = 5,
    every: int = 8,
    algo: str = "bundle",
    lam: Optional[float] = None,
    baseline: bool = True,
    seed: int = 1,
    callback: Optional[Callable[[dict], Any]] = None,
    queries: str = "fresh",
    signed_weights: Optional[bool] = None,
    candidates: Optional[int] = None,
) -> Tuple[Model, list]:
    """DAgger with a simulated expert (the optimal planner under each map's or graph's
    ``true_cost``): ``mmp interactive --mode dagger``, on grid maps (cells) and road networks
    (nodes of routes) alike. Round 0 fits the dataset's paths (λ chosen by
    cross-validation unless ``lam`` is given); each later round plans queries with the
    current model (``queries="fresh"``: as many new random ones as there are paths, labelled
    from the start on; ``"original"``: the dataset's own, labelled after the start), asks
    the expert for the optimal path to the goal from every ``every``-th cell of the
    learner's plan, adds the new paths and retrains (warm-started) with round 0's λ kept per
    original path (λ_r = λ₀·n₀/n_r). With ``test``, each round is scored on it beside a
    batch baseline with as many expert paths for random queries. Returns
    ``(model, rounds)``, ``rounds`` a list of dicts (round, expert_paths, aggregate,
    held_out, batch_held_out, lambda); ``callback(round)`` returning ``False`` stops after
    that round. ``signed_weights``: as for :func:`train`, decided at round 0 and kept (DAgger and
    its baseline alike). ``candidates`` (fresh queries): each round plans that many random
    queries for each one asked, asks the expert about the first half as they come and about
    the plans of the rest the model doubts most (the largest hinge each plan would pay as a
    demonstration, relative to its cost); 1 asks about random queries as they come;
    ``None``: 16 with fresh queries, 1 with the original ones."""
    config = _mmp.Config(
        _c.text(algo, "algo", allow_none=False),
        _c.number(lam, "lam", allow_none=True),
        signed_weights=_flag("signed_weights", allow_none=True)(signed_weights),
    )
    return _mmp.dagger_py(
        _inner_of(dataset), None if test is None else _inner_of(test),
        _c.integer(rounds, "rounds", minimum=1), _c.integer(every, "every", minimum=1),
        config, bool(baseline), _c.integer(seed, "seed"), callback,
        _c.text(queries, "queries", allow_none=False),
        _c.integer(candidates, "candidates", minimum=1, allow_none=True),
    )


def coactive(
    dataset: Union[GridDataset, GraphDataset],
    rounds: int = 200,
    window: int = 16,
    step: float = 0.1,
    seed: int = 1,
    callback: Optional[Callable[[dict], Any]] = None,
    test: Optional[Union[GridDataset, GraphDataset]] = None,
    normalized: bool = False,
    averaged: bool = True,
    signed_weights: bool = False,
) -> Tuple[Model, list]:
    """Coactive learning with a simulated user: ``mmp interactive --mode coactive``. Each
    round proposes the plan for one query, the user replaces ``window`` moves (edges, on a
    graph) of it by the true-cost optimal sub-path, and the preference perceptron steps by ``step`` times the
    feature difference Δ (``normalized``: by ``step``·Δ/‖Δ‖), projected onto the positive-cost
    box. The model is the averaged iterate θ̄ (the mean of θ over the rounds; ``averaged=False``:
    the last θ). With ``test``, the model's held-out cost ratio is scored every 10 rounds and
    at the last. Returns ``(model, rounds)``, ``rounds`` a list of dicts (round, regret,
    average_regret, improved, weights, averaged, held_out). ``signed_weights=True``: weights of
    either sign (as for :func:`train`; the perceptron runs on each feature and its
    complement, and the weights reported are folded back onto the features)."""
    return _mmp.coactive_py(
        _inner_of(dataset), _c.integer(rounds, "rounds", minimum=1),
        _c.integer(window, "window", minimum=1), _c.number(step, "step"),
        _c.integer(seed, "seed"), callback, None if test is None else _inner_of(test),
        bool(normalized), bool(averaged), _flag("signed_weights")(signed_weights),
    )


def _inner_of(dataset: Any) -> Any:
    inner = getattr(dataset, "_inner", None)
    if inner is None:
        raise ValueError("dataset: expected an mmp.GridDataset or mmp.GraphDataset")
    return inner


def generate_nav(
    size: int = 128,
    maps: int = 2,
    paths: int = 4,
    test_maps: int = 4,
    seed: int = 1,
    expert: str = "roads",
    noise: float = 0.0,
) -> Tuple[GridDataset, GridDataset]:
    """Generated terrain (8 features) with an expert's paths, as ``mmp gen nav`` makes it:
    ``(training, held_out)`` datasets with ``true_cost`` arrays. ``expert``: ``roads``,
    ``trees`` or ``nonlinear``; ``noise``: σ of the expert's log-normal cost noise.
    Requests that cannot fit in memory raise ``ValueError`` before allocating."""
    train_, test_ = _mmp.generate_nav(
        _c.integer(size, "size", minimum=1), _c.integer(maps, "maps", minimum=1),
        _c.integer(paths, "paths", minimum=1), _c.integer(test_maps, "test_maps"),
        _c.integer(seed, "seed"), _c.text(expert, "expert", allow_none=False),
        _c.number(noise, "noise"),
    )
    return GridDataset._wrap(train_), GridDataset._wrap(test_)


def generate_graph(
    nodes: int = 10_000,
    routes: int = 100,
    test_routes: int = 100,
    seed: int = 1,
) -> Tuple[GraphDataset, GraphDataset]:
    """A synthetic road network with a hidden driver's routes, as ``mmp gen graph`` makes
    it: ``(training, held_out)`` graph datasets on the same network (other trips), with
    ``true_cost`` arrays. The driver's cost is not linear in the six edge features
    (``length_km``, ``time_min``, ``primary``, ``secondary``, ``residential``, ``lanes``).
    Requests that cannot fit in memory raise ``ValueError`` before allocating."""
    train_, test_ = _mmp.generate_graph(
        _c.integer(nodes, "nodes", minimum=1), _c.integer(routes, "routes", minimum=1),
        _c.integer(test_routes, "test_routes"), _c.integer(seed, "seed"),
    )
    return GraphDataset._wrap(train_), GraphDataset._wrap(test_)


def shortest_route(
    edges: Any,
    costs: Any,
    start: int,
    goal: int,
    n_nodes: Optional[int] = None,
) -> Tuple[np.ndarray, np.ndarray, float]:
    """The cheapest route on a directed graph (``edges``: ``(E, 2)`` from-node, to-node ids;
    ``costs``: ``(E,)``, > 0, +inf impassable; ``n_nodes`` default the largest id + 1) from
    node ``start`` to node ``goal`` by Dijkstra: ``(nodes, edges, cost)``, the route's
    nodes and edge indices as int64 arrays. No route raises ``ValueError``. For many
    searches on one graph, build a :class:`Graph` once."""
    return _mmp.shortest_route(
        _c.array(edges, "edges", "int64", (2,), "(E, 2) node ids"),
        _c.array(costs, "costs", "float64", (1,), "(E,) costs"),
        _c.integer(start, "start"),
        _c.integer(goal, "goal"),
        _c.integer(n_nodes, "n_nodes", allow_none=True),
    )


class Graph:
    """A directed graph built once for many searches, as SciPy's prebuilt ``csgraph``:
    ``edges`` an ``(E, 2)`` array of from-node, to-node ids (parallel edges and self-loops
    allowed), ``n_nodes`` default the largest id + 1. Every search takes the ``(E,)`` edge
    ``costs`` of its call (> 0; +inf for an edge that may not be used) in the order of
    ``edges``, checks them (a cost ≤ 0 or NaN raises ``ValueError`` naming the edge) and
    is exact (Dijkstra; Dial's buckets when the finite costs lie within a factor 65 536).

    >>> import mmp, numpy as np
    >>> g = mmp.Graph([[0, 1], [1, 2], [0, 2]])
    >>> g.distances([1.0, 1.0, 3.0], 0).tolist()
    [0.0, 1.0, 2.0]
    >>> g.shortest_route([1.0, 1.0, 3.0], 0, 2)[0].tolist()
    [0, 1, 2]
    """

    def __init__(self, edges: Any, n_nodes: Optional[int] = None) -> None:
        self._inner = _mmp.Graph(
            _c.array(edges, "edges", "int64", (2,), "(E, 2) node ids"),
            _c.integer(n_nodes, "n_nodes", allow_none=True),
        )

    @property
    def n_nodes(self) -> int:
        """Nodes."""
        return self._inner.n_nodes

    @property
    def n_edges(self) -> int:
        """Edges."""
        return self._inner.n_edges

    def _costs(self, costs: Any) -> np.ndarray:
        return _c.array(costs, "costs", "float64", (1,), "(E,) edge costs")

    def distances(self, costs: Any, source: int) -> np.ndarray:
        """The cheapest cost from node ``source`` to every node (float64, +inf where no
        route leads): one-to-all Dijkstra."""
        return self._inner.distances(self._costs(costs), _c.integer(source, "source"))

    def distances_to(self, costs: Any, target: int) -> np.ndarray:
        """The cheapest cost from every node to node ``target`` (float64, +inf where no
        route leads): all-to-one, the search over the incoming edges."""
        return self._inner.distances_to(self._costs(costs), _c.integer(target, "target"))

    def shortest_route(self, costs: Any, start: int, goal: int) -> Tuple[np.ndarray, np.ndarray, float]:
        """The cheapest route from ``start`` to ``goal``: ``(nodes, edges, cost)``, its nodes
        and edge indices as int64 arrays. No route raises ``ValueError``."""
        return self._inner.shortest_route(
            self._costs(costs), _c.integer(start, "start"), _c.integer(goal, "goal")
        )

    def __repr__(self) -> str:
        return f"mmp.Graph({self.n_nodes} nodes, {self.n_edges} edges)"


def plan(
    cost_map: Any,
    start: Any,
    goal: Any,
    blocked: Any = None,
    connectivity: int = 8,
) -> Tuple[np.ndarray, float]:
    """The cheapest path on an ``(H, W)`` cost map (costs > 0; +inf or ``blocked`` cells are
    impassable) from ``start`` to ``goal`` (``(row, col)`` pairs): ``(path, cost)``, the path
    an ``(N, 2)`` int64 array of cells. Moves are 4- or 8-connected, a move costing
    len·(c(x) + c(x'))/2 (no corner cutting). Ctrl-C interrupts it."""
    return _mmp.plan(
        _c.array(cost_map, "cost_map", "float64", (2,), "(H, W) costs"),
        _c.cell(start, "start"),
        _c.cell(goal, "goal"),
        None if blocked is None else _c.array(blocked, "blocked", "bool", (2,), "(H, W) mask"),
        _c.integer(connectivity, "connectivity"),
    )


def solve(
    transitions: Any,
    reward: Any,
    discount: float,
    terminals: Any = None,
) -> Tuple[np.ndarray, np.ndarray]:
    """Optimal values and a greedy policy of a tabular MDP by value iteration:
    ``transitions`` are ``(s, a, s', p)`` rows (``K×4``), ``reward`` an ``(S, A)`` array,
    ``terminals`` absorbing states (value 0, policy −1). Returns ``(values, policy)``;
    :func:`mmp.gym.transition_table` gives the arrays of a gymnasium environment. Ctrl-C
    interrupts it at once (the abandoned solve finishes in the background)."""
    t = _c.array(transitions, "transitions", "float64", (2,), "(s, a, s', p) rows")
    r = _c.array(reward, "reward", "float64", (2,), "(S, A)")
    term = None
    if terminals is not None:
        term = _c.array(terminals, "terminals", "int64", (1,), "state ids")
    return _mmp.solve(t, r, _c.number(discount, "discount"), term)
