#!/usr/bin/env bash
# Same-minute pairs of JAX and the lane engine on a noisy machine: per round, JAX on one thread
# (benches/python/lanes_lorenz.py jax 1024 1000 5, its min) and then each `icount` kernel of
# KERNELS (default `lanes_poly`; e.g. KERNELS="lanes_fast lanes_poly": the 1024 trajectories of
# benches/lanes.rs, 1000 steps; min of 3) of this checkout and, with BASE=<other icount
# binary>, the first kernel of another build; all pinned to CPU (default 0).
# Prints ns per trajectory-step and the per-round ratios JAX / kernel.
# Usage: cargo bench --bench icount --no-run && [KERNELS=...] [BASE=...] [CPU=0] benches/lanes-pair.sh [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-10}
cpu=${CPU:-0}
kernels=${KERNELS:-lanes_poly}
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
  line="$(date -u +%H:%M:%S) jax $j"
  for k in $kernels; do
    a=$(best "$cur" "$k" 1000)
    line+="  $k $a jax/$k $(python3 -c "print(f'{$j / $a:.3f}')")"
  done
  if [ -n "${BASE:-}" ]; then
    k=${kernels%% *}
    b=$(best "$BASE" "$k" 1000)
    line+="  base:$k $b jax/base $(python3 -c "print(f'{$j / $b:.3f}')")"
  fi
  echo "$line"
done
