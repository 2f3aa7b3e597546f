#!/usr/bin/env bash
# DAgger's queries — half random, half the most doubted of 16 candidates each (the default)
# against random queries as they come (--candidates 1) — beside the batch baseline, over
# seeds of our own terrain (mmp gen nav, roads expert, 128², 2 maps × 4 paths, 4 held-out
# maps; 4 rounds, every 8 cells) and of road networks (mmp gen graph, 2 500 nodes, 30 trips;
# 4 rounds). For bench/terrain_b.py use bench/dagger_terrain_b.sh (FLAGS="--candidates 1").
# Usage: bash bench/dagger_queries.sh [OUT] [NAV_SEEDS] [GRAPH_SEEDS]
#   (default target/dagger-queries, 12 and 10 seeds; about 8 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-target/dagger-queries}"
NAV="${2:-12}"
GRAPH="${3:-10}"
cargo build --release -q
MMP=target/release/mmp
for s in $(seq 1 "$NAV"); do
  d="$OUT/nav/seed$s"
  [ -f "$d/test/manifest.json" ] || $MMP gen nav --out "$d" --size 128 --maps 2 --paths 4 --test-maps 4 --seed "$s" >/dev/null
  for c in 16 1; do
    $MMP interactive "$d/train/manifest.json" --mode dagger --rounds 4 --every 8 --candidates $c \
      --test "$d/test/manifest.json" -o "$d/dagger.c$c.json" --plot "$d/dagger.c$c.png" -q
  done
done
for s in $(seq 1 "$GRAPH"); do
  d="$OUT/graph/seed$s"
  [ -f "$d/test/manifest.json" ] || $MMP gen graph --out "$d" --nodes 2500 --routes 30 --seed "$s" >/dev/null
  for c in 16 1; do
    $MMP interactive "$d/train/manifest.json" --mode dagger --rounds 4 --candidates $c \
      --test "$d/test/manifest.json" -o "$d/dagger.c$c.json" --plot "$d/dagger.c$c.png" -q
  done
done
python3 - "$OUT" "$NAV" "$GRAPH" <<'PY'
import json, statistics as st, sys
out, counts = sys.argv[1], {"nav": int(sys.argv[2]), "graph": int(sys.argv[3])}
for kind, n in counts.items():
    for c in (16, 1):
        runs = [json.load(open(f"{out}/{kind}/seed{s}/dagger.c{c}.json"))["training"]["dagger"]["rounds"]
                for s in range(1, n + 1)]
        if not runs:
            continue
        curve = " ".join(f"{st.mean(r[i]['held_out'] for r in runs):.5f}" for i in range(len(runs[0])))
        d = [r[-1]["held_out"] - r[-1]["batch_held_out"] for r in runs]
        se = st.stdev(d) / len(d) ** 0.5 if len(d) > 1 else float("nan")
        print(f"{kind} --candidates {c}: DAgger {curve} | batch {st.mean(r[-1]['batch_held_out'] for r in runs):.5f}"
              f" | DAgger - batch {st.mean(d):+.5f} (SE {se:.5f}; worse {sum(x > 1e-9 for x in d)},"
              f" better {sum(x < -1e-9 for x in d)} of {n})")
PY
