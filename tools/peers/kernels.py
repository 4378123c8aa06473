#!/usr/bin/env python3
"""Peer timings for analyses/benches/kernels.rs: scipy on the same kinds of seeded random
matrices (stable A = R - (max Re λ(R) + 0.5) I, Q = G Gᵀ, B random), single-threaded.
Run with OPENBLAS_NUM_THREADS=1 right after `cargo bench --bench kernels` and quote both.

    OPENBLAS_NUM_THREADS=1 python3 tools/peers/kernels.py
"""
import os, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np
import scipy, scipy.linalg as sl

def stable(rng, n):
    r = rng.random((n, n)) - 0.5
    return r - np.eye(n) * (np.linalg.eigvals(r).real.max() + 0.5)

def timed(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter(); f(); ts.append(time.perf_counter() - t)
    return np.median(ts)

rng = np.random.default_rng(2024)
print(f"scipy {scipy.__version__}, numpy {np.__version__}")
for n, reps in [(168, 20), (1000, 3)]:
    a = stable(rng, n); g = rng.random((n, n)) - 0.5; q = g @ g.T
    b = rng.random((n, 3)) - 0.5; r = np.eye(3)
    print(f"n = {n}: schur {timed(lambda: sl.schur(a), reps)*1e3:.1f} ms, "
          f"lyapunov {timed(lambda: sl.solve_continuous_lyapunov(a, -q), reps)*1e3:.1f} ms")
    if n <= 168:
        ad = (rng.random((n, n)) - 0.5); ad *= 0.9 / np.abs(np.linalg.eigvals(ad)).max()
        print(f"n = {n}: CARE {timed(lambda: sl.solve_continuous_are(a, b, q, r), reps)*1e3:.1f} ms, "
              f"DARE {timed(lambda: sl.solve_discrete_are(ad, b, q, r), reps)*1e3:.1f} ms")
