#!/usr/bin/env bash
# Instructions executed per 8-variant lane step of the CPU back end (AVX2 path) on the
# bench workload, counted by callgrind: a deterministic figure where the wall clock of a
# shared machine is too noisy to see a 10 % change (docs/performance.md, issue 8).
#   scripts/instructions-per-step.sh [BINARY]   (default target/release/railsweep)
# Needs valgrind (apt-get install valgrind) and an AVX2 CPU without AVX-512 (on AVX-512
# the lanes are 16 wide and the function is integrate_lanes_avx512).
set -euo pipefail
b=${1:-target/release/railsweep}
out=$(mktemp)
trap 'rm -f "$out"' EXIT
res=$(valgrind --tool=callgrind --callgrind-out-file="$out" "$b" bench --backend cpu --steps 100 --json 2>/dev/null | grep '"cpu')
ir=$(callgrind_annotate --inclusive=yes "$out" | grep "integrate_lanes_avx2 " | head -1 | awk '{gsub(",","",$1); print $1}')
python3 - "$res" "$ir" <<'PY'
import json, sys
d = json.loads(sys.argv[1]); ir = int(sys.argv[2])
# the bench's warm-up run: 256 variants x 10 steps
steps = d["runs"] * d["variants"] * d["steps"] + 256 * 10
print(f"{ir * 8 / steps:.1f} instructions per lane step ({d['runs']} runs)")
PY
