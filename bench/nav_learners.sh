#!/usr/bin/env bash
# Every grid learner on the same navigation data: train on 2 maps × 4 paths (128²), score on
# 4 held-out maps × 4 paths, for each expert behaviour. Usage: bash bench/nav_learners.sh [OUT]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/nav-learners}
mkdir -p "$out"
cargo build --release --quiet
mmp=target/release/mmp
printf "%-10s %-12s %10s %8s %8s %9s\n" expert learner cost_ratio loss overlap train_s
for expert in roads trees nonlinear; do
  d="$out/$expert"
  [ -f "$d/train/manifest.json" ] || $mmp gen nav --out "$d" --expert "$expert" --maps 2 --paths 4 --test-maps 4 >/dev/null
  for algo in bundle subgradient maxent learch; do
    start=$(date +%s.%N)
    $mmp train "$d/train/manifest.json" -o "$d/$algo.json" --algo "$algo" -q
    secs=$(python3 -c "print('%.2f' % ($(date +%s.%N) - $start))")
    $mmp eval --model "$d/$algo.json" "$d/test/manifest.json" --json >"$d/$algo.eval.json"
    python3 - "$d/$algo.eval.json" "$expert" "$algo" "$secs" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["mean"]
print("%-10s %-12s %10.4f %8.3f %8.3f %9s" % (sys.argv[2], sys.argv[3], m["mean_cost_ratio"], m["mean_loss"], m["mean_overlap"], sys.argv[4]))
PY
  done
done
