#!/usr/bin/env bash
# DAgger against batch MMP on terrain mmp's defaults were not tuned on (bench/terrain_b.py:
# its own features, obstacles, hidden cost and expert), averaged over seeds: 4 training maps
# of 96² with PATHS expert paths each, 4 held-out maps, 4 rounds, the expert asked every 8
# cells. Prints each seed's curve and the mean held-out cost ratio per round.
# Usage: bash bench/dagger_terrain_b.sh [OUT] [SEEDS] [PATHS]   (needs python3 with numpy;
# default target/dagger-terrain-b, seeds 1..6, 3 paths; about 1 min per seed on 2 cores).
# FLAGS="--signed-weights" passes options to `mmp interactive` (DAgger and its baseline).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-target/dagger-terrain-b}"
SEEDS="${2:-6}"
PATHS="${3:-3}"
PY="${PYTHON:-python3}"
cargo build --release -q
MMP=target/release/mmp
mkdir -p "$OUT"
for s in $(seq 1 "$SEEDS"); do
  d="$OUT/seed$s"
  [ -f "$d/test/manifest.json" ] || "$PY" bench/terrain_b.py --out "$d" --paths "$PATHS" --seed "$s"
  # shellcheck disable=SC2086
  $MMP interactive "$d/train/manifest.json" --mode dagger --rounds 4 --every 8 ${FLAGS:-} \
    --test "$d/test/manifest.json" -o "$d/dagger.json" --plot "$d/dagger.png" -q
done
"$PY" - "$OUT" "$SEEDS" <<'PY'
import json, sys
out, seeds = sys.argv[1], int(sys.argv[2])
runs = [json.load(open(f"{out}/seed{s}/dagger.json"))["training"]["dagger"]["rounds"] for s in range(1, seeds + 1)]
for s, rounds in enumerate(runs, 1):
    print(f"seed {s}: DAgger " + " ".join(f"{r['held_out']:.4f}" for r in rounds)
          + " | batch " + " ".join(f"{r['batch_held_out']:.4f}" for r in rounds))
print("round  expert paths (mean)  DAgger mean  batch mean")
for i in range(len(runs[0])):
    paths = sum(r[i]["expert_paths"] for r in runs) / len(runs)
    d = sum(r[i]["held_out"] for r in runs) / len(runs)
    b = sum(r[i]["batch_held_out"] for r in runs) / len(runs)
    print(f"{i:>5}  {paths:>19.1f}  {d:>11.4f}  {b:>10.4f}")
PY
