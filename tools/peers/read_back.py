"""Do the peer readers read what acoss writes? (issue 13: a documented check)

    ACOSS_PEER_CHECK_DIR=/tmp/peer cargo test -p acoss-analyses --test formats_import \
        -- --ignored write_peer_check_files
    python3 tools/peers/read_back.py /tmp/peer

reads acoss.uff (15, 82, 55, 58) with pyuff, acoss.op4 (ASCII) with pyyeti.nastran.op4
and acoss.mat with scipy.io.loadmat, and compares with expected.json: 15 coordinates and
55 shapes to 5e-6 relative (E13.5: six significant digits, the format's own precision),
58 ordinates to 1e-12 (E20.12: 13 digits), OP4 to 1e-15 (E24.16) and MAT exactly.

Last run (2026-12-15, pyuff 2.5.8, pyyeti 1.4.7, scipy 1.17.1), all ok: 15 coordinates
0, 82 nodes 0, 55 shape 4.1e-7, 55 frequency 0, 58 ordinates 5.0e-14, 58 increment 0,
OP4 ASCII 0, MAT 0 (max relative differences).
"""
import json
import sys

import numpy as np
import pyuff
import scipy.io
from pyyeti.nastran import op4

d = sys.argv[1]
e = json.load(open(f"{d}/expected.json"))
sets = pyuff.UFF(f"{d}/acoss.uff").read_sets()
types = [s["type"] for s in sets]
assert types == [15, 82, 55, 58], types


def check(name, got, want, tol):
    got, want = np.asarray(got, float).ravel(), np.asarray(want, float).ravel()
    err = np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-300 + np.abs(want).max()))
    print(f"{name:28s} max rel {err:.2e} (tol {tol:.0e}) {'ok' if err <= tol else 'FAIL'}")
    assert err <= tol, name


s15 = sets[0]
check("uff 15 coordinates", np.c_[s15["x"], s15["y"], s15["z"]], e["nodes_xyz"], 5e-6)
check("uff 82 nodes", sets[1]["nodes"][: len(e["trace"])], e["trace"], 0)
s55 = sets[2]
check("uff 55 shape", np.c_[s55["r1"], s55["r2"], s55["r3"]], e["shape"], 5e-6)
check("uff 55 frequency", [s55["freq"]], [e["freq_hz"]], 5e-6)
s58 = sets[3]
check("uff 58 ordinates", s58["data"], e["record"], 1e-12)
check("uff 58 increment", [s58["abscissa_inc"]], [e["dt_s"]], 1e-12)
m = op4.read(f"{d}/acoss.op4")
a = np.asarray(m["a23"][0] if isinstance(m["a23"], tuple) else m["a23"])
check("op4 ascii a23", a.ravel(order="F"), e["matrix_col_major"], 1e-15)
mm = scipy.io.loadmat(f"{d}/acoss.mat")["A"]
check("mat A", mm.ravel(order="F"), e["matrix_col_major"], 0)
print("all read back")
