"""Training past one machine, on Dask's distributed scheduler.

Every MMP round needs of the data only the loss-augmented plan of each example at the
current weights. Here the examples are split into *shards* (contiguous maps of a grid
dataset, examples of a tabular one, or routes of a graph dataset — one large road network
splits by its routes, each shard holding the graphs of its routes) that live on the
workers: a worker builds a shard once (reading only its maps from shared storage when the
dataset is a file, or from a copy the driver sends when it is in memory) and keeps it
across rounds. Each round the driver
sends the weights (a few floats), every shard plans its examples in Rust (GIL released) and
returns per-example values, losses and feature counts; the driver runs the bundle QP or the
subgradient step in the library (``train_remote``), reducing in example order. The model is
therefore the one :func:`mmp.train` computes on one machine with the same parameters, bit
for bit, wherever the shards were planned.

Faults. The driver places each shard on one live worker (its task pinned there, never to a
worker that is gone) and follows the cluster as it is:

* a shard whose worker died or left, or that its worker no longer holds (a worker restarted
  at the same address), is rebuilt on the least loaded live worker — re-read from the file,
  or re-sent from the driver's copy of an in-memory dataset, which the driver keeps for the
  whole run — and only that shard's task of the round is redone;
* at the start of each round, a worker that joined takes shards from the busiest workers
  (whenever two workers' shard counts differ by 2 or more);
* a round that cannot complete raises :class:`RoundError` naming the shard and the cause:
  no live worker for ``worker_timeout`` seconds (default :data:`WORKER_TIMEOUT_S`, 60), a
  task that raised on :data:`RETRIES` + 1 tries (a different worker each time when there is
  one), a shard whose worker died under it :data:`MAX_LOSSES` times in one round (the shard
  itself may be what kills them: out of memory), or a file no live worker could read. With
  ``checkpoint=`` the error names the file to pass as ``resume=``, which continues the run
  exactly (a running scheduler is needed, so this is not a doctest)::

    from distributed import Client
    client = Client("tcp://scheduler:8786")
    try:
        model = mmp.train("tiles/manifest.json", client=client, checkpoint="run.ckpt")
    except mmp.distributed.RoundError as e:
        print(e.shard, e.cause, e.checkpoint)   # later: mmp.train(..., resume=e.checkpoint)

A worker that hangs without dying is noticed when the scheduler removes it (Dask's
``distributed.scheduler.worker-ttl``). Invalid data (``ValueError`` from the library: a
negative feature, a path through a blocked cell, …) is raised as it is, naming the file and
map, since no other worker would read it differently.

From a shell: ``python -m mmp.distributed train MANIFEST -o MODEL.json --scheduler tcp://…``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _mmp

__all__ = ["RoundError", "ShardMissing", "WORKER_TIMEOUT_S", "RETRIES", "MAX_LOSSES", "main"]

#: Seconds a round waits for a live worker before it raises :class:`RoundError`.
WORKER_TIMEOUT_S = 60.0
#: Times a shard's task that raised is tried again within one round.
RETRIES = 2
#: Worker deaths under one shard's task within one round before :class:`RoundError`.
MAX_LOSSES = 3
#: Seconds between two looks at the cluster while a round's tasks run.
_POLL_S = 0.1
#: Seconds to fetch a finished task's (small) result before counting it lost.
_RESULT_TIMEOUT_S = 10.0

# on each worker process: the shards of the runs it takes part in, by (run, shard index)
_SHARDS: Dict[Tuple[str, int], Any] = {}


class RoundError(RuntimeError):
    """A round that could not complete.

    ``shard``: the shard that could not be planned (``"shard 1 (maps 2..4 of …)"``), or
    ``None`` when the cluster had no worker; ``cause``: the exception, or a sentence;
    ``checkpoint``: the checkpoint file to pass as ``resume=`` (``None`` without
    ``checkpoint=``)."""

    def __init__(
        self,
        message: str,
        shard: Optional[str] = None,
        cause: Any = None,
        checkpoint: Optional[str] = None,
    ) -> None:
        super().__init__(message)
        self.shard = shard
        self.cause = cause
        self.checkpoint = checkpoint


class ShardMissing(LookupError):
    """Raised on a worker asked to plan a shard it does not hold (it was restarted at the
    same address); the driver rebuilds the shard."""


def _describe(index: int, noun: str, start: int, end: int, source: Any) -> str:
    where = f" of {source}" if isinstance(source, str) else ""
    return f"shard {index} ({noun} {start}..{end}{where})"


# ---- on the workers ---------------------------------------------------------------------


def _build_task(run: str, index: int, noun: str, start: int, end: int, first: int, source: Any,
                opts: dict) -> None:
    """Builds shard `index` of `run` on this worker (replacing any copy) and keeps it."""
    config = _mmp.Config(**opts)
    try:
        if isinstance(source, str):
            shard = _mmp.Shard.read(source, start, end, first, config)
        else:
            shard = _mmp.Shard.of(source, start, end, first, config)
    except (OSError, ValueError) as e:
        raise type(e)(f"{_describe(index, noun, start, end, source)}: {e}") from None
    _SHARDS[(run, index)] = shard


def _held(run: str, index: int) -> Any:
    shard = _SHARDS.get((run, index))
    if shard is None:
        raise ShardMissing(f"shard {index} of run {run} is not held by this worker")
    return shard


def _constants_task(run: str, index: int) -> Any:
    return _held(run, index).constants()


def _plan_task(run: str, index: int, w: np.ndarray) -> Any:
    return _held(run, index).plan(w)


def _gaps_task(run: str, index: int, model: Any) -> Any:
    return _held(run, index).policy_gaps(model)


def _evict(run: str, indices: Optional[Sequence[int]] = None) -> int:
    """Drops `run`'s shards (those in `indices`, or all) from this worker; returns how many."""
    keys = [k for k in _SHARDS if k[0] == run and (indices is None or k[1] in indices)]
    for k in keys:
        del _SHARDS[k]
    return len(keys)


