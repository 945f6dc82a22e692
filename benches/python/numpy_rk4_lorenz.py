#!/usr/bin/env python3
"""Plain NumPy fixed-step RK4 of the paper's Lorenz closed loop: h = 1e-4 over 3 s (30 000
steps), recorded every 1 ms, the same problem as our `lorenz_3s_rk4_1e-4_continuous` bench.

    python3 benches/python/numpy_rk4_lorenz.py [out.csv]

Prints the wall and CPU (process) time per RK4 step; on a shared machine the CPU time is
the fairer number.
"""
import sys
import time

import numpy as np

from lorenz_loop import Y0, rhs, write_csv

H, T_FINAL, EVERY = 1e-4, 3.0, 10


def run(steps):
    """RK4 over `steps` steps from Y0, recording every EVERY steps (as a user would); returns
    (wall seconds, CPU seconds, (ts, ys))."""
    y = Y0.copy()
    ts, ys = [0.0], [y.copy()]
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps):
        t = k * H
        k1 = rhs(t, y)
        k2 = rhs(t + 0.5 * H, y + 0.5 * H * k1)
        k3 = rhs(t + 0.5 * H, y + 0.5 * H * k2)
        k4 = rhs(t + H, y + H * k3)
        y = y + H / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if (k + 1) % EVERY == 0:
            ts.append((k + 1) * H)
            ys.append(y.copy())
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu, (ts, ys)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "/tmp/numpy_rk4_lorenz.csv"
    steps = int(round(T_FINAL / H))
    wall, cpu, (ts, ys) = run(steps)
    y = ys[-1]
    write_csv(out, ts, ys)
    print(f"numpy RK4: {steps} steps in {wall:.3f} s wall = {wall / steps * 1e6:.1f} us/step "
          f"(CPU {cpu:.3f} s = {cpu / steps * 1e6:.1f} us/step); "
          f"final ||z|| = {np.linalg.norm(y[:3]):.3e}, kappa_hat = {y[5]:.6f}; wrote {out}")


if __name__ == "__main__":
    main()
