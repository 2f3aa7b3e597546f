#!/usr/bin/env python3
"""A second terrain generator, written apart from mmp's own (``mmp gen nav``) so that
benchmarks can judge defaults on terrain they were not tuned on.

Nothing here imports mmp: the features, their semantics, the obstacles, the hidden driver
cost and the expert's planner are this file's own. What it shares with mmp is only the
published contract (DESIGN.md): an ``mmp-grid/1`` manifest, 8-connected moves without
corner cutting, a move costing len·(c(x) + c(x'))/2.

Features (every layer in [0, 1]): ``elevation`` (ridged fractal noise), ``gradient`` (its
slope, normalised), ``scrub`` (vegetation density), ``boulders`` (sparse blobs), ``stream``
(meandering random-walk channels, 1 on the channel), ``stream_bank`` (a blurred copy of the
channels), ``track`` (straight tracks between random points, 1 on the track), ``sand``
(dune-like stripes). Blocked: ponds where the elevation is lowest, and a few rectangular
enclosures.

Hidden cost (linear, bias 2): 30·boulders + 12·stream + 6·scrub + 5·gradient + 3·sand
+ 1.5·stream_bank − 1.6·track + 0.5·elevation (> 0 on every free cell).

Usage: python3 bench/terrain_b.py --out DIR [--size 96] [--maps 4] [--paths 3]
       [--test-maps 4] [--seed 7]
writes DIR/train/manifest.json and DIR/test/manifest.json (with ``true_cost``) and
DIR/truth.json (the hidden weights, for reference only).
"""

import argparse
import heapq
import json
import math
import os

import numpy as np

NAMES = ["elevation", "gradient", "scrub", "boulders", "stream", "stream_bank", "track", "sand"]
TRUE = {"elevation": 0.5, "gradient": 5.0, "scrub": 6.0, "boulders": 30.0, "stream": 12.0,
        "stream_bank": 1.5, "track": -1.6, "sand": 3.0}
BIAS = 2.0


def fractal(rng, n, octaves=5, base=4):
    """Sum of bilinearly upsampled random lattices, normalised to [0, 1]."""
    out = np.zeros((n, n))
    amp = 1.0
    for o in range(octaves):
        k = base * 2 ** o + 1
        lat = rng.random((k, k))
        xs = np.linspace(0, k - 1, n)
        i0 = np.floor(xs).astype(int).clip(0, k - 2)
        t = xs - i0
        rows = lat[i0] * (1 - t)[:, None] + lat[i0 + 1] * t[:, None]
        up = rows[:, i0] * (1 - t)[None, :] + rows[:, i0 + 1] * t[None, :]
        out += amp * up
        amp *= 0.55
    out -= out.min()
    return out / max(out.max(), 1e-12)


def blur(a, r):
    """Box blur of radius r by cumulative sums (edges clamped)."""
    p = np.pad(a, r, mode="edge")
    c = p.cumsum(0).cumsum(1)
    c = np.pad(c, ((1, 0), (1, 0)))
    k = 2 * r + 1
    s = c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]
    return s / (k * k)