# ---- on the driver ----------------------------------------------------------------------


def _placement(home: Sequence[Optional[str]], live: Sequence[str], rebalance: bool) -> List[str]:
    """Each shard's worker: its holder `home[i]` when that is a live worker, else the least
    loaded live worker (ties: the first in `live`), so a lost worker's shards spread over as
    many survivors as there are shards to place; with `rebalance`, shards then move from the
    busiest to the idlest worker (the highest-numbered shard first) while their counts differ
    by 2 or more, which is how a worker that joined takes shards."""
    if not live:
        raise ValueError("placement: no live worker")
    order = {w: k for k, w in enumerate(live)}
    target = [w if w in order else None for w in home]
    load = {w: 0 for w in live}
    for w in target:
        if w is not None:
            load[w] += 1
    placed: List[str] = []
    for w in target:
        if w is None:
            w = min(live, key=lambda v: (load[v], order[v]))
            load[w] += 1
        placed.append(w)
    while rebalance:
        busiest = max(live, key=lambda v: (load[v], -order[v]))
        idlest = min(live, key=lambda v: (load[v], order[v]))
        if load[busiest] - load[idlest] < 2:
            break
        i = max(j for j, w in enumerate(placed) if w == busiest)
        placed[i] = idlest
        load[busiest] -= 1
        load[idlest] += 1
    return placed


@dataclass(frozen=True)
class _Spec:
    """Shard `index`: parts `start..end` (maps, examples or routes: `noun`), its first
    example `first` in the whole dataset, `source` the dataset file or the driver's copy of
    the parts (in memory)."""

    index: int
    noun: str
    start: int
    end: int
    first: int
    source: Any

    def describe(self) -> str:
        return _describe(self.index, self.noun, self.start, self.end, self.source)


@dataclass
class _Event:
    """What ``on_event`` (tests, benchmarks) sees: ``kind`` is ``"build"`` once a repair's
    builds are submitted, ``"round"`` once a round's (or a retry's) tasks are;
    ``futures`` maps shard → future, ``placement`` is each shard's worker for this try."""

    kind: str
    round: int
    attempt: int
    client: Any
    futures: Dict[int, Any]
    placement: List[str]


