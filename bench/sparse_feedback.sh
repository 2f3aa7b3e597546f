#!/usr/bin/env bash
# Learning from less than a perfect demonstration, on generated terrain (roads expert, 128²,
# 2 training maps × 4 paths, 4 held-out maps): held-out cost ratio against waypoint spacing,
# DAgger against batch MMP by expert-labelled paths, and coactive learning's average regret.
# Usage: bash bench/sparse_feedback.sh [OUT]   (default target/sparse-feedback; ~10 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-target/sparse-feedback}"
cargo build --release -q
MMP=target/release/mmp
rm -rf "$OUT" && mkdir -p "$OUT"
$MMP gen nav --out "$OUT/full" --size 128 --maps 2 --paths 4 --test-maps 4 --seed 1 >/dev/null
echo "== waypoint spacing: held-out mean cost ratio (the default, latent MaxEnt; bundle by CCCP)"
for k in 1 4 16 64; do
  $MMP gen nav --out "$OUT/w$k" --size 128 --maps 2 --paths 4 --test-maps 4 --seed 1 --waypoints "$k" >/dev/null
  $MMP train "$OUT/w$k/train/manifest.json" -o "$OUT/w$k/model.json" -q
  $MMP train "$OUT/w$k/train/manifest.json" --algo bundle -o "$OUT/w$k/cccp.json" -q
  ratio=$($MMP eval "$OUT/full/test/manifest.json" --model "$OUT/w$k/model.json" | sed -n 's/.*cost ratio \([0-9.]*\).*/\1/p')
  cccp=$($MMP eval "$OUT/full/test/manifest.json" --model "$OUT/w$k/cccp.json" | sed -n 's/.*cost ratio \([0-9.]*\).*/\1/p')
  rounds=$(python3 -c "import json,sys; l=json.load(open(sys.argv[1]))['training']['latent']; print(len(l['rounds']), l['converged'])" "$OUT/w$k/cccp.json")
  echo "spacing $k: held-out ratio $ratio, CCCP $cccp (CCCP rounds, converged: $rounds)"
done
echo "== DAgger vs batch (every 8 cells, 4 rounds)"
$MMP interactive "$OUT/full/train/manifest.json" --mode dagger --rounds 4 --every 8 \
  --test "$OUT/full/test/manifest.json" -o "$OUT/dagger.json" --plot "$OUT/dagger.png" -q
python3 - "$OUT/dagger.json" <<'PY'
import json, sys
for r in json.load(open(sys.argv[1]))["training"]["dagger"]["rounds"]:
    print(f"round {r['round']}: {r['expert_paths']:4d} expert paths  DAgger {r['held_out']:.4f}  batch {r['batch_held_out']:.4f}")
PY
echo "== coactive (window 16 moves, step 0.1, 400 rounds)"
$MMP interactive "$OUT/full/train/manifest.json" --mode coactive --rounds 400 --window 16 --step 0.1 \
  -o "$OUT/coactive.json" --plot "$OUT/coactive.png"
ratio=$($MMP eval "$OUT/full/test/manifest.json" --model "$OUT/coactive.json" | sed -n 's/.*cost ratio \([0-9.]*\).*/\1/p')
echo "coactive model: held-out ratio $ratio"
python3 - "$OUT/coactive.json" <<'PY'
import json, sys
reg = json.load(open(sys.argv[1]))["training"]["regret"]
for t in (1, 10, 50, 100, 200, 400):
    if t <= len(reg):
        print(f"T = {t:3d}: average regret {sum(reg[:t]) / t:.4f}")
PY
echo "pictures: $OUT/dagger.png $OUT/coactive.png"
