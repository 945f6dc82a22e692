#!/usr/bin/env python3
"""A batch of the paper's Lorenz closed loop (Section IV-B: eq. 9, 26-28, 41-42), N trajectories
from random initial states, classical RK4 h = 1e-4 -- the loop `smc_batch` runs in SIMD lanes --
written the ways a Python user would: NumPy vectorised over trajectories, JAX jit over a
structure-of-arrays batch (lax.fori_loop over the steps), Numba njit (a compiled scalar loop).

Each trajectory has its own surface offset ||z1(0)|| (eq. 9), as in a sweep over initial states.
The arithmetic is that of the hand-written Rust loop of benches/common/mod.rs with the powers
|z1|^(-1/4) and |z1|^(3/4) by square roots (as the lane engine evaluates alpha = 3/4).

    pip install numpy jax numba          # CPU wheels; float64 is enabled below for JAX
    python3 benches/python/lanes_lorenz.py numpy 1024 200 5
    python3 benches/python/lanes_lorenz.py jax   1024 2000 5
    python3 benches/python/lanes_lorenz.py numba 1024 2000 5
    python3 benches/python/lanes_lorenz.py all   1024 1000 5   # the three, one after another

With more than one core, the same loop as a Python user would spread it over the cores:

    python3 benches/python/lanes_lorenz.py numba-parallel 1024 2000 5   # prange over trajectories
    SMC_JAX_DEVICES=2 python3 benches/python/lanes_lorenz.py jax-devices 1024 2000 5
                      # the batch sharded over 2 XLA host devices (one thread each)

(numba-parallel uses NUMBA_NUM_THREADS threads, default: all cores.)

Arguments: implementation, N trajectories, steps per timed call, repeats. Prints the median
(and min) wall time per trajectory-step in ns over the repeats; one thread for Numba (no
parallel=True), JAX/XLA on the CPU (it may use more than one thread for large arrays: the
script pins XLA to one thread with the flags below unless SMC_JAX_THREADS is set).
"""
import os
import sys
import time

if "SMC_JAX_THREADS" not in os.environ:
    os.environ.setdefault(
        "XLA_FLAGS",
        "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1",
    )

import numpy as np

H = 1e-4
EPS = 1e-6
PAM1_EPS = EPS ** (-0.25)  # eps^(alpha - 1), alpha = 3/4


def initial(n, seed=2026):
    rng = np.random.default_rng(seed)
    z = rng.uniform(-5.0, 5.0, size=(3, n))
    c0 = np.abs(z[0])  # ||z1(0)||
    lin_a = 1.05 + 0.02 * c0
    lin_b = -0.25 + 0.2 * c0
    y = np.stack([z[0], z[1], z[2], np.zeros(n), np.zeros(n), np.ones(n)])
    return y, lin_a, lin_b


def rhs_arrays(xp, t, y, lin_a, lin_b):
    """The closed-loop right-hand side over arrays of trajectories (xp = numpy or jax.numpy)."""
    z1, z2, z3, g1, g2, k = y[0], y[1], y[2], y[3], y[4], y[5]
    a1 = -8.0 * z1 + 8.0 * z2
    a2 = 60.0 * z1 - z2 - z1 * z3
    a3 = -(10.0 / 3.0) * z3 + z1 * z2
    r = xp.abs(z1)
    q = xp.sqrt(r)
    qq = xp.sqrt(q)
    big = r > EPS
    p = xp.where(big, 1.0 / xp.where(big, qq, 1.0), PAM1_EPS)  # |z1|^(alpha-1), regularised
    psi = q * qq * xp.sign(z1)  # |z1|^alpha sgn z1
    s1 = lin_a * z1 + z2 + 0.1 * psi
    s2 = lin_b * z1 + z3 + 1.0 * psi
    d1 = lin_a * a1 + a2 + 0.1 * 0.75 * p * a1
    d2 = lin_b * a1 + a3 + 1.0 * 0.75 * p * a1
    ns = xp.sqrt(s1 * s1 + s2 * s2)
    pos = ns > 0.0
    sq = xp.sqrt(ns)
    h = xp.where(pos, 1.0 / xp.where(pos, sq, 1.0), 0.0)
    e = xp.where(pos, 1.0 / xp.where(pos, ns, 1.0), 0.0)
    g = 2.1 + k
    u1 = -(d1 + g * h * s1 + 10.0 * s1 - g1)
    u2 = -(d2 + g * h * s2 + 10.0 * s2 - g2)
    s2t = xp.sin(2.0 * t)
    hz = 0.5 * z1 * z1
    phi0 = hz + s2t * z1 + 0.2 * z2 + z3 + t / 6.0 + s2t * s2t
    phi1 = hz + 0.3 * xp.cos(z1) + 0.5 * z2 * z3
    dd0 = sq * phi0 + 0.1 * u1 + 0.5 * u2
    dd1 = sq * phi1 + 0.7 * u2
    return xp.stack(
        [a1, a2 + u1 + dd0, a3 + u2 + dd1, -0.2 * e * s1, -0.2 * e * s2, sq / 0.3]
    )