def terrain(rng, n):
    ridged = 1.0 - np.abs(2.0 * fractal(rng, n) - 1.0)
    elevation = ridged ** 1.5
    gy, gx = np.gradient(elevation * n / 8.0)
    gradient = np.clip(np.hypot(gx, gy), 0, None)
    gradient /= max(gradient.max(), 1e-12)
    scrub = np.clip((fractal(rng, n, 4, 3) - 0.45) * 2.5, 0, 1)
    boulders = np.zeros((n, n))
    for _ in range(n // 6):
        r, c = rng.integers(0, n, 2)
        rad = rng.uniform(1.0, n / 24)
        yy, xx = np.ogrid[:n, :n]
        boulders = np.maximum(boulders, np.clip(1.2 - np.hypot(yy - r, xx - c) / rad, 0, 1))
    stream = np.zeros((n, n))
    for _ in range(2):
        r, c = rng.integers(0, n), 0
        heading = rng.uniform(-0.4, 0.4)
        while 0 <= r < n and 0 <= c < n:
            stream[int(r), int(c)] = 1
            if int(r) + 1 < n:
                stream[int(r) + 1, int(c)] = 1
            heading += rng.normal(0, 0.25)
            heading = float(np.clip(heading, -1.2, 1.2))
            r += math.sin(heading)
            c += math.cos(heading)
    stream = stream.T if rng.random() < 0.5 else stream
    stream_bank = np.clip(blur(stream, 4) * 4, 0, 1)
    track = np.zeros((n, n))
    for _ in range(3):
        (r0, c0), (r1, c1) = rng.integers(0, n, (2, 2))
        steps = 2 * max(abs(r1 - r0), abs(c1 - c0)) + 1
        for t in np.linspace(0, 1, steps):
            track[int(round(r0 + t * (r1 - r0))), int(round(c0 + t * (c1 - c0)))] = 1
    phase = rng.uniform(0, 2 * math.pi)
    yy, xx = np.mgrid[:n, :n]
    sand = np.clip(np.sin((xx * 0.9 + yy * 0.4) / n * 9 * math.pi + phase) * fractal(rng, n, 3, 2) * 1.6, 0, 1)
    feats = np.stack([elevation, gradient, scrub, boulders, stream, stream_bank, track, sand], -1)
    blocked = elevation < np.quantile(elevation, 0.04)
    for _ in range(2):
        r, c = rng.integers(n // 8, n - n // 4, 2)
        h, w = rng.integers(n // 16, n // 6, 2)
        blocked[r:r + h, c:c + w] = True
        # a gate on one side
        blocked[r + h // 2, c] = False
    return feats.astype(np.float32), blocked


def true_cost(feats, blocked):
    w = np.array([TRUE[k] for k in NAMES])
    cost = BIAS + feats.astype(np.float64) @ w
    assert (cost[~blocked] > 0).all()
    return np.where(blocked, np.inf, cost)


def dijkstra(cost, start, goal):
    """The expert: an optimal 8-connected path without corner cutting under `cost`."""
    n = cost.shape[0]
    dist = {start: 0.0}
    parent = {}
    heap = [(0.0, start)]
    done = set()
    while heap:
        d, x = heapq.heappop(heap)
        if x in done:
            continue
        done.add(x)
        if x == goal:
            break
        r, c = x
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr == dc == 0:
                    continue
                y = (r + dr, c + dc)
                if not (0 <= y[0] < n and 0 <= y[1] < n) or math.isinf(cost[y]):
                    continue
                if dr and dc and (math.isinf(cost[r + dr, c]) or math.isinf(cost[r, c + dc])):
                    continue
                length = math.sqrt(2.0) if dr and dc else 1.0
                nd = d + length * 0.5 * (cost[x] + cost[y])
                if nd < dist.get(y, math.inf):
                    dist[y] = nd
                    parent[y] = x
                    heapq.heappush(heap, (nd, y))
    if goal not in done:
        return None
    path = [goal]
    while path[-1] != start:
        path.append(parent[path[-1]])
    return [list(map(int, p)) for p in reversed(path)]


def split(rng, out, n, maps, paths):
    os.makedirs(out, exist_ok=True)
    records = []
    for k in range(maps):
        feats, blocked = terrain(rng, n)
        cost = true_cost(feats, blocked)
        free = np.argwhere(~blocked)
        demos = []
        while len(demos) < paths:
            a, b = free[rng.integers(len(free), size=2)]
            if np.abs(a - b).max() < n // 2:
                continue
            p = dijkstra(cost, tuple(a), tuple(b))
            if p is not None:
                demos.append(p)
        np.save(os.path.join(out, f"map{k}.npy"), feats)
        np.save(os.path.join(out, f"map{k}_blocked.npy"), blocked)
        np.save(os.path.join(out, f"map{k}_cost.npy"), cost)
        records.append({"features": f"map{k}.npy", "blocked": f"map{k}_blocked.npy",
                        "true_cost": f"map{k}_cost.npy", "paths": demos})
    manifest = {"format": "mmp-grid/1", "connectivity": 8, "feature_names": NAMES, "maps": records}
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump(manifest, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--maps", type=int, default=4)
    ap.add_argument("--paths", type=int, default=3)
    ap.add_argument("--test-maps", type=int, default=4)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    split(rng, os.path.join(a.out, "train"), a.size, a.maps, a.paths)
    split(np.random.default_rng(a.seed + 1000), os.path.join(a.out, "test"), a.size, a.test_maps, a.paths)
    with open(os.path.join(a.out, "truth.json"), "w") as f:
        json.dump({"bias": BIAS, "weights": TRUE}, f, indent=1)


if __name__ == "__main__":
    main()
