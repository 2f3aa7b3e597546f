"""Maximum Margin Planning: learn a planner's cost function from expert demonstrations.

NumPy in and out, on the Rust library `mmp` (the same code and files as the `mmp` command):

>>> import mmp
>>> data = mmp.read_dataset("examples/nav/train/manifest.json")
>>> model = mmp.train(data)                      # `mmp train`'s defaults (bundle learner)
>>> path, cost = model.plan(features, (27, 7), (9, 9))

Datasets: :class:`GridDataset` (feature maps and expert paths), :class:`TabularDataset`
(an MDP and demonstrations, also from a gymnasium toy-text environment). Errors are
``ValueError`` for bad input and ``OSError`` for files, with the library's messages.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _mmp
from ._mmp import Model, plan, solve

__all__ = [
    "GridDataset",
    "TabularDataset",
    "Model",
    "read_dataset",
    "train",
    "plan",
    "solve",
    "generate_nav",
    "dagger",
    "coactive",
]

PathLike = Union[str, "os.PathLike[str]"]


def _field(m: Any, name: str, default: Any = None) -> Any:
    """`m[name]` for mappings, `m.name` otherwise; `default` when absent or None."""
    if isinstance(m, Mapping):
        v = m.get(name, None)
    else:
        v = getattr(m, name, None)
    return default if v is None else v


def _features(a: Any, what: str) -> np.ndarray:
    a = np.asarray(a)
    if a.dtype not in (np.float32, np.float64):
        if not np.issubdtype(a.dtype, np.number):
            raise ValueError(f"{what}: expected numbers, got dtype {a.dtype}")
        a = a.astype(np.float64)
    return a


def _cells(p: Any, what: str) -> np.ndarray:
    a = np.asarray(p)
    if a.size == 0:
        a = a.reshape(0, 2)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{what}: expected N×2 (row, col) cells, got shape {a.shape}")
    if not np.issubdtype(a.dtype, np.integer):
        if not np.all(np.isfinite(a)) or np.any(a != np.round(a)):
            raise ValueError(f"{what}: cells must be integers")
    return np.ascontiguousarray(a, dtype=np.int64)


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
        """Number of learner examples (grid paths, tabular examples)."""
        return self._inner.n_examples

    def save(self, path: PathLike) -> None:
        """Writes the dataset in its format (a grid manifest with ``.npy`` arrays beside it,
        or one ``mmp-tabular/1`` file)."""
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
      necessarily adjacent; training completes them (see ``mmp train``'s waypoints).

    Errors (``ValueError``) name the map and path: ``maps[2].paths[0][5]: ...``.
    """

    def __init__(
        self,
        maps: Sequence[Any],
        feature_names: Sequence[str],
        connectivity: int = 8,
    ) -> None:
        feats, paths, blocked, weights, costs, waypoints = [], [], [], [], [], []
        for k, m in enumerate(maps):
            what = f"maps[{k}]"
            f = _field(m, "features")
            if f is None:
                raise ValueError(f"{what}: missing 'features'")
            feats.append(_features(f, f"{what}.features"))
            ps = _field(m, "paths", [])
            paths.append([_cells(p, f"{what}.paths[{i}]") for i, p in enumerate(ps)])
            ws = _field(m, "waypoints", [])
            waypoints.append([_cells(w, f"{what}.waypoints[{i}]") for i, w in enumerate(ws)])
            b = _field(m, "blocked")
            blocked.append(None if b is None else np.ascontiguousarray(b, dtype=bool))
            weights.append(float(_field(m, "weight", 1.0)))
            tc = _field(m, "true_cost")
            costs.append(None if tc is None else np.ascontiguousarray(tc, dtype=np.float64))
        self._inner = _mmp.GridData(
            [str(n) for n in feature_names],
            int(connectivity),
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
    t = np.asarray(transitions, dtype=np.float64)
    if t.ndim == 3:
        s, a, s2 = np.nonzero(t)
        rows = np.stack([s, a, s2, t[s, a, s2]], axis=1)
        return rows, t.shape[0], t.shape[1]
    if t.ndim == 2 and t.shape[1] == 4:
        return t, None, None
    raise ValueError(
        f"transitions: expected (s, a, s', p) rows (K×4) or a dense S×A×S array, got shape {t.shape}"
    )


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
        terminals: Iterable[int] = (),
        start: Optional[Sequence[float]] = None,
        loss: str = "state",
        loss_scale: float = 1.0,
        weight: float = 1.0,
    ) -> None:
        rows, ds, da = _transition_rows(transitions)
        f = np.asarray(features, dtype=np.float64)
        if f.ndim != 2:
            raise ValueError(f"features: expected a 2-D array, got shape {f.shape}")
        demo_list = [[[int(s), int(a)] for s, a in d] for d in demos]
        seen_s = [s for d in demo_list for s, _ in d]
        seen_a = [a for d in demo_list for _, a in d]
        if n_states is None:
            cands = [ds] if ds is not None else []
            if rows.size:
                cands.append(int(max(rows[:, 0].max(), rows[:, 2].max())) + 1)
            cands += [max(seen_s) + 1] if seen_s else []
            cands += [max(terminals, default=-1) + 1]
            n_states = max(c for c in cands if c is not None)
        if n_actions is None:
            cands = [da] if da is not None else []
            if rows.size:
                cands.append(int(rows[:, 1].max()) + 1)
            cands += [max(seen_a) + 1] if seen_a else []
            n_actions = max(cands) if cands else 1
        example: dict = {
            "n_states": int(n_states),
            "n_actions": int(n_actions),
            "transitions": [[int(r[0]), int(r[1]), int(r[2]), float(r[3])] for r in rows],
            "discount": float(discount),
            "terminals": [int(s) for s in terminals],
            "demos": demo_list,
            "weight": float(weight),
        }
        key = "state_features" if f.shape[0] == n_states and n_actions > 1 else "features"
        example[key] = f.tolist()
        if start is not None:
            example["start"] = [float(p) for p in start]
        doc = {
            "format": "mmp-tabular/1",
            "loss": {"kind": loss, "scale": float(loss_scale)},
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
        episodes, e.g. collected with the environment's own ``step``.
        """
        from . import _gym

        table, n_states, n_actions, default_features, _ = _gym.transition_table(env)
        f = default_features if features is None else np.asarray(features, dtype=np.float64)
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


Dataset = Union[GridDataset, TabularDataset]


def read_dataset(path: PathLike) -> Dataset:
    """Reads a grid manifest (``mmp-grid/1``) or a tabular dataset (``mmp-tabular/1``)."""
    inner = _mmp.read_dataset(str(path))
    if isinstance(inner, _mmp.GridData):
        return GridDataset._wrap(inner)
    return TabularDataset._wrap(inner)


def train(
    dataset: Union[Dataset, PathLike],
    algo: str = "bundle",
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
    callback: Optional[Callable[[dict], Any]] = None,
    checkpoint: Optional[PathLike] = None,
    checkpoint_every: int = 10,
    resume: Optional[PathLike] = None,
    client: Any = None,
    shards: Optional[int] = None,
) -> Model:
    """Learns a cost (grid) or reward (tabular) model; ``mmp train``'s defaults throughout.

    ``algo``: ``bundle`` (default, certified gap), ``subgradient``, ``qp``, ``maxent``,
    ``projection``, ``learch``. ``lam``: λ of λ/2‖w‖², fixed. By default the MMP learners
    (bundle, subgradient, qp) choose it by 5-fold cross-validation when the data has at least
    5 paths, examples or demonstrations to hold out and the choice is estimated at ≤ 60 s on
    one core, and use 0.01 otherwise (``model.lambda_choice`` says which); ``select=True``
    cross-validates whatever it costs. ``callback(record)`` receives each iteration as a dict
    (iteration, objective, best_objective, lower_bound, gap, mean_loss, oracle_calls, weights)
    and stops training by returning ``False``. ``checkpoint``: save the learner's state there
    every ``checkpoint_every`` iterations (bundle, subgradient); ``resume``: continue from
    such a file (the result equals an uninterrupted run). The GIL is released while training;
    Ctrl-C raises ``KeyboardInterrupt`` promptly. Options that do not apply to ``algo`` or to
    the data raise ``ValueError`` before any work.

    ``client``: a ``distributed.Client``; the examples are then planned on its workers, in
    ``shards`` parts (default: one per worker), and the model is the one this function
    computes on one machine, bit for bit (see :mod:`mmp.distributed`). ``dataset`` may then
    be a dataset file, which the workers read themselves.
    """
    opts = _options(locals())
    opts["select"] = bool(select)
    ckpt = None if checkpoint is None else str(checkpoint)
    res = None if resume is None else str(resume)
    if client is not None:
        from . import distributed

        return distributed._train(
            client, dataset, opts, shards, callback, ckpt, checkpoint_every, res
        )
    config = _mmp.Config(**opts)
    if isinstance(dataset, (str, os.PathLike)):
        dataset = read_dataset(dataset)
    inner = getattr(dataset, "_inner", None)
    if inner is None:
        raise ValueError("dataset: expected an mmp.GridDataset, mmp.TabularDataset or a file")
    return _mmp.train(inner, config, callback, ckpt, checkpoint_every, res)


_CONFIG_OPTIONS = (
    "algo", "lam", "loss", "loss_scale", "iterations", "horizon", "tolerance", "threads",
    "seed", "step", "mode", "select",
)


def _options(values: Mapping[str, Any]) -> dict:
    """The configuration's keyword arguments, for building the same Config on a worker."""
    return {k: values[k] for k in _CONFIG_OPTIONS}


def dagger(
    dataset: GridDataset,
    test: Optional[GridDataset] = None,
    rounds: int = 5,
    every: int = 8,
    algo: str = "bundle",
    lam: Optional[float] = None,
    baseline: bool = True,
    seed: int = 1,
    callback: Optional[Callable[[dict], Any]] = None,
) -> Tuple[Model, list]:
    """DAgger with a simulated expert (the optimal planner under each map's ``true_cost``):
    ``mmp interactive --mode dagger``. The dataset's paths give the queries; each round plans
    them with the current model, asks the expert for the optimal path to the goal from every
    ``every``-th cell of the learner's plan, adds those paths and retrains (warm-started).
    With ``test``, each round is scored on it beside a batch baseline with as many expert
    paths for random queries. Returns ``(model, rounds)``, ``rounds`` a list of dicts
    (round, expert_paths, held_out, batch_held_out); ``callback(round)`` returning ``False``
    stops after that round."""
    config = _mmp.Config(algo, lam)
    return _mmp.dagger_py(
        _inner_of(dataset), None if test is None else _inner_of(test), int(rounds),
        int(every), config, bool(baseline), int(seed), callback,
    )


def coactive(
    dataset: GridDataset,
    rounds: int = 200,
    window: int = 16,
    step: float = 0.1,
    seed: int = 1,
    callback: Optional[Callable[[dict], Any]] = None,
) -> Tuple[Model, list]:
    """Coactive learning with a simulated user: ``mmp interactive --mode coactive``. Each
    round proposes the plan for one query, the user replaces ``window`` moves of it by the
    true-cost optimal sub-path, and the preference perceptron steps by ``step`` times the
    feature difference, projected onto the positive-cost box. Returns ``(model, rounds)``,
    ``rounds`` a list of dicts (round, regret, average_regret, improved, weights)."""
    return _mmp.coactive_py(
        _inner_of(dataset), int(rounds), int(window), float(step), int(seed), callback
    )


def _inner_of(dataset: Any) -> Any:
    inner = getattr(dataset, "_inner", None)
    if inner is None:
        raise ValueError("dataset: expected an mmp.GridDataset")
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
        int(size), int(maps), int(paths), int(test_maps), int(seed), expert, float(noise)
    )
    return GridDataset._wrap(train_), GridDataset._wrap(test_)
