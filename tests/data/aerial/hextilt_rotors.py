"""Writes tests/data/aerial/hextilt_flying_arm_5.toml: the rotor list of example-robot-data's
hextilt_flying_arm_5 from its published platform file, eagle-mpc yaml/hextilt/platform/hextilt.yaml
(PepMS/eagle-mpc, commit 7b174940847dcc1e5ba5360b8b349ceb9fdb2da1), numbers copied below.
Thrust axis = z axis of the rotor frame = R(quaternion) e3. Run with any Python 3."""
import math
import os

# (translation in hextilt__base_link [m], orientation quaternion x, y, z, w, spin_direction)
ROTORS = [
    ([0.3907966465836527, 0.0299377136375720, -0.0427554860579147],
     [0.2995615231515963, 0.0831219092134935, 0.0262082373043233, 0.9500877698156101], -1),
    ([0.2213251438331876, 0.3234709668364263, -0.0427554860579147],
     [-0.3009888436523893, -0.0777950765858490, 0.4523468856138499, 0.8359042631373822], 1),
    ([-0.2213251438331875, 0.3234709668364264, -0.0427554860579147],
     [0.0777950765858490, 0.3009888436523893, 0.8359042631373822, 0.4523468856138501], -1),
    ([-0.3907966465836527, 0.0299377136375721, -0.0427554860579147],
     [-0.0831219092134935, -0.2995615231515963, 0.9500877698156101, 0.0262082373043234], 1),
    ([-0.1694715027504653, -0.3534086804739983, -0.0427554860579147],
     [-0.2217664465657472, 0.2178669344388960, 0.8096960258330590, -0.4977408842017598], -1),
    ([0.1694715027504649, -0.3534086804739985, -0.0427554860579147],
     [-0.2178669344388958, 0.2217664465657473, -0.4977408842017603, 0.8096960258330587], 1),
]
CF, CM = 8.54858e-06, 1.3677728e-7     # platform cf, cm
W_MIN, W_MAX = 100.0, 1100.0           # min_thrust 0.0854858 N, max_thrust 10.3437818 N


def axis(q):
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)]


HEAD = '''# example-robot-data's hextilt_flying_arm_5 (tests/data/dynamics-floating/hextilt_flying_arm_5.urdf,
# e-r-d 6.0.0 robots/hextilt_description, upstream PepMS/hidro_robots, BSD-2-Clause) as a multibody
# vehicle. Written by hextilt_rotors.py from the published platform of the same authors, eagle-mpc
# yaml/hextilt/platform/hextilt.yaml: per rotor a translation and an orientation quaternion in
# hextilt__base_link; thrust axis = the rotor frame's z axis; cf = 8.54858e-6 N s^2/rad^2,
# cm = 1.3677728e-7 N m s^2/rad^2; thrust band [0.0854858, 10.3437818] N = [100, 1100] rad/s.
# eagle-mpc's spin_direction s multiplies +cm omega^2 z: s = +1 is "cw" here.
name = "hextilt_flying_arm_5 (example-robot-data; rotors from eagle-mpc)"
urdf = "../dynamics-floating/hextilt_flying_arm_5.urdf"
gravity = 9.81
'''

if __name__ == "__main__":
    out = [HEAD]
    for i, (p, q, s) in enumerate(ROTORS):
        a = axis(q)
        out.append(f'''
[[rotor]]                       # rotor {i + 1}, quaternion (x, y, z, w) = {q}
position = [{p[0]!r}, {p[1]!r}, {p[2]!r}]
axis = [{a[0]!r}, {a[1]!r}, {a[2]!r}]
spin = "{'cw' if s > 0 else 'ccw'}"
lift_k = {CF!r}
drag_k = {CM!r}
omega_min = {W_MIN!r}
omega_max = {W_MAX!r}
''')
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "hextilt_flying_arm_5.toml"), "w") as fh:
        fh.write("".join(out))
