"""Peer of acoss's OCM model evaluation (analyses/src/ocm/model.rs + freq.rs), written
independently with scipy: the seed-001 pursuit task with the K/s plant at the printed
Table 1 frequency-match parameters (tau_n of the time match). Prints the closed-loop
covariance (to compare with acoss) and times one evaluation (covariance + the describing
function at the 10 input frequencies), single-threaded.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python3 tools/peers/ocm_peer.py [analyses/tests/data/ocm_peer.json]
"""
import time
import numpy as np
from scipy.linalg import solve_continuous_are, solve_continuous_lyapunov, expm

K = 1.0
tau, tau_n = 0.13, 0.09
q = np.array([2380.0, 377.0, 0.0, 0.0])
obs_db = np.array([-11.0, -10.0, -7.0, -10.0])
motor_db = -18.0
# chi = [theta_c, thetadot_c, theta, delta_p]
A = np.array([[0, 1, 0, 0], [-2.25, -3, 0, 0], [0, 0, 0, K], [0, 0, 0, 0]], float)
B = np.array([[0], [0], [0], [1.0]])
C = np.array([[1, 0, -1, 0], [0, 1, 0, -K], [1, 0, 0, 0], [0, 1, 0, 0]], float)
Wc = np.zeros((4, 4)); Wc[1, 1] = 13.5
n, u0 = 4, 3
omegas = [(round(0.25 * (17 / 0.25) ** (i / 9) / (2 * np.pi / 100)) * 2 * np.pi / 100) for i in range(10)]


def gains(g):
    Q = C.T @ np.diag(q) @ C
    P = solve_continuous_are(A, B, Q, np.array([[g]]))
    return (B.T @ P) / g


def solve_g():
    lg = 0.0
    prev = None
    for _ in range(200):
        L = gains(np.exp(lg))
        f = np.log(1.0 / L[0, u0]) - np.log(tau_n)
        if abs(f) < 1e-12:
            return np.exp(lg), L
        slope = 0.5
        if prev is not None and abs(lg - prev[0]) > 1e-14:
            s = (f - prev[1]) / (lg - prev[0])
            if s > 0.02:
                slope = min(s, 2.0)
        prev = (lg, f)
        lg += np.clip(-f / slope, -4, 4)
    raise RuntimeError("g")


def van_loan(F, Qc, t):
    m = F.shape[0]
    M = np.zeros((2 * m, 2 * m))
    M[:m, :m] = -F * t
    M[:m, m:] = Qc * t
    M[m:, m:] = F.T * t
    E = expm(M)
    phi = E[m:, m:].T
    return phi @ E[:m, m:]


def evaluate():
    g, L = solve_g()
    Gu = L[0, u0]
    Ae = A.copy(); Ae[u0, u0] = -Gu
    Be = np.zeros((n, 1)); Be[u0, 0] = Gu
    Gx = L.copy(); Gx[0, u0] = 0.0
    Lam = Gx / Gu
    Acl = Ae - Be @ Lam
    eAt = expm(Ae * tau)
    rho_y = 10 ** (obs_db / 10); rho_u = 10 ** (motor_db / 10)
    vy = rho_y * np.pi; vm = rho_u * np.pi
    alpha, last = 1.0, np.inf
    for it in range(2000):
        We = Wc.copy(); We[u0, u0] = Gu * vm * Gu
        Vy = np.diag(vy)
        S = solve_continuous_are(Ae.T, C.T, We, Vy)
        Kf = S @ C.T @ np.linalg.inv(Vy)
        Et = eAt @ S @ eAt.T + van_loan(Ae, We, tau)
        D = eAt @ Kf @ Vy @ Kf.T @ eAt.T
        Xh = solve_continuous_lyapunov(Acl, -D)
        X = Xh + Et
        ey = np.diag(C @ X @ C.T)
        nvy = rho_y * np.pi * ey
        nvm = rho_u * np.pi * (Lam @ Xh @ Lam.T)[0, 0]
        ch = max(np.max(np.abs(vy - nvy) / nvy), abs(vm - nvm) / nvm)
        if ch > 0.9 * last:
            alpha = max(alpha * 0.5, 0.02)
        last = ch
        vy = np.exp(np.log(vy) * (1 - alpha) + np.log(nvy) * alpha)
        vm = np.exp(np.log(vm) * (1 - alpha) + np.log(nvm) * alpha)
        if ch < 1e-13:
            break
    # Describing function at the input frequencies (same formula as acoss's freq.rs).
    I = np.eye(n)
    out = []
    for w in omegas:
        s = 1j * w
        d = np.exp(-s * tau)
        filt = s * I - Ae + Kf @ C
        Mu = eAt * d @ np.linalg.solve(filt, Be) + np.linalg.solve(s * I - Ae, (I - eAt * d) @ Be)
        H = -np.linalg.solve(np.eye(1) + Lam @ Mu, Lam @ (eAt * d) @ np.linalg.solve(filt, Kf))
        Nn = 1.0 / (tau_n * s + 1.0)
        Gy = C[:, 2:3] * (K / s) + C[:, 3:4]
        F = 1.0 - Nn * (H @ Gy)[0, 0]
        Tuy = Nn * H / F
        pc = np.linalg.solve(s * np.eye(2) - A[:2, :2], np.array([[0.0], [1.0]]))
        uw = (Tuy @ C[:, :2] @ pc)[0, 0]
        tuc = uw / pc[0, 0]
        tec = 1.0 - (K / s) * tuc
        out.append(tuc / tec)
    return X, out


X, y = evaluate()
np.set_printoptions(precision=6, suppress=True)
print("X =\n", X)
print("Y_eff =", [f"{abs(v):.6f}/{np.degrees(np.angle(v)):.3f}" for v in y])
t0 = time.perf_counter()
reps = 20
for _ in range(reps):
    evaluate()
print(f"one evaluation: {(time.perf_counter() - t0) / reps * 1e3:.2f} ms")

if __name__ == "__main__":
    import json, sys
    if len(sys.argv) > 1:
        json.dump({
            "source": "tools/peers/ocm_peer.py (scipy " + __import__("scipy").__version__ + ")",
            "task": "pursuit K/s, K = 1, tau = 0.13, tau_n = 0.09, q = [2380, 377, 0, 0], obs_db = [-11, -10, -7, -10], motor_db = -18",
            "x": X.tolist(),
            "omega": omegas,
            "y_eff_re": [v.real for v in y],
            "y_eff_im": [v.imag for v in y],
        }, open(sys.argv[1], "w"), indent=1)
