#!/usr/bin/env python3
"""Minimax coefficients of LaneMath::Fast's single sine polynomial on [-pi/2, pi/2].

sin r ~= r + r^3 P(r^2), P of degree D in z = r^2, minimising the *relative* error of sin r over
r in (0, pi/2] by the Remez exchange in 60-digit arithmetic (mpmath). Prints the minimax error
and the coefficients rounded to double (the constants `PolyK::t` of smc-batch's lane.rs).

    pip install mpmath
    python3 crates/smc-batch/tests/reference/sin_minimax.py [D]      # D = 7 by default

Not part of the Rust tests: smc-batch's unit tests check the evaluated polynomial against libm.
"""
import sys

import mpmath as mp

mp.mp.dps = 60
D = int(sys.argv[1]) if len(sys.argv) > 1 else 7
Z = (mp.pi / 2) ** 2


def g(z):
    """What P approximates: (sin r - r) / r^3 at r = sqrt(z) (its series near z = 0)."""
    if z < mp.mpf("1e-20"):
        return -mp.mpf(1) / 6 + z / 120
    r = mp.sqrt(z)
    return (mp.sin(r) - r) / r**3


def w(z):
    """Weight: (P - g) w is the relative error of sin r (w = r^3 / sin r)."""
    if z < mp.mpf("1e-20"):
        return z
    r = mp.sqrt(z)
    return r**3 / mp.sin(r)


def remez(deg, iters=25):
    n = deg + 2
    xs = [Z * (1 - mp.cos(mp.pi * i / (n - 1))) / 2 for i in range(n)]
    xs[0] = Z * mp.mpf("1e-6")
    grid = [Z * mp.mpf(k) / 4000 for k in range(1, 4001)]
    for _ in range(iters):
        a = mp.matrix(n, n)
        b = mp.matrix(n, 1)
        for i, x in enumerate(xs):
            for j in range(deg + 1):
                a[i, j] = x**j
            a[i, deg + 1] = (-1) ** i / w(x)
            b[i] = g(x)
        sol = mp.lu_solve(a, b)
        c = [sol[j] for j in range(deg + 1)]

        def err(x):
            return (sum(c[j] * x**j for j in range(deg + 1)) - g(x)) * w(x)

        ev = [err(x) for x in grid]
        # the extremum of each run of one sign: the next reference
        ext, best = [], 0
        for k in range(1, len(grid)):
            if mp.sign(ev[k]) != mp.sign(ev[best]):
                ext.append(grid[best])
                best = k
            elif abs(ev[k]) > abs(ev[best]):
                best = k
        ext.append(grid[best])
        if len(ext) >= n:
            s = max(range(len(ext) - n + 1), key=lambda s: min(abs(err(x)) for x in ext[s:s + n]))
            xs = ext[s:s + n]
    return c, max(abs(e) for e in ev)


c, e = remez(D)
print(f"degree {D} in z (sin r up to r^{2 * D + 3}): minimax relative error {mp.nstr(e, 5)}")
for x in c:
    print(repr(float(x)))
