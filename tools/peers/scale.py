#!/usr/bin/env python3
"""Peer timings for analyses/benches/scale.rs, single-threaded, on the same 500-mode 6×6
model (written by `acoss model synthetic`, so both sides use identical numbers):

* python-control `zeros` (Slycot AB08ND when installed) of the 1000-state modal system,
  and of its 3×3 corner (the issue's 1000-state 3×3 figure);
* scipy `solve_continuous_are` and `solve_continuous_lyapunov` at n = 1000 on seeded
  random stable systems of the kernels bench's kind.

    cargo build --release -p acoss
    OPENBLAS_NUM_THREADS=1 python3 tools/peers/scale.py [path/to/acoss]

CARE at n = 1000 takes several minutes in scipy; pass --no-care to skip it.
"""
import os, sys, subprocess, time, tomllib
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np
import scipy, scipy.linalg as sl
import control

args = [a for a in sys.argv[1:] if not a.startswith("--")]
acoss = args[0] if args else os.path.expanduser("~/.cache/acoss-target/release/acoss")
text = subprocess.run([acoss, "model", "synthetic", "--modes", "500", "--inputs", "6", "--outputs", "6",
                       "--omega-min", "0.5", "--omega-max", "500"], check=True, capture_output=True, text=True).stdout
m = tomllib.loads(text)

def modal_ss(modes, ni, no):
    n = 2 * len(modes)
    A = np.zeros((n, n)); B = np.zeros((n, ni)); C = np.zeros((no, n))
    for k, md in enumerate(modes):
        w = md["omega_rad_per_s"]; z = md["zeta"]
        A[2*k, 2*k+1] = 1.0; A[2*k+1, 2*k] = -w*w; A[2*k+1, 2*k+1] = -2*z*w
        B[2*k+1, :] = md["b"][:ni]; C[:, 2*k] = md["c"][:no]
    return A, B, C, np.zeros((no, ni))

def timed(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter(); f(); ts.append(time.perf_counter() - t)
    return np.median(ts)

try:
    import slycot
    backend = f"Slycot {slycot.__version__}"
except ImportError:
    backend = "no Slycot (scipy fallback)"
print(f"python-control {control.__version__} ({backend}), scipy {scipy.__version__}, numpy {np.__version__}")
for ni in (6, 3):
    A, B, C, D = modal_ss(m["modes"], ni, ni)
    sys_ = control.ss(A, B, C, D)
    t = timed(lambda: sys_.zeros(), 3)
    print(f"zeros, 1000 states, {ni}x{ni}: {t:.3f} s ({len(sys_.zeros())} zeros)")

rng = np.random.default_rng(2024)
n = 1000
r = rng.random((n, n)) - 0.5
a = r - np.eye(n) * (np.linalg.eigvals(r).real.max() + 0.5)
g = rng.random((n, n)) - 0.5; q = g @ g.T
b = rng.random((n, 3)) - 0.5
print(f"lyapunov n = 1000: {timed(lambda: sl.solve_continuous_lyapunov(a, -q), 3):.2f} s")
if "--no-care" not in sys.argv:
    print(f"CARE n = 1000: {timed(lambda: sl.solve_continuous_are(a, b, q, np.eye(3)), 1):.1f} s")
