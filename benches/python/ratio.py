#!/usr/bin/env python3
"""Same-run ratio of the plain NumPy RK4 loop to ours, per RK4 step of the Lorenz closed loop.

    cargo bench --bench icount --no-run
    python3 benches/python/ratio.py [ROUNDS] [KERNEL...]

Alternates, ROUNDS times (default 5): one NumPy run of the whole 3 s trajectory (30 000 RK4
steps at h = 1e-4, `numpy_rk4_lorenz.run`) and, for each KERNEL (default `rk4_lorenz`), the
best of 9 runs of the same 30 000 steps from the same initial state in our icount binary
(`rk4_lorenz` = the library's ClosedLoop + Rk4; `rk4_baseline`, `rk4_baseline_sqrt` = the
hand-written loops). The machine's load changes over minutes, so only ratios of numbers taken
in the same rounds mean anything; the script prints the minimum and the median over rounds of
each and their ratios.
"""
import glob
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from numpy_rk4_lorenz import run  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
STEPS = 30000


def ours(exe, kernel):
    best = float("inf")
    for _ in range(9):
        out = subprocess.run([exe, kernel, str(STEPS)], capture_output=True, text=True,
                             check=True).stdout
        best = min(best, float(out.split()[3]) / 1000.0)  # ns -> us per step
    return best


def main():
    args = sys.argv[1:]
    rounds = int(args[0]) if args else 5
    kernels = args[1:] or ["rk4_lorenz"]
    bins = [b for b in glob.glob(os.path.join(ROOT, "target/release/deps/icount-*"))
            if not b.endswith(".d")]
    exe = max(bins, key=os.path.getmtime)
    np_wall, np_cpu, mine = [], [], {k: [] for k in kernels}
    for r in range(rounds):
        wall, cpu, _ = run(STEPS)
        np_wall.append(wall / STEPS * 1e6)
        np_cpu.append(cpu / STEPS * 1e6)
        for k in kernels:
            mine[k].append(ours(exe, k))
        print(f"round {r + 1}: numpy {np_wall[-1]:.1f} us wall, {np_cpu[-1]:.1f} us CPU; "
              + ", ".join(f"{k} {mine[k][-1] * 1e3:.1f} ns" for k in kernels), flush=True)
    print(f"numpy per RK4 step: min {min(np_wall):.1f} us wall ({min(np_cpu):.1f} CPU), "
          f"median {statistics.median(np_wall):.1f} us wall "
          f"({statistics.median(np_cpu):.1f} CPU)")
    for k in kernels:
        lo, med = min(mine[k]), statistics.median(mine[k])
        print(f"{k:18s} min {lo * 1e3:.1f} ns, median {med * 1e3:.1f} ns: "
              f"numpy/ours = {min(np_wall) / lo:.0f}x (min/min, wall), "
              f"{statistics.median(np_wall) / med:.0f}x (median/median, wall), "
              f"{min(np_cpu) / lo:.0f}x (numpy CPU min / ours min)")


if __name__ == "__main__":
    main()
