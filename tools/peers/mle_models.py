"""Writes the models of the identification benchmark (analyses/benches/mle.rs) as model
files: the first 10 modes of acoss2-advanced in frequency order with rate sensors
(truth10.toml) and the benchmark's start (start10.toml: w 0.2 % off alternating,
zeta +10 %, b -5 %, c +5 %).

    python3 tools/peers/mle_models.py assets/models/acoss2-advanced.toml OUTDIR
"""
import sys
import tomllib

src, out = sys.argv[1:3]
m = tomllib.load(open(src, "rb"))
modes = sorted(m["modes"], key=lambda x: x["omega_rad_per_s"])[:10]


def write(path, modes, perturb):
    lines = ['schema = "acoss-modal-model/1"', f'name = "{m["name"]}-10"', f'title = "first 10 modes of {m["name"]}"',
             f'ilas = {"true" if m["ilas"] else "false"}', "[provenance]", f'document = "{m["provenance"]["document"]}"',
             f'seed = "{m["provenance"]["seed"]}"']
    for c in m["inputs"]:
        lines += ["[[inputs]]", f'name = "{c["name"]}"', f'unit = "{c["unit"]}"']
    for c in m["outputs"]:
        lines += ["[[outputs]]", f'name = "{c["name"]}"', f'unit = "{c["unit"]}"', 'kind = "rate"']
    for k, x in enumerate(modes):
        s = 1 if k % 2 == 0 else -1
        w, z, b, c = x["omega_rad_per_s"], x["zeta"], list(x["b"]), list(x["c"])
        if perturb:
            w *= 1 + s * 0.002
            z *= 1.1
            b = [v * 0.95 for v in b]
            c = [v * 1.05 for v in c]
        lines += ["[[modes]]", f'id = {x["id"]}', f"omega_rad_per_s = {w!r}", f"zeta = {z!r}",
                  "b = [" + ", ".join(repr(v) for v in b) + "]", "c = [" + ", ".join(repr(v) for v in c) + "]"]
    open(path, "w").write("\n".join(lines) + "\n")


write(f"{out}/truth10.toml", modes, False)
write(f"{out}/start10.toml", modes, True)
