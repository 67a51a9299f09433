#!/usr/bin/env python3
"""SDRE vs LQR `ballast run` of two builds, interleaved (issue 13's wall_s ratio and the
process CPU time, user + sys, of the whole run). 3 rounds of: before sdre, before lqr,
after sdre, after lqr; min of each.
Usage: python3 docs/performance/run_cpu_ratio.py BIN_BEFORE BIN_AFTER SCENARIO...
"""
import json, subprocess, sys, resource, os
bins = {"before": sys.argv[1], "after": sys.argv[2]}
scs = sys.argv[3:]
def run(b, sc, kind):
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([b, "run", sc, "--json", "--no-figures", "--out", "/tmp/cpu-ratio",
                          "--set", f"controller.kind={kind}"], capture_output=True, text=True).stdout
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    d = json.loads(out)
    return d["wall_s"], (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), d
for sc in scs:
    res = {}
    for rnd in range(3):
        for v, b in bins.items():
            for k in ("sdre", "lqr"):
                w, c, d = run(b, sc, k)
                res.setdefault((v, k), []).append((w, c, d))
    for v in bins:
        s = res[(v, "sdre")]; l = res[(v, "lqr")]
        ws, wl = min(x[0] for x in s), min(x[0] for x in l)
        cs, cl = min(x[1] for x in s), min(x[1] for x in l)
        d = s[0][2]
        print(json.dumps({"scenario": os.path.basename(sc), "build": v, "steps": d["control_steps"],
            "sdre_wall_min": round(ws, 3), "lqr_wall_min": round(wl, 3), "wall_ratio": round(ws / wl, 2),
            "sdre_cpu_min": round(cs, 3), "lqr_cpu_min": round(cl, 3), "cpu_ratio": round(cs / cl, 2),
            "step_us_wall": round((ws - wl) / d["control_steps"] * 1e6, 1),
            "cold": d["riccati_cold_steps"], "warm": d["riccati_warm_steps"]}))
