"""Scenario files for arms that are not in the repo (issue 13: "also checked on arms not in the
repo"): example-robot-data's URDFs from the venv, at issue 13's multi-scale weights
Q = diag(10 I, 0.01 I), R = I, 1 ms hold, RK4, 5 s, start at mid-range, target ±0.3 rad (clipped
to 40 % of the range) on alternate joints. Writes OUT/<arm>.toml (default /tmp/erd-arms).

Usage: /work/venv/bin/python docs/performance/scenarios/erd_arms.py [OUT]
then:  for f in /tmp/erd-arms/*.toml; do sh docs/performance/run_step.sh target/release/ballast $f 3; done
"""
import math
import os
import sys
import xml.etree.ElementTree as ET


ROBOTS = os.path.join(sys.prefix, "lib", f"python{sys.version_info.major}.{sys.version_info.minor}",
                      "site-packages", "cmeel.prefix", "share", "example-robot-data", "robots")
ARMS = {
    "kinova": "kinova_description/robots/kinova.urdf",
    "talos_left_arm": "talos_data/robots/talos_left_arm.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
}

out = sys.argv[1] if len(sys.argv) > 1 else "/tmp/erd-arms"
os.makedirs(out, exist_ok=True)
for name, rel in ARMS.items():
    path = os.path.join(ROBOTS, rel)
    joints = [j for j in ET.parse(path).getroot().findall("joint")
              if j.get("type") in ("revolute", "continuous", "prismatic") and j.find("mimic") is None]
    q0, qd = [], []
    for i, j in enumerate(joints):
        lo, hi = -math.pi, math.pi
        lim = j.find("limit")
        if lim is not None and j.get("type") != "continuous":
            lo, hi = float(lim.get("lower", lo)), float(lim.get("upper", hi))
        mid = 0.5 * (lo + hi) if hi - lo < 2 * math.pi else 0.0
        step = min(0.3, 0.4 * (hi - lo))
        q0.append(round(mid, 4))
        qd.append(round(mid + (step if i % 2 == 0 else -step), 4))
    k = len(joints)
    with open(os.path.join(out, f"{name}.toml"), "w") as f:
        f.write(f"""[plant]
urdf = "{path}"
[controller]
kind = "sdre"
gravity_compensation = true
Q = {[10] * k + [0.01] * k}
R = {[1] * k}
input_limits = "urdf"
[initial]
q = {q0}
[target]
q = {qd}
[sim]
duration = 5.0
integrator = "rk4"
step = 0.001
control_period = 0.001
""")
    print(name, k, "joints ->", os.path.join(out, f"{name}.toml"))
