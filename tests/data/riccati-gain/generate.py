"""Reference gains for `ballast riccati`'s `gain` key: python-control's lqr (CARE) and dlqr (DARE)
on cases of tests/data/riccati (inputs A, B, Q, R, S read from the case files).

Run: /work/venv/bin/python tests/data/riccati-gain/generate.py  (writes gains.json beside it).
"""
import json
import pathlib

import control
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CASES = HERE.parent / "riccati"
NAMES = [
    "carex_1_1.json",
    "carex_2_2.json",
    "random_care_n4_m1_noS_s5000.json",
    "random_care_n6_m3_S_s7001.json",
    "random_care_n14_m7_S_s15001.json",
    "darex_1_1.json",
    "darex_1_2.json",
    "random_dare_n4_m1_S_s5011.json",
    "random_dare_n6_m3_noS_s7010.json",
    "random_dare_n14_m1_S_s15011.json",
]

out = {
    "generator": f"python-control {control.__version__} lqr/dlqr, numpy {np.__version__}",
    "cases": [],
}
for name in NAMES:
    c = json.loads((CASES / name).read_text())
    a, b, q, r = (np.array(c[k], dtype=float) for k in "ABQR")
    s = np.array(c["S"], dtype=float) if c.get("S") is not None else None
    args = (a, b, q, r) if s is None else (a, b, q, r, s)
    k, _, _ = (control.lqr if c["kind"] == "care" else control.dlqr)(*args)
    out["cases"].append({"case": name, "kind": c["kind"], "gain": np.asarray(k).tolist()})
(HERE / "gains.json").write_text(json.dumps(out, indent=1) + "\n")
print("wrote", len(out["cases"]), "gains")
