#!/usr/bin/env python3
"""Compares the CSV and JSON files of two `acoss reproduce` directories number by number.

    python3 tools/compare-recordings.py OLD_DIR NEW_DIR [--ignore KEY ...]

Every CSV cell and every JSON value is compared; the JSON members `timing` (the time an
analysis took) and `files` (the manifest: sizes and checksums of the .rrd/.png) are left
out, as are keys named with --ignore. Prints one line per file that differs, with its
largest relative difference and where, and exits 1 if any differs. Development tool
(the project itself does not need Python).
"""
import csv, io, json, math, os, sys

def rel(a, b):
    if a == b:
        return 0.0
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return 0.0
    return abs(a - b) / max(abs(a), abs(b), 1e-300)

def num(s):
    try:
        return float(s)
    except ValueError:
        return None

def cmp_json(a, b, path, out, ignore):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in ignore and path.count('.') == 0:
                continue
            if k not in a or k not in b:
                out.append((math.inf, f"{path}.{k}", "only in " + ("new" if k in b else "old")))
            else:
                cmp_json(a[k], b[k], f"{path}.{k}", out, ignore)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append((math.inf, path, f"length {len(a)} vs {len(b)}"))
        for i, (x, y) in enumerate(zip(a, b)):
            cmp_json(x, y, f"{path}[{i}]", out, ignore)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        r = rel(float(a), float(b))
        if r > 0:
            out.append((r, path, f"{a} vs {b}"))
    elif isinstance(a, str) and isinstance(b, str):
        if a != b:
            out.append((math.inf, path, "text differs"))
    elif a != b:
        out.append((math.inf, path, f"{a!r} vs {b!r}"))

def cmp_csv(a, b, out):
    ra, rb = list(csv.reader(io.StringIO(a))), list(csv.reader(io.StringIO(b)))
    if ra[:1] != rb[:1]:
        out.append((math.inf, "header", "differs"))
        return
    if len(ra) != len(rb):
        out.append((math.inf, "rows", f"{len(ra)} vs {len(rb)}"))
    header = ra[0] if ra else []
    for i, (x, y) in enumerate(zip(ra[1:], rb[1:]), 1):
        for j, (u, v) in enumerate(zip(x, y)):
            if u == v:
                continue
            fu, fv = num(u), num(v)
            name = header[j] if j < len(header) else str(j)
            if fu is None or fv is None:
                out.append((math.inf, f"row {i} {name}", f"{u!r} vs {v!r}"))
            else:
                out.append((rel(fu, fv), f"row {i} {name}", f"{u} vs {v}"))

def main():
    args = sys.argv[1:]
    ignore = {"timing", "files"}
    while "--ignore" in args:
        k = args.index("--ignore")
        ignore.add(args[k + 1])
        del args[k:k + 2]
    old, new = args
    names = sorted(set(os.listdir(old)) | set(os.listdir(new)))
    differ = 0
    for n in names:
        if not (n.endswith(".csv") or n.endswith(".json")):
            continue
        po, pn = os.path.join(old, n), os.path.join(new, n)
        if not os.path.exists(po) or not os.path.exists(pn):
            print(f"{n}: only in {'new' if os.path.exists(pn) else 'old'}")
            differ += 1
            continue
        out = []
        with open(po) as f: a = f.read()
        with open(pn) as f: b = f.read()
        if n.endswith(".json"):
            cmp_json(json.loads(a), json.loads(b), "", out, ignore)
        elif a != b:
            cmp_csv(a, b, out)
        if out:
            differ += 1
            out.sort(key=lambda t: -t[0])
            worst = out[0]
            print(f"{n}: {len(out)} values differ, largest {worst[0]:.3g} at {worst[1]} ({worst[2]})")
    print(f"{differ} files differ")
    sys.exit(1 if differ else 0)

main()
