#!/usr/bin/env bash
# Coactive learning and waypoint spacing on terrain mmp's defaults were not tuned on
# (bench/terrain_b.py: its own features, obstacles, hidden linear cost and expert; #23's
# setting: 4 training maps of 96² with 3 expert paths each, 4 held-out maps), averaged over
# seeds. Coactive: library defaults (window 16, step 0.1, averaged iterate), the held-out
# ratio of the averaged model after 10, 50, 100, 200 and 400 rounds and the average regret.
# Waypoints: the same demonstrations given as waypoints every K cells (start and goal kept),
# trained with the defaults (latent MaxEnt) and with --algo bundle (CCCP), scored on the
# held-out maps' full paths.
# Usage: bash bench/sparse_feedback_terrain_b.sh [OUT] [SEEDS]   (needs python3 with numpy;
# default target/sparse-terrain-b, 3 seeds; about 3 min per seed on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-target/sparse-terrain-b}"
SEEDS="${2:-3}"
PY="${PYTHON:-python3}"
cargo build --release -q
MMP=target/release/mmp
mkdir -p "$OUT"
ratio() { $MMP eval "$1" --model "$2" | sed -n 's/.*cost ratio \([0-9.]*\).*/\1/p'; }
for s in $(seq 1 "$SEEDS"); do
  d="$OUT/seed$s"
  [ -f "$d/test/manifest.json" ] || "$PY" bench/terrain_b.py --out "$d" --seed "$s" >/dev/null
  $MMP interactive "$d/train/manifest.json" --mode coactive --rounds 400 \
    --test "$d/test/manifest.json" -o "$d/coactive.json" --plot "$d/coactive.png" \
    --log "$d/coactive.jsonl" -q
  rm -f "$d/waypoints.txt"
  for k in 1 4 16 64; do
    "$PY" - "$d/train/manifest.json" "$d/w$k.json" "$k" <<'PY'
import json, os, sys
src, dst, k = sys.argv[1], sys.argv[2], int(sys.argv[3])
m = json.load(open(src))
base = os.path.dirname(os.path.abspath(src))
for rec in m["maps"]:
    for key in ("features", "blocked", "true_cost"):
        if key in rec and isinstance(rec[key], str):
            rec[key] = os.path.join(base, rec[key])
    sparse = []
    for p in rec.pop("paths"):
        w = p[::k]
        if w[-1] != p[-1]:
            w.append(p[-1])
        sparse.append(w)
    rec["waypoints"] = sparse
json.dump(m, open(dst, "w"))
PY
    $MMP train "$d/w$k.json" -o "$d/w$k.model.json" -q
    $MMP train "$d/w$k.json" --algo bundle -o "$d/w$k.cccp.json" -q
    echo "seed $s spacing $k: $(ratio "$d/test/manifest.json" "$d/w$k.model.json") $(ratio "$d/test/manifest.json" "$d/w$k.cccp.json")" >> "$d/waypoints.txt"
  done
done
"$PY" - "$OUT" "$SEEDS" <<'PY'
import json, re, sys
out, seeds = sys.argv[1], int(sys.argv[2])
print("== coactive (defaults: window 16, step 0.1, averaged iterate), mean over seeds")
curves = []
for s in range(1, seeds + 1):
    rounds = [json.loads(l) for l in open(f"{out}/seed{s}/coactive.jsonl")]
    curves.append(rounds)
print("rounds  average regret  held-out ratio")
for t in (10, 50, 100, 200, 400):
    reg = sum(c[t - 1]["average_regret"] for c in curves) / len(curves)
    held = [c[t - 1]["held_out"] for c in curves if c[t - 1]["held_out"] is not None]
    h = f"{sum(held) / len(held):.4f}" if len(held) == len(curves) else "-"
    print(f"{t:6d}  {reg:14.4f}  {h:>14}")
print("== waypoint spacing, held-out ratio per seed and mean: the default (latent MaxEnt) | bundle (CCCP)")
per = {}
for s in range(1, seeds + 1):
    for line in open(f"{out}/seed{s}/waypoints.txt"):
        k, r, c = re.match(r"seed \d+ spacing (\d+): ([0-9.]+) ([0-9.]+)", line).groups()
        per.setdefault(int(k), []).append((float(r), float(c)))
for k, rs in sorted(per.items()):
    m = [sum(x[i] for x in rs) / len(rs) for i in (0, 1)]
    print(f"spacing {k:2d}: " + " ".join(f"{r:.4f}" for r, _ in rs) + f"  mean {m[0]:.4f} | "
          + " ".join(f"{c:.4f}" for _, c in rs) + f"  mean {m[1]:.4f}")
PY
