#!/usr/bin/env bash
# Time per subgradient iteration against map size and number of examples, with 1 and 2
# threads, and peak memory (needs /usr/bin/time). Usage: bash bench/scale.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/scale}
mkdir -p "$out"
cargo build --release --quiet
mmp=target/release/mmp
per_iter() { # mean seconds between logged iterations 2..N
  python3 -c "
import json,sys
t=[json.loads(l)['elapsed_s'] for l in open('$1')]
d=[b-a for a,b in zip(t[1:],t[2:])] or [t[-1]]
print('%.3f' % (sum(d)/len(d)))"
}
run() { # size paths
  local dir="$out/s$1_p$2"
  [ -f "$dir/train/manifest.json" ] || $mmp gen nav --out "$dir" --size "$1" --maps 1 --paths "$2" --test-maps 1 >/dev/null
  for t in 1 2; do
    /usr/bin/time -f "%M" -o "$dir/rss$t" $mmp train "$dir/train/manifest.json" -o "$dir/m$t.json" \
      --iterations 5 --tolerance 0 --threads "$t" --log "$dir/log$t.jsonl" -q
    printf "%6s %6s %8s %10s s/iter %8.0f MiB\n" "$1" "$2" "$t" "$(per_iter "$dir/log$t.jsonl")" "$(( $(cat "$dir/rss$t") / 1024 ))"
  done
}
printf "%6s %6s %8s %17s %12s\n" size paths threads "time/iteration" "peak RSS"
for s in 256 512 1024 2048 4096; do run "$s" 2; done
for p in 1 4 8; do run 1024 "$p"; done