@dataclass
class _Tries:
    """What went wrong with one shard in the current round."""

    losses: int = 0  # its worker died or left under it
    errors: int = 0  # its task raised
    cause: Any = None  # the last exception, or a sentence
    unreadable_on: set = field(default_factory=set)  # workers its build raised OSError on
    failed_on: set = field(default_factory=set)  # workers its task raised on


@dataclass
class _Outcome:
    """One shard's task: its value, or that its worker was lost, or the exception it raised."""

    value: Any = None
    lost: Optional[str] = None
    error: Optional[BaseException] = None


class _Rounds:
    """One run's shards on a cluster: where each is held and the rounds of tasks that plan
    them, repaired as workers come and go (see the module documentation)."""

    def __init__(
        self,
        client: Any,
        run: str,
        specs: List[_Spec],
        opts: dict,
        worker_timeout: float = WORKER_TIMEOUT_S,
        retries: int = RETRIES,
        max_losses: int = MAX_LOSSES,
        checkpoint: Optional[str] = None,
        on_event: Optional[Callable[[_Event], None]] = None,
    ) -> None:
        self.client = client
        self.run = run
        self.specs = specs
        self.opts = opts
        self.worker_timeout = worker_timeout
        self.retries = retries
        self.max_losses = max_losses
        self.checkpoint = checkpoint
        self.on_event = on_event
        self.round = 0
        # the live worker that holds a built copy of each shard
        self.home: List[Optional[str]] = [None] * len(specs)

    # -- the cluster as it is now

    def _live(self) -> List[str]:
        return sorted(self.client.scheduler_info()["workers"])

    def _live_workers(self, waiting: Sequence[int]) -> List[str]:
        """The live workers, waiting up to `worker_timeout` seconds for one."""
        since = time.monotonic()
        while True:
            live = self._live()
            if live:
                return live
            if time.monotonic() - since > self.worker_timeout:
                names = ", ".join(self.specs[i].describe() for i in waiting)
                raise self._error(
                    f"the cluster has had no worker for {self.worker_timeout:g} s "
                    f"(worker_timeout); waiting: {names}",
                    None,
                    "no live worker",
                )
            time.sleep(_POLL_S)

    def _place(self, live: List[str], rebalance: bool) -> List[str]:
        """Each shard's worker for this try (see :func:`_placement`); forgets the holders
        that are gone."""
        alive = set(live)
        self.home = [w if w in alive else None for w in self.home]
        return _placement(self.home, live, rebalance)

    # -- tasks

    def _submit(self, fn: Callable, i: int, worker: str, attempt: int, *args: Any) -> Any:
        return self.client.submit(
            fn,
            *args,
            key=f"mmp-{fn.__name__.strip('_')}-{self.run}-{self.round}-{i}-{attempt}",
            workers=[worker],
            allow_other_workers=False,
            retries=0,
            pure=False,
        )

    def _collect(self, futures: Dict[int, Any], target: List[str]) -> Dict[int, _Outcome]:
        """Waits for `futures`, looking at the cluster every `_POLL_S` seconds: a task whose
        worker is gone is cancelled and reported lost."""
        from distributed import wait

        out: Dict[int, _Outcome] = {}
        pending = dict(futures)
        while pending:
            try:
                wait(list(pending.values()), timeout=_POLL_S)
                alive = None
            except Exception:  # a timeout, or one was cancelled: sorted out below
                alive = set(self._live())
            for i, f in list(pending.items()):
                status = f.status
                if status == "finished":
                    try:
                        out[i] = _Outcome(value=f.result(timeout=_RESULT_TIMEOUT_S))
                    except Exception as e:  # its worker died before the result came back
                        out[i] = _Outcome(lost=f"its result was lost ({type(e).__name__})")
                elif status == "error":
                    e = f.exception()
                    if isinstance(e, ShardMissing):
                        out[i] = _Outcome(lost=f"{target[i]} no longer held it")
                    else:
                        out[i] = _Outcome(error=e)
                elif status == "cancelled":
                    out[i] = _Outcome(lost="its task was cancelled")
                elif alive is not None and target[i] not in alive:
                    f.cancel()
                    out[i] = _Outcome(lost=f"worker {target[i]} is gone")
                else:
                    continue
                del pending[i]
        return out

    def _error(self, message: str, shard: Optional[str], cause: Any) -> RoundError:
        if self.checkpoint is not None:
            resume = (
                f"; resume=\"{self.checkpoint}\" continues from its last checkpoint once "
                "the cluster is healthy"
            )
        else:
            resume = "; pass checkpoint= to be able to resume such a run"
        return RoundError(
            f"round {self.round}: {message}{resume}", shard, cause, self.checkpoint
        )

    def _build(self, todo: List[int], target: List[str], attempt: int,
               tries: List[_Tries]) -> None:
        """Builds shards `todo` on their `target` workers; a shard whose build succeeded is
        held there (`home`), the others are counted lost or failed."""
        futures: Dict[int, Any] = {}
        sent: List[Any] = []
        for i in todo:
            s = self.specs[i]
            source = s.source
            try:
                if not isinstance(source, str):  # the driver's copy, sent to that worker only
                    source = self.client.scatter(source, workers=[target[i]], hash=False)
                    sent.append(source)
                futures[i] = self._submit(
                    _build_task, i, target[i], attempt, self.run, s.index, s.noun, s.start,
                    s.end, s.first, source, self.opts,
                )
            except Exception as e:  # the worker went away while the copy was sent
                tries[i].losses += 1
                tries[i].cause = f"sending it to {target[i]} failed: {type(e).__name__}: {e}"
        if self.on_event is not None:
            self.on_event(_Event("build", self.round, attempt, self.client, futures, target))
        for i, o in self._collect(futures, target).items():
            t = tries[i]
            if o.lost is not None:
                t.losses += 1
                t.cause = f"while it was being built on {target[i]}, {o.lost}"
            elif o.error is not None:
                e = o.error
                if isinstance(e, ValueError):
                    raise e  # invalid data: the library's message, naming the file and map
                if isinstance(e, OSError):  # unreadable there: another worker may read it
                    t.unreadable_on.add(target[i])
                else:
                    t.errors += 1
                    t.failed_on.add(target[i])
                t.cause = e
            else:
                old = self.home[i]
                self.home[i] = target[i]
                if old is not None and old != target[i]:  # moved: drop the stale copy
                    self.client.run(_evict, self.run, [i], workers=[old], on_error="ignore")
        for f in sent:
            f.release()

    def _map(self, fn: Callable, *extra: Any) -> list:
        """One round: `fn(run, shard, *extra)` on every shard, results in shard order."""
        n = len(self.specs)
        results: List[Any] = [None] * n
        todo = list(range(n))
        tries = [_Tries() for _ in range(n)]
        attempt = 0
        while todo:
            live = self._live_workers(todo)
            target = self._place(live, rebalance=attempt == 0)
            for i in todo:  # what failed on one worker is tried on another, if any
                t = tries[i]
                if target[i] in t.failed_on:
                    others = [w for w in live if w not in t.failed_on | t.unreadable_on]
                    if others:
                        target[i] = others[0]
                if target[i] in t.unreadable_on:
                    others = [w for w in live if w not in t.unreadable_on]
                    if not others:
                        raise self._error(
                            f"{self.specs[i].describe()} could not be built on any of the "
                            f"{len(t.unreadable_on)} workers that tried: {t.cause}",
                            self.specs[i].describe(),
                            t.cause,
                        ) from t.cause
                    target[i] = others[0]
            rebuild = [i for i in todo if self.home[i] != target[i]]
            if rebuild:
                self._build(rebuild, target, attempt, tries)
            ready = [i for i in todo if self.home[i] == target[i]]
            futures = {i: self._submit(fn, i, target[i], attempt, self.run, i, *extra)
                       for i in ready}
            if self.on_event is not None:
                self.on_event(_Event("round", self.round, attempt, self.client, futures, target))
            for i, o in self._collect(futures, target).items():
                t = tries[i]
                if o.lost is not None:
                    self.home[i] = None
                    t.losses += 1
                    t.cause = o.lost
                elif o.error is not None:
                    if isinstance(o.error, (OSError, ValueError)):
                        raise o.error  # the library's own message, naming the file, map or option
                    t.errors += 1
                    t.failed_on.add(target[i])
                    t.cause = o.error
                else:
                    results[i] = o.value
                    todo.remove(i)
            for i in todo:
                t, describe = tries[i], self.specs[i].describe()
                if t.losses >= self.max_losses:
                    raise self._error(
                        f"{describe}: its worker was lost {t.losses} times in this round "
                        f"(last: {t.cause}); it may be what kills them (memory?)",
                        describe,
                        t.cause,
                    )
                if t.errors > self.retries:
                    e = t.cause
                    raise self._error(
                        f"{describe} could not be planned on {t.errors} tries: "
                        f"{type(e).__name__}: {e}",
                        describe,
                        e,
                    ) from (e if isinstance(e, BaseException) else None)
            attempt += 1
        self.round += 1
        return results

    # -- what the learner asks

    def constants(self) -> Tuple[np.ndarray, np.ndarray]:
        parts = self._map(_constants_task)
        weights = np.concatenate([w for w, _ in parts])
        counts = np.concatenate([c for _, c in parts if c.size] or [np.zeros((0, 0))])
        return weights, counts

    def plan(self, w: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        parts = [p for p in self._map(_plan_task, w) if len(p[0])]
        return (
            np.concatenate([p[0] for p in parts]),
            np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]),
        )

    def gaps(self, model: Any) -> list:
        return [g for part in self._map(_gaps_task, model) for g in part]

    def close(self) -> None:
        """Drops this run's shards from every worker (one that is gone holds nothing)."""
        try:
            self.client.run(_evict, self.run, on_error="ignore")
        except Exception:
            pass


