#!/usr/bin/env bash
# Same-minute pairs of JAX and the lane engine on a noisy machine: per round, JAX on one thread
# (benches/python/lanes_lorenz.py jax 1024 1000 5, its min) and then the icount kernel
# `lanes_poly 1000` (the 1024 trajectories of benches/lanes.rs, 1000 steps; min of 3) of this
# checkout and, with BASE=<other icount binary>, of another build; all pinned to CPU (default 0).
# Prints ns per trajectory-step and the per-round ratios.
# Usage: cargo bench --bench icount --no-run && [BASE=...] [CPU=0] benches/lanes-pair.sh [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-10}
cpu=${CPU:-0}
cur=$(ls -t target/release/deps/icount-* | grep -v '\.d$' | head -1)
best() {
  local b=""
  for _ in 1 2 3; do
    local v; v=$(taskset -c "$cpu" "$@" | awk '{print $4 / 1024}')
    b=$(python3 -c "print(min(float('$v'), float('${b:-inf}')))")
  done
  echo "$b"
}
for ((i = 0; i < rounds; i++)); do
  j=$(taskset -c "$cpu" python3 benches/python/lanes_lorenz.py jax 1024 1000 5 2>&1 |
    sed -n 's/.*min \([0-9.]*\).*/\1/p')
  a=$(best "$cur" lanes_poly 1000)
  b=${BASE:+$(best "$BASE" lanes_poly 1000)}
  python3 - "$j" "$a" "${b:-}" <<'PY'
import sys, time
j, a = float(sys.argv[1]), float(sys.argv[2])
line = f"{time.strftime('%H:%M:%S')} jax {j:6.1f}  lanes {a:6.1f}  jax/lanes {j / a:.3f}"
if sys.argv[3]:
    b = float(sys.argv[3])
    line += f"  base {b:6.1f}  jax/base {j / b:.3f}  base/lanes {b / a:.3f}"
print(line)
PY
done
