#!/usr/bin/env bash
# Time and oracle calls to a relative gap of 1e-3: bundle vs subgradient vs the compact QP,
# on the demo's navigation data, examples/tabular.json, a 32² objectworld (16 demos of 8
# steps, --horizon 8) and gymnasium's FrozenLake 8×8 (needs `pip install gymnasium`).
#   bash bench/convergence.sh [OUT_DIR] [SUBGRADIENT_ITERATIONS]
# Prints one table row per learner and dataset. "to 1e-3" is the first iteration whose best
# objective is within 1e-3 (relative) of the QP optimum; "certified" is whether the learner's
# own certificate reached a relative gap of 1e-3.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-convergence}
iters=${2:-20000}
mkdir -p "$out"
cargo build --release -q
B=target/release/mmp
[ -f "$out/nav/train/manifest.json" ] || $B gen nav --out "$out/nav" >/dev/null
[ -f "$out/objectworld.json" ] || $B gen objectworld --out "$out/objectworld.json" >/dev/null
if [ ! -f "$out/frozenlake.json" ]; then
  python3 bench/frozenlake/make_dataset.py --out "$out/frozenlake.json" >/dev/null || echo "(no gymnasium: FrozenLake skipped)"
fi
row() { # name dataset extra-args...
  local name=$1 data=$2; shift 2
  [ -f "$data" ] || return 0
  local t0 t1
  t0=$(date +%s.%N)
  $B train "$data" -o "$out/$name-qp.json" --algo qp -q "$@"
  t1=$(date +%s.%N)
  local qp_s; qp_s=$(python3 -c "print($t1 - $t0)")
  $B train "$data" -o "$out/$name-bundle.json" --algo bundle --tolerance 1e-3 --iterations 1000 --log "$out/$name-bundle.log" -q "$@"
  $B train "$data" -o "$out/$name-sg.json" --algo subgradient --tolerance 1e-3 --iterations "$iters" --log "$out/$name-sg.log" -q "$@"
  python3 - "$out" "$name" "$qp_s" <<'PY'
import json, sys
out, name, qp_s = sys.argv[1], sys.argv[2], float(sys.argv[3])
qp = json.load(open(f"{out}/{name}-qp.json"))
opt = qp["objective"]
print(f"{name:12s} qp          objective {opt:.6f}  {qp_s:8.2f} s (wall, incl. reading)")
for learner, tag in [("bundle", "bundle"), ("subgradient", "sg")]:
    lines = [json.loads(l) for l in open(f"{out}/{name}-{tag}.log")]
    hit = next((l for l in lines if l["best_objective"] <= opt * (1 + 1e-3)), None)
    cert = next((l for l in lines if l["gap"] is not None and l["gap"] <= 1e-3 * abs(l["best_objective"])), None)
    last = lines[-1]
    if hit:
        s = f"to 1e-3: {hit['oracle_calls']:7d} calls {hit['elapsed_s']:8.3f} s"
    else:
        s = f"to 1e-3: not in {last['iteration']} iterations ({last['oracle_calls']} calls, {last['elapsed_s']:.1f} s; best {last['best_objective']:.6f})"
    c = f"certified at {cert['oracle_calls']} calls {cert['elapsed_s']:.3f} s" if cert else f"not certified (relative gap {last['gap'] / abs(last['best_objective']):.2e})"
    print(f"{name:12s} {learner:11s} {s}; {c}")
PY
}
row nav "$out/nav/train/manifest.json"
row tabular examples/tabular.json
row objectworld "$out/objectworld.json" --horizon 8
row frozenlake "$out/frozenlake.json" --loss-scale 0.01
