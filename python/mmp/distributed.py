"""Training past one machine, on Dask's distributed scheduler.

Every MMP round needs of the data only the loss-augmented plan of each example at the
current weights. Here the examples are split into *shards* (contiguous maps of a grid
dataset, or examples of a tabular one) that live on the workers: each worker builds its
shards once (reading only their maps from shared storage when the dataset is a file, or
from data scattered once when it is in memory) and keeps them across rounds. Each round the
driver sends the weights (a few floats), every shard plans its examples in Rust (GIL
released) and returns per-example values, losses and feature counts; the driver runs the
bundle QP or the subgradient step in the library (``train_remote``), reducing in example
order. The model is therefore the one :func:`mmp.train` computes on one machine with the
same parameters, bit for bit.

Faults: a round's tasks are retried and, when a worker dies, recomputed elsewhere (a shard
missing on its new worker is rebuilt from the file, or from the scattered data, which is
replicated on two workers); the model is unchanged. A round that cannot complete raises
:class:`RoundError` naming the shard; with ``checkpoint=`` the run can then be resumed with
``resume=`` (a running scheduler is needed, so this is not a doctest)::

    from distributed import Client
    client = Client("tcp://scheduler:8786")
    model = mmp.train("tiles/manifest.json", client=client, checkpoint="run.ckpt")

From a shell: ``python -m mmp.distributed train MANIFEST -o MODEL.json --scheduler tcp://…``.
"""

from __future__ import annotations

import argparse
import os
import sys
import uuid
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _mmp

__all__ = ["RoundError", "main"]

# on each worker process: the shards of the runs it takes part in, by (run, shard index)
_SHARDS: Dict[Tuple[str, int], Any] = {}


class RoundError(RuntimeError):
    """A round that could not complete (a shard failed on every try or lost every worker)."""


def _describe(index: int, start: int, end: int, source: Any) -> str:
    where = f" of {source}" if isinstance(source, str) else ""
    return f"shard {index} (parts {start}..{end}{where})"


def _shard(run: str, index: int, start: int, end: int, first: int, source: Any, opts: dict) -> Any:
    """This worker's shard `index` of `run`, built on first use and kept."""
    key = (run, index)
    shard = _SHARDS.get(key)
    if shard is None:
        config = _mmp.Config(**opts)
        try:
            if isinstance(source, str):
                shard = _mmp.Shard.read(source, start, end, first, config)
            else:
                shard = _mmp.Shard.of(source, start, end, first, config)
        except (OSError, ValueError) as e:
            raise type(e)(f"{_describe(index, start, end, source)}: {e}") from None
        _SHARDS[key] = shard
    return shard


def _constants_task(run, index, start, end, first, source, opts):
    return _shard(run, index, start, end, first, source, opts).constants()


def _plan_task(run, index, start, end, first, source, opts, w):
    return _shard(run, index, start, end, first, source, opts).plan(w)


def _gaps_task(run, index, start, end, first, source, opts, model):
    return _shard(run, index, start, end, first, source, opts).policy_gaps(model)


def _evict(run: str) -> int:
    """Drops `run`'s shards from this worker; returns how many."""
    keys = [k for k in _SHARDS if k[0] == run]
    for k in keys:
        del _SHARDS[k]
    return len(keys)


class _Rounds:
    """One run's shards on a cluster: where each is held, and one Dask task per shard per
    round, pinned to that worker (any other may take it when it is gone)."""

    def __init__(
        self,
        client: Any,
        specs: List[tuple],
        opts: dict,
        retries: int,
        on_round: Optional[Callable[[int, Any, list], None]],
    ) -> None:
        self.client = client
        self.run = specs[0][0]
        self.specs = specs
        self.opts = opts
        self.retries = retries
        self.on_round = on_round
        self.round = 0
        workers = list(client.scheduler_info()["workers"])
        self.assigned: List[Optional[str]] = [
            workers[i % len(workers)] for i in range(len(specs))
        ]

    def _map(self, fn: Callable, *extra: Any) -> list:
        from distributed import wait

        alive = set(self.client.scheduler_info()["workers"])
        futures = []
        for i, spec in enumerate(self.specs):
            where = self.assigned[i]
            futures.append(
                self.client.submit(
                    fn,
                    *spec,
                    self.opts,
                    *extra,
                    key=f"mmp-{fn.__name__}-{self.run}-{self.round}-{i}",
                    workers=[where] if where in alive else None,
                    allow_other_workers=True,
                    retries=self.retries,
                    pure=False,
                )
            )
        if self.on_round is not None:
            self.on_round(self.round, self.client, futures)
        self.round += 1
        wait(futures)
        results = []
        for i, f in enumerate(futures):
            if f.status == "error":
                e = f.exception()
                if isinstance(e, (OSError, ValueError)):
                    raise e  # the library's own message, naming the file, map or option
                _, start, end, _, source = self.specs[i][1:6]
                raise RoundError(
                    f"round {self.round - 1}: {_describe(i, start, end, source)} could not "
                    f"be planned: {type(e).__name__}: {e}; resume from the last checkpoint "
                    "(resume=...) once the cluster is healthy"
                ) from e
            results.append(f.result())
        # the shards now live where their tasks ran
        holders = self.client.who_has(futures)
        for i, f in enumerate(futures):
            h = holders.get(f.key)
            if h:
                self.assigned[i] = list(h)[0]
        return results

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


def _train(
    client: Any,
    dataset: Any,
    opts: dict,
    shards: Optional[int],
    callback: Optional[Callable[[dict], Any]],
    checkpoint: Optional[str],
    checkpoint_every: int,
    resume: Optional[str],
    retries: int = 2,
    on_round: Optional[Callable[[int, Any, list], None]] = None,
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
            raise ValueError("dataset: expected an mmp.GridDataset, mmp.TabularDataset or a file")
        path = None
        header = _mmp.Header.of(inner)
        label = "<distributed>"
    header.check(config)  # before any work
    if shards is not None and int(shards) < 1:
        raise ValueError(f"shards: {shards}: give at least 1")
    workers = list(client.scheduler_info()["workers"])
    if not workers:
        raise RoundError("the Dask cluster has no workers")
    ranges = header.split(int(shards) if shards is not None else len(workers))
    per_part = header.examples_per_part
    run = uuid.uuid4().hex[:12]
    specs, scattered, first = [], [], 0
    for i, (start, end) in enumerate(ranges):
        if path is not None:
            source: Any = path
        else:
            part = _mmp.dataset_part(inner, start, end)
            source = client.scatter(part, hash=False)
            scattered.append(source)
        specs.append((run, i, start, end, first, source))
        first += sum(per_part[start:end])
    if scattered and len(workers) > 1:
        client.replicate(scattered, n=2)  # survives the loss of one worker
    rounds = _Rounds(client, specs, opts, retries, on_round)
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
        try:
            client.run(_evict, run)
        except Exception:  # a worker that is gone holds nothing
            pass
        for s in scattered:
            s.release()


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
                        f"gap {r['gap']:.2e}",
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
