#!/usr/bin/env python3
"""High-precision references for the CARE and Lyapunov tests of smc-linalg.

Not run by cargo: its output is stored as tests/data/equations_reference.txt, which
tests/equations_reference.rs reads. Regenerate with

    pip install numpy scipy mpmath
    python3 crates/smc-linalg/tests/reference/equations_reference.py \
        > crates/smc-linalg/tests/data/equations_reference.txt

Method (40 significant digits, mpmath):
* CARE  Aᵀ X + X A − X G X + Q = 0, G = B R⁻¹ Bᵀ: Newton–Kleinman iteration started from
  SciPy's solve_continuous_are (a stabilising float solution); each step solves the Lyapunov
  equation (A − G X)ᵀ X⁺ + X⁺ (A − G X) + Q + X G X = 0 by its Kronecker form in mpmath.
  Iterated until the mpmath residual is below 1e-35 relative; the closed loop is checked to be
  Hurwitz (in float) so X is the stabilising solution.
* Lyapunov  A X + X Aᵀ + Q = 0: the Kronecker system (I ⊗ A + A ⊗ I) vec X = −vec Q in mpmath.

Output format, one block per case:
    case NAME
    kind care|lyap
    n N
    m M            (care only)
    A <n*n numbers, row-major>
    B <n*m numbers, row-major>   (care only)
    Q <n*n numbers>
    R <m*m numbers>              (care only)
    X <n*n numbers, 40 digits>
    end
"""
import mpmath as mp
import numpy as np
import scipy.linalg as sl

mp.mp.dps = 50


def mpm(a):
    a = np.atleast_2d(np.asarray(a, dtype=float))
    return mp.matrix([[mp.mpf(float(v)) for v in row] for row in a])


def kron_lyap(a, q):
    """Solve a X + X aᵀ + q = 0 (mpmath, Kronecker form, column-major vec)."""
    n = a.rows
    k = mp.matrix(n * n, n * n)
    for j in range(n):
        for i in range(n):
            r = j * n + i  # vec index of X[i, j]
            for p in range(n):
                # (A X)[i,j] = sum_p A[i,p] X[p,j]
                k[r, j * n + p] += a[i, p]
                # (X Aᵀ)[i,j] = sum_p X[i,p] A[j,p]
                k[r, p * n + i] += a[j, p]
    rhs = mp.matrix(n * n, 1)
    for j in range(n):
        for i in range(n):
            rhs[j * n + i] = -q[i, j]
    v = mp.lu_solve(k, rhs)
    x = mp.matrix(n, n)
    for j in range(n):
        for i in range(n):
            x[i, j] = v[j * n + i]
    return x


def fro(m):
    return mp.sqrt(sum(m[i, j] ** 2 for i in range(m.rows) for j in range(m.cols)))


def care_ref(a, b, q, r):
    A, B, Q, R = mpm(a), mpm(b), mpm(q), mpm(r)
    G = B * mp.inverse(R) * B.T
    G = (G + G.T) / 2
    x0 = sl.solve_continuous_are(np.asarray(a, float), np.asarray(b, float),
                                 np.asarray(q, float), np.asarray(r, float))
    X = mpm((x0 + x0.T) / 2)
    for _ in range(60):
        ak = A - G * X
        X = kron_lyap(ak.T, Q + X * G * X)
        X = (X + X.T) / 2
        res = A.T * X + X * A - X * G * X + Q
        den = fro(Q) + fro(A.T * X) + fro(X * A) + fro(X * G * X)
        if fro(res) / den < mp.mpf("1e-40"):
            break
    else:
        raise RuntimeError("Newton did not converge")
    cl = np.array((A - G * X).tolist(), dtype=float)
    assert max(np.linalg.eigvals(cl).real) < 0, "not stabilising"
    return X


def row(m):
    m = np.atleast_2d(np.asarray(m, dtype=float))
    return " ".join(repr(float(v)) for v in m.ravel())


def mprow(x):
    return " ".join(mp.nstr(x[i, j], 40, min_fixed=1, max_fixed=0)
                    for i in range(x.rows) for j in range(x.cols))


CARE_CASES = [
    # the issue-17 reproducer: weakly actuated unstable mode
    ("weak_unstable_mode", np.diag([2.0, -1.0]), [[1e-5], [1.0]], np.eye(2), [[1.0]]),
    # cheap control: R = 1e-8 on a double integrator
    ("cheap_control", [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[1e-8]]),
    # badly scaled states (x2 in other units) and large Q spread
    ("bad_units", [[1.0, 1e4], [0.0, 2.0]], [[0.0], [1e-4]], np.diag([1.0, 1e-6]), [[1.0]]),
    # Q with a 1e12 spread, 3 states
    ("q_spread", [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -2.0, -3.0]],
     [[0.0], [0.0], [1.0]], np.diag([1e6, 1.0, 1e-6]), [[1.0]]),
    # nearly unstabilisable pair of unstable modes, 2 inputs
    ("near_unstabilisable", [[1.0, 0.0, 0.0, 0.0], [0.0, 1.1, 0.0, 0.0],
                             [0.0, 0.0, -2.0, 1.0], [0.0, 0.0, 0.0, -3.0]],
     [[1e-3, 0.0], [1e-3, 1e-6], [1.0, 0.0], [0.0, 1.0]], np.eye(4), np.eye(2)),
    # a well-conditioned control case (Lorenz-like pair)
    ("well_conditioned", [[-10.0, 10.0, 0.0], [28.0, -1.0, 0.0], [0.0, 0.0, -8.0 / 3.0]],
     [[0.0], [1.0], [0.0]], np.eye(3), [[1.0]]),
]

LYAP_CASES = [
    # the issue-17 reproducer: eigenvalues −1e-6 ± i
    ("near_axis_rotation", [[-1e-6, 1.0], [-1.0, -1e-6]], np.eye(2)),
    # non-normal, slow mode near the axis
    ("near_axis_nonnormal", [[-1e-5, 100.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -2.0]],
     np.eye(3)),
]


def main():
    for name, a, b, q, r in CARE_CASES:
        x = care_ref(a, b, q, r)
        n, m = np.atleast_2d(b).shape
        print(f"case {name}\nkind care\nn {n}\nm {m}")
        print("A", row(a)); print("B", row(b)); print("Q", row(q)); print("R", row(r))
        print("X", mprow(x)); print("end")
    for name, a, q in LYAP_CASES:
        x = kron_lyap(mpm(a), mpm(q))
        n = np.atleast_2d(a).shape[0]
        print(f"case {name}\nkind lyap\nn {n}")
        print("A", row(a)); print("Q", row(q)); print("X", mprow(x)); print("end")


if __name__ == "__main__":
    main()