def _train(
    client: Any,
    dataset: Any,
    opts: dict,
    shards: Optional[int],
    callback: Optional[Callable[[dict], Any]],
    checkpoint: Optional[str],
    checkpoint_every: int,
    resume: Optional[str],
    worker_timeout: Optional[float] = None,
    on_event: Optional[Callable[[_Event], None]] = None,
) -> Any:
    """`mmp.train(..., client=client)`: see the module documentation. `opts` are the
    configuration's keyword arguments, from which the driver and every worker build it."""
    config = _mmp.Config(**opts)
    if isinstance(dataset, (str, os.PathLike)):
        path: Optional[str] = os.path.abspath(os.fspath(dataset))
        header = _mmp.Header.read(path)
        label = path
    else:
        inner = getattr(dataset, "_inner", None)
        if inner is None:
            raise ValueError(
                "dataset: expected an mmp.GridDataset, mmp.TabularDataset, mmp.GraphDataset or a file"
            )
        path = None
        header = _mmp.Header.of(inner)
        label = "<distributed>"
    header.check(config)  # before any work
    if shards is not None and int(shards) < 1:
        raise ValueError(f"shards: {shards}: give at least 1")
    timeout = WORKER_TIMEOUT_S if worker_timeout is None else float(worker_timeout)
    if not timeout >= 0 or timeout == float("inf"):
        raise ValueError(f"worker_timeout: {worker_timeout!r}: give a finite number of seconds ≥ 0")
    workers = list(client.scheduler_info()["workers"])
    if not workers:
        raise RoundError("the Dask cluster has no workers", None, "no live worker", checkpoint)
    ranges = header.split(int(shards) if shards is not None else len(workers))
    per_part = header.examples_per_part
    run = uuid.uuid4().hex[:12]
    specs, first = [], 0
    for i, (start, end) in enumerate(ranges):
        # in memory: the driver keeps each shard's parts to send them again after a loss
        source: Any = path if path is not None else _mmp.dataset_part(inner, start, end)
        specs.append(_Spec(i, header.part_noun, start, end, first, source))
        first += sum(per_part[start:end])
    rounds = _Rounds(client, run, specs, opts, worker_timeout=timeout, checkpoint=checkpoint,
                     on_event=on_event)
    try:
        weights, counts = rounds.constants()
        return _mmp.train_remote_py(
            header,
            weights,
            counts,
            config,
            rounds.plan,
            rounds.gaps,
            callback,
            checkpoint,
            checkpoint_every,
            resume,
            label,
        )
    finally:
        rounds.close()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m mmp.distributed",
        description="Train an MMP model with the planning spread over a Dask cluster.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser(
        "train",
        help="train on a dataset file that every worker can read",
        description="Train on DATASET (a grid manifest or tabular file on storage every worker "
        "can read); the model equals `mmp train`'s with the same options, bit for bit.",
    )
    t.add_argument("dataset", help="mmp-grid/1 manifest or mmp-tabular/1 file")
    t.add_argument("-o", "--output", required=True, help="model file to write (atomically)")
    where = t.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler", help="address of the Dask scheduler, tcp://HOST:PORT")
    where.add_argument(
        "--local", type=int, metavar="N", help="start a local cluster of N worker processes"
    )
    t.add_argument("--algo", default="bundle", choices=["bundle", "subgradient"])
    t.add_argument("--lambda", dest="lam", type=float, help="regularisation λ (default 0.01)")
    t.add_argument("--loss", help="state | smoothed (grid) | action (tabular)")
    t.add_argument("--loss-scale", type=float)
    t.add_argument("--iterations", type=int, help="rounds (default 500)")
    t.add_argument("--tolerance", type=float, help="relative certified gap (default 1e-6)")
    t.add_argument("--horizon", type=int, help="tabular: train on the T-step unrolled MDP")
    t.add_argument("--step", help="subgradient step rule: 1/t, const:A, sqrt:C")
    t.add_argument("--shards", type=int, help="number of shards (default: one per worker)")
    t.add_argument(
        "--worker-timeout", type=float, metavar="S",
        help=f"seconds a round waits for a live worker before it fails (default {WORKER_TIMEOUT_S:g})",
    )
    t.add_argument("--checkpoint", help="save the learner's state here")
    t.add_argument("--checkpoint-every", type=int, default=10)
    t.add_argument("--resume", help="continue from a checkpoint")
    t.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The command line; returns the exit status."""
    args = _parser().parse_args(argv)
    from distributed import Client, LocalCluster

    from . import train

    cluster = None
    try:
        if args.local is not None:
            if args.local < 1:
                print(f"error: --local {args.local}: give at least 1 worker", file=sys.stderr)
                return 2
            cluster = LocalCluster(n_workers=args.local, threads_per_worker=1, processes=True)
            client = Client(cluster)
        else:
            client = Client(args.scheduler, timeout="30s")
        with client:
            log = None
            if not args.quiet:
                def log(r: dict) -> None:
                    print(
                        f"\rround {r['iteration']}: objective {r['best_objective']:.6f} "
                        "gap " + ("-" if r["gap"] is None else f"{r['gap']:.2e}"),
                        end="",
                        file=sys.stderr,
                        flush=True,
                    )
            model = train(
                args.dataset,
                algo=args.algo,
                lam=args.lam,
                loss=args.loss,
                loss_scale=args.loss_scale,
                iterations=args.iterations,
                tolerance=args.tolerance,
                horizon=args.horizon,
                step=args.step,
                callback=log,
                checkpoint=args.checkpoint,
                checkpoint_every=args.checkpoint_every,
                resume=args.resume,
                client=client,
                shards=args.shards,
                worker_timeout=args.worker_timeout,
            )
            model.save(args.output)
            if not args.quiet:
                print(
                    f"\ntrained {model.algorithm} on {args.dataset} with "
                    f"{len(client.scheduler_info()['workers'])} workers: objective "
                    f"{model.objective:.6f} after {model.iterations} rounds; model written "
                    f"to {args.output}"
                )
        return 0
    except (OSError, ValueError, RoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return 130
    finally:
        if cluster is not None:
            cluster.close()


if __name__ == "__main__":
    sys.exit(main())
