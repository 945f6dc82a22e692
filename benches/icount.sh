#!/usr/bin/env bash
# Per-step instruction counts under callgrind: (Ir(N2) - Ir(N1)) / (N2 - N1) for each kernel.
# Usage: benches/icount.sh [kernel ...]   (build first: cargo bench --bench icount --no-run)
# ICOUNT_BIN=path/to/icount-binary benches/icount.sh ... counts another build (e.g. an older commit).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${ICOUNT_BIN:-$(ls -t target/release/deps/icount-* | grep -v '\.d$' | head -1)}
n1=2000; n2=22000
kernels=${*:-baseline baseline_sqrt lorenz_fixed lorenz_fixed_libm lorenz_fixed_handmodel lorenz_dyn duffing_fixed duffing_dyn n12_fixed n12_dyn rk4_lorenz rk4_lorenz_libm rk4_lorenz_handplant rk4_baseline rk4_baseline_sqrt}
ir() {
  valgrind --tool=callgrind --callgrind-out-file=/tmp/icount.$$.out "$bin" "$1" "$2" >/dev/null 2>&1
  local v; v=$(grep -E '^(summary|totals):' /tmp/icount.$$.out | head -1 | awk '{print $2}')
  rm -f /tmp/icount.$$.out; echo "$v"
}
for k in $kernels; do
  a=$(ir "$k" $n1); b=$(ir "$k" $n2)
  printf '%-16s %8.1f instructions/step\n' "$k" "$(echo "($b - $a) / ($n2 - $n1)" | bc -l)"
done
