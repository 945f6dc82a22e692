#!/usr/bin/env bash
# Callgrind instructions per trajectory-step of the lane engine (the `lanes_*` kernels of
# benches/icount.rs): (Ir(S2) − Ir(S1)) / ((S2 − S1) · 1024), free of set-up cost.
# Usage: benches/lanes-icount.sh [kernel ...]   (build first: cargo bench --bench icount --no-run)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${ICOUNT_BIN:-$(ls -t target/release/deps/icount-* | grep -v '\.d$' | head -1)}
s1=100; s2=400
ir() {
  valgrind --tool=callgrind --callgrind-out-file=/tmp/licount.$$.out "$bin" "$1" "$2" >/dev/null 2>&1
  local v; v=$(grep -E '^(summary|totals):' /tmp/licount.$$.out | head -1 | awk '{print $2}')
  rm -f /tmp/licount.$$.out; echo "$v"
}
for k in ${*:-lanes_poly lanes_libm}; do
  a=$(ir "$k" $s1); b=$(ir "$k" $s2)
  printf '%-16s %8.1f instructions/trajectory-step\n' "$k" "$(echo "($b - $a) / (($s2 - $s1) * 1024)" | bc -l)"
done
