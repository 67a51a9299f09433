#!/bin/sh
# Real-run step of issue 13: (wall_s of the SDRE run - wall_s of the same run under LQR) /
# control_steps, from `ballast run --json`, the two runs interleaved ROUNDS times (min of each).
# Usage: sh docs/performance/run_step.sh BIN SCENARIO [ROUNDS] [extra --set args...]
BIN=$1; SC=$2; ROUNDS=${3:-3}; shift 3 2>/dev/null || shift $#
python3 - "$BIN" "$SC" "$ROUNDS" "$@" <<'PY'
import json, subprocess, sys
bin_, sc, rounds, extra = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
def run(kind):
    cmd = [bin_, "run", sc, "--json", "--no-figures", "--out", "/tmp/ballast-run-step",
           "--set", f"controller.kind={kind}"] + extra
    return json.loads(subprocess.run(cmd, capture_output=True, text=True).stdout)
sd, lq = [], []
for _ in range(rounds):
    sd.append(run("sdre")); lq.append(run("lqr"))
s = min(sd, key=lambda d: d["wall_s"]); l = min(lq, key=lambda d: d["wall_s"])
steps = s["control_steps"]
print(json.dumps({
    "scenario": s["scenario"], "control_steps": steps,
    "sdre_wall_s": [round(d["wall_s"], 3) for d in sd], "lqr_wall_s": [round(d["wall_s"], 3) for d in lq],
    "real_run_step_us": round((s["wall_s"] - l["wall_s"]) / steps * 1e6, 1),
    "wall_ratio_sdre_lqr": round(s["wall_s"] / l["wall_s"], 2),
    "riccati_warm_steps": s["riccati_warm_steps"], "riccati_cold_steps": s["riccati_cold_steps"],
    "failure": s["failure"], "lqr_failure": l["failure"]}))
PY
