"""Peer of `acoss identify` (output error, analyses/src/mle): the same fit written
independently with scipy — each mode sampled by zero-order hold
(scipy.signal.cont2discrete), its response by scipy.signal.lfilter, and
scipy.optimize.least_squares (trust-region reflective, 2-point Jacobian) on the residual
of the record. Parameters as acoss's: per mode w2, 2zw, b and c with the element of
largest share eliminated (held at the start's value). The start is the benchmark's
(analyses/benches/mle.rs): w 0.2 % off (alternating), zeta +10 %, b -5 %, c +5 %.

    acoss simulate --model TRUTH10.toml --test-signal ts2 --output rate --w0 0 --duration 300 --out sim
    acoss identify sim/record.csv --model START.toml --r0 2.5e-13 --out ident
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python3 tools/peers/mle_peer.py sim/record.csv START.toml ident/identify.json

Prints the time of the fit and the largest difference from acoss's estimates in units of
acoss's standard deviations.
"""
import json
import sys
import time
import tomllib

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import cont2discrete, lfilter

rec_path, start_path, ident_path = sys.argv[1:4]
text = open(rec_path).read().splitlines()
header = next(l for l in text if not l.startswith("#"))
names = [h.split(" (")[0] for h in header.split(",")]
data = np.loadtxt([l for l in text if not l.startswith("#")][1:], delimiter=",")
dt = data[1, 0] - data[0, 0]
model = tomllib.load(open(start_path, "rb"))
ins = [c["name"] for c in model["inputs"]]
outs = [c["name"] for c in model["outputs"]]
kind = model["outputs"][0].get("kind", "position")
for l in text:
    if l.startswith("# output ="):
        kind = l.split("=")[1].strip()
u = data[:, [names.index(n) for n in ins]]
y = data[:, [names.index(n) for n in outs]]
ni, no = u.shape[1], y.shape[1]

# Parameter layout: [w2, 2zw, b (minus eliminated), c (minus eliminated)] per mode.
layout = []
x0 = []
for k, m in enumerate(model["modes"]):
    b = np.array(m["b"], float)
    c = np.array(m["c"], float)
    sb, sc = b**2 / (b @ b), c**2 / (c @ c)
    elim = ("b", int(np.argmax(sb))) if sb.max() >= sc.max() else ("c", int(np.argmax(sc)))
    w = m["omega_rad_per_s"]
    x0 += [w * w, 2 * m["zeta"] * w]
    layout.append((k, "w2")); layout.append((k, "2zw"))
    for l in range(ni):
        if elim != ("b", l):
            layout.append((k, "b", l)); x0.append(b[l])
    for j in range(no):
        if elim != ("c", j):
            layout.append((k, "c", j)); x0.append(c[j])
x0 = np.array(x0)
r_d = 2.5e-13 / dt  # the record's R (rate sensors, Table 3-2) per sample
for l in text:
    if l.startswith("# r0 ="):
        r_d = float(l.split("=")[1]) / dt


def modes_of(x):
    ms = [dict(a0=None, a1=None, b=np.array(m["b"], float), c=np.array(m["c"], float)) for m in model["modes"]]
    for v, key in zip(x, layout):
        k = key[0]
        if key[1] == "w2":
            ms[k]["a0"] = v
        elif key[1] == "2zw":
            ms[k]["a1"] = v
        elif key[1] == "b":
            ms[k]["b"][key[2]] = v
        else:
            ms[k]["c"][key[2]] = v
    return ms


def residual(x):
    yh = np.zeros_like(y)
    for m in modes_of(x):
        A = np.array([[0, 1], [-m["a0"], -m["a1"]]])
        Bm = np.array([[0], [1.0]])
        Cm = np.array([[1.0, 0]]) if kind == "position" else np.array([[0, 1.0]])
        ad, bd, cd, dd, _ = cont2discrete((A, Bm, Cm, np.zeros((1, 1))), dt, "zoh")
        # y_k = C x_k with x_{k+1} = A x_k + B d_k: H(z) = C (zI - A)^-1 B, from rest.
        num = np.array([0.0, (cd @ bd).item(), (cd @ ad @ bd - np.trace(ad) * cd @ bd).item()])
        den = np.array([1.0, -np.trace(ad), np.linalg.det(ad)])
        h = lfilter(num, den, u @ m["b"])
        yh += np.outer(h, m["c"])
    return ((y - yh) / np.sqrt(r_d)).ravel()


t0 = time.perf_counter()
sol = least_squares(residual, x0, method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12)
t1 = time.perf_counter()
ident = json.load(open(ident_path))
acoss = {(p["mode"], p["parameter"]): (p["estimate"], p["sigma"]) for p in ident["parameters"]}
worst = 0.0
for v, key in zip(sol.x, layout):
    mid = model["modes"][key[0]]["id"]
    name = key[1] if key[1] in ("w2", "2zw") else f"{key[1]}{key[2] + 1}"
    est, sig = acoss[(mid, name)]
    worst = max(worst, abs(v - est) / sig)
print(json.dumps({"peer_seconds": t1 - t0, "nfev": int(sol.nfev), "njev": int(sol.njev) if sol.njev is not None else None,
                  "cost": float(sol.cost), "max_difference_in_acoss_sigma": worst, "n_params": len(x0), "samples": len(y)}))
