#!/usr/bin/env python3
"""Interleaved wall-clock A/B of the icount kernels on a noisy shared machine.

Usage: benches/quicktime.py N R kernel... [--vs OTHER_ICOUNT_BINARY]... [--pin CPU]
(build first: cargo bench --bench icount --no-run). Every kernel runs R rounds of N
iterations on this checkout's newest icount binary and on each --vs binary
(e.g. icounts built from older commits in other directories), in a shuffled order per round,
so that before/after ratios come from the same minutes of machine load. --pin CPU runs every
process under `taskset -c CPU`.

Prints per kernel and binary the min and median ns/step over the rounds and, for each --vs
binary, the median over rounds of the per-round ratio (this binary / other) with a 95 %
bootstrap interval, and how often this binary was the faster one.
"""
import glob, os, random, statistics, subprocess, sys

os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
args = sys.argv[1:]
others, pin = [], None
while "--vs" in args:
    i = args.index("--vs")
    others.append(args[i + 1])
    del args[i : i + 2]
if "--pin" in args:
    i = args.index("--pin")
    pin = args[i + 1]
    del args[i : i + 2]
bins = [b for b in glob.glob("target/release/deps/icount-*") if not b.endswith(".d")]
exe = max(bins, key=os.path.getmtime)
n, r, kernels = int(args[0]), int(args[1]), args[2:]
runs = [("this", exe)] + [(f"vs{j + 1}", b) for j, b in enumerate(others)]
times = {(p, k): [] for p, _ in runs for k in kernels}
for _ in range(r):
    for k in kernels:
        order = list(runs)
        random.shuffle(order)
        for p, b in order:
            cmd = (["taskset", "-c", pin] if pin else []) + [b, k, str(n)]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
            times[(p, k)].append(float(out.split()[3]))


def interval(v):
    """95 % bootstrap interval of the median of v."""
    rng = random.Random(1)
    meds = sorted(statistics.median(rng.choices(v, k=len(v))) for _ in range(2000))
    return meds[50], meds[1949]


for p, b in runs:
    print(f"{p}: {b}")
for k in kernels:
    for p, _ in runs:
        v = times[(p, k)]
        print(f"{k:22s} {p:5s} min {min(v):9.2f} median {statistics.median(v):9.2f} ns/step")
    mine = times[("this", k)]
    for p, _ in runs[1:]:
        ratios = [a / b for a, b in zip(mine, times[(p, k)])]
        lo, hi = interval(ratios)
        faster = sum(x < 1.0 for x in ratios) / len(ratios)
        print(
            f"{k:22s} this/{p}: median ratio {statistics.median(ratios):.3f} "
            f"[{lo:.3f}, {hi:.3f}], this faster in {faster:.0%} of {len(ratios)} rounds"
        )
