#!/usr/bin/env bash
# Route quality on `mmp gen graph` networks (a driver whose cost is not linear in the edge
# features): the default learner, MaxEnt, LEARCH, and shortest-distance / fastest-time routing
# (hand-written models), on the held-out trips. Usage: bash bench/graph_quality.sh [OUT]
# [NODES] [ROUTES] [SEEDS]  (defaults: target/graph-quality 10000 100 "1 2 3")
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/graph-quality}; NODES=${2:-10000}; ROUTES=${3:-100}; SEEDS=${4:-"1 2 3"}
cargo build --release -q
B=target/release/mmp
mkdir -p "$OUT"
names='["length_km", "time_min", "primary", "secondary", "residential", "lanes"]'
echo "{\"format\": \"mmp-model/1\", \"kind\": \"graph\", \"feature_names\": $names, \"weights\": [1, 0, 0, 0, 0, 0], \"bias\": 1e-9}" > "$OUT/shortest.json"
echo "{\"format\": \"mmp-model/1\", \"kind\": \"graph\", \"feature_names\": $names, \"weights\": [0, 1, 0, 0, 0, 0], \"bias\": 1e-9}" > "$OUT/fastest.json"
printf "%-6s %-22s %10s %8s %8s %8s\n" seed routing cost_ratio overlap match seconds
for seed in $SEEDS; do
  d="$OUT/s$seed"
  rm -rf "$d"
  $B gen graph --out "$d" --nodes "$NODES" --routes "$ROUTES" --seed "$seed" > /dev/null
  for algo in bundle maxent learch; do
    start=$(date +%s.%N)
    $B train "$d/train/manifest.json" -o "$d/$algo.json" --algo "$algo" -q
    secs=$(echo "$(date +%s.%N) - $start" | bc)
    eval_line=$($B eval --model "$d/$algo.json" "$d/test/manifest.json" --json | python3 -c 'import json,sys; m=json.load(sys.stdin)["mean"]; print("%.4f %.3f %.3f" % (m["mean_cost_ratio"], m["mean_overlap"], m["match_rate"]))')
    printf "%-6s %-22s %10s %8s %8s %8.1f\n" "$seed" "$algo (learned)" $eval_line "$secs"
  done
  for base in shortest fastest; do
    eval_line=$($B eval --model "$OUT/$base.json" "$d/test/manifest.json" --json | python3 -c 'import json,sys; m=json.load(sys.stdin)["mean"]; print("%.4f %.3f %.3f" % (m["mean_cost_ratio"], m["mean_overlap"], m["match_rate"]))')
    printf "%-6s %-22s %10s %8s %8s %8s\n" "$seed" "$base" $eval_line "-"
  done
done