def rk4_arrays(xp, t, y, lin_a, lin_b):
    k1 = rhs_arrays(xp, t, y, lin_a, lin_b)
    k2 = rhs_arrays(xp, t + 0.5 * H, y + 0.5 * H * k1, lin_a, lin_b)
    k3 = rhs_arrays(xp, t + 0.5 * H, y + 0.5 * H * k2, lin_a, lin_b)
    k4 = rhs_arrays(xp, t + H, y + H * k3, lin_a, lin_b)
    return y + (H / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def bench_numpy(n, steps, reps):
    y0, la, lb = initial(n)
    times = []
    for _ in range(reps):
        y = y0.copy()
        t0 = time.perf_counter()
        t = 0.0
        for _ in range(steps):
            y = rk4_arrays(np, t, y, la, lb)
            t += H
        times.append(time.perf_counter() - t0)
    return times, y


def bench_jax(n, steps, reps):
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    y0, la, lb = initial(n)
    y0, la, lb = jnp.asarray(y0), jnp.asarray(la), jnp.asarray(lb)

    @jax.jit
    def run(y):
        def body(i, y):
            return rk4_arrays(jnp, i * H, y, la, lb)

        return jax.lax.fori_loop(0, steps, body, y)

    run(y0).block_until_ready()  # compile
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        y = run(y0).block_until_ready()
        times.append(time.perf_counter() - t0)
    return times, np.asarray(y)


def bench_jax_devices(n, steps, reps):
    """`bench_jax` with the batch sharded over the XLA host devices (SMC_JAX_DEVICES)."""
    import jax

    jax.config.update("jax_enable_x64", True)
    # K host "devices": the batch is split into K shards, one per device
    jax.config.update("jax_num_cpu_devices", int(os.environ.get("SMC_JAX_DEVICES", "1")))
    import jax.numpy as jnp
    from jax.sharding import Mesh, NamedSharding, PartitionSpec

    devices = jax.devices()
    if len(devices) < 2:
        sys.exit("jax-devices: set SMC_JAX_DEVICES=K (K >= 2) to get K host devices")
    mesh = Mesh(np.array(devices), ("batch",))
    by_column = NamedSharding(mesh, PartitionSpec(None, "batch"))
    by_entry = NamedSharding(mesh, PartitionSpec("batch"))
    y0, la, lb = initial(n)
    y0 = jax.device_put(y0, by_column)
    la, lb = jax.device_put(la, by_entry), jax.device_put(lb, by_entry)

    @jax.jit
    def run(y, la, lb):
        def body(i, y):
            return rk4_arrays(jnp, i * H, y, la, lb)

        return jax.lax.fori_loop(0, steps, body, y)

    run(y0, la, lb).block_until_ready()  # compile
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        y = run(y0, la, lb).block_until_ready()
        times.append(time.perf_counter() - t0)
    print(f"jax-devices: {len(devices)} devices, output sharding {y.sharding}", flush=True)
    return times, np.asarray(y)


def bench_numba(n, steps, reps, parallel=False):
    import math

    from numba import njit, prange

    @njit(cache=False, fastmath=False)
    def rhs(t, z1, z2, z3, g1, g2, k, la, lb):
        a1 = -8.0 * z1 + 8.0 * z2
        a2 = 60.0 * z1 - z2 - z1 * z3
        a3 = -(10.0 / 3.0) * z3 + z1 * z2
        r = abs(z1)
        q = math.sqrt(r)
        qq = math.sqrt(q)
        p = 1.0 / qq if r > EPS else PAM1_EPS
        sgn = 1.0 if z1 > 0.0 else (-1.0 if z1 < 0.0 else 0.0)
        psi = q * qq * sgn
        s1 = la * z1 + z2 + 0.1 * psi
        s2 = lb * z1 + z3 + 1.0 * psi
        d1 = la * a1 + a2 + 0.1 * 0.75 * p * a1
        d2 = lb * a1 + a3 + 1.0 * 0.75 * p * a1
        ns = math.sqrt(s1 * s1 + s2 * s2)
        if ns > 0.0:
            sq = math.sqrt(ns)
            h = 1.0 / sq
            e = 1.0 / ns
        else:
            sq = 0.0
            h = 0.0
            e = 0.0
        g = 2.1 + k
        u1 = -(d1 + g * h * s1 + 10.0 * s1 - g1)
        u2 = -(d2 + g * h * s2 + 10.0 * s2 - g2)
        s2t = math.sin(2.0 * t)
        hz = 0.5 * z1 * z1
        phi0 = hz + s2t * z1 + 0.2 * z2 + z3 + t / 6.0 + s2t * s2t
        phi1 = hz + 0.3 * math.cos(z1) + 0.5 * z2 * z3
        dd0 = sq * phi0 + 0.1 * u1 + 0.5 * u2
        dd1 = sq * phi1 + 0.7 * u2
        return (a1, a2 + u1 + dd0, a3 + u2 + dd1, -0.2 * e * s1, -0.2 * e * s2, sq / 0.3)

    @njit(cache=False, fastmath=False)
    def advance(out, i, la, lb, steps):
        z1, z2, z3, g1, g2, k = out[0, i], out[1, i], out[2, i], out[3, i], out[4, i], out[5, i]
        a, b = la[i], lb[i]
        t = 0.0
        for _ in range(steps):
            k1 = rhs(t, z1, z2, z3, g1, g2, k, a, b)
            hh = 0.5 * H
            k2 = rhs(t + hh, z1 + hh * k1[0], z2 + hh * k1[1], z3 + hh * k1[2],
                     g1 + hh * k1[3], g2 + hh * k1[4], k + hh * k1[5], a, b)
            k3 = rhs(t + hh, z1 + hh * k2[0], z2 + hh * k2[1], z3 + hh * k2[2],
                     g1 + hh * k2[3], g2 + hh * k2[4], k + hh * k2[5], a, b)
            k4 = rhs(t + H, z1 + H * k3[0], z2 + H * k3[1], z3 + H * k3[2],
                     g1 + H * k3[3], g2 + H * k3[4], k + H * k3[5], a, b)
            w = H / 6.0
            z1 += w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            z2 += w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            z3 += w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
            g1 += w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
            g2 += w * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4])
            k += w * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5])
            t += H
        out[0, i], out[1, i], out[2, i], out[3, i], out[4, i], out[5, i] = z1, z2, z3, g1, g2, k

    @njit(cache=False, fastmath=False)
    def run(y, la, lb, steps):
        out = y.copy()
        for i in range(y.shape[1]):
            advance(out, i, la, lb, steps)
        return out

    @njit(cache=False, fastmath=False, parallel=True)
    def run_par(y, la, lb, steps):
        out = y.copy()
        for i in prange(y.shape[1]):
            advance(out, i, la, lb, steps)
        return out

    run = run_par if parallel else run

    y0, la, lb = initial(n)
    run(y0, la, lb, 2)  # compile
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        y = run(y0, la, lb, steps)
        times.append(time.perf_counter() - t0)
    return times, y


def main():
    which = sys.argv[1] if len(sys.argv) > 1 else "all"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 1024
    steps = int(sys.argv[3]) if len(sys.argv) > 3 else 1000
    reps = int(sys.argv[4]) if len(sys.argv) > 4 else 5
    impls = {"numpy": bench_numpy, "jax": bench_jax, "numba": bench_numba}
    names = list(impls) if which == "all" else [which]
    impls["numba-parallel"] = lambda n, steps, reps: bench_numba(n, steps, reps, parallel=True)
    impls["jax-devices"] = bench_jax_devices
    finals = {}
    for name in names:
        times, y = impls[name](n, steps, reps)
        per = sorted(1e9 * x / (n * steps) for x in times)
        med = per[len(per) // 2]
        finals[name] = y
        print(f"{name:6s} N = {n:6d} steps = {steps:6d}: median {med:8.1f} ns per trajectory-step "
              f"(min {per[0]:.1f}, {reps} repeats)", flush=True)
    # the implementations compute the same loop: their final states agree to rounding
    ref = next(iter(finals.values()))
    for name, y in finals.items():
        d = float(np.max(np.abs(y - ref)))
        print(f"{name:6s} max |y - y_{names[0]}| = {d:.2e}")


if __name__ == "__main__":
    main()
