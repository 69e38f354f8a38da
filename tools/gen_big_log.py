#!/usr/bin/env python3
"""Writes the big touch log of issue 16 and the README's performance table.

One stylus, 24 orientations (tilts of 20, 30 and 40 degrees from "tool down" at 8 turns
about the base z axis, each spun about the tool axis) x 5 touches (a pole and a ring at 45 degrees), repeated, with
Gaussian flange noise: 1,000,080 rows in 200,016 groups by default. The truth (TCP and
sphere) is written as `# truth:` lines, so `tcpcal calibrate` can be checked against it.
Python's standard library only; deterministic for a given --seed.

    python3 tools/gen_big_log.py --rows 1000080 --out /tmp/big.csv
    time target/release/tcpcal calibrate /tmp/big.csv > /dev/null
"""

import argparse
import math
import random
import sys

TCP_MM = (-1.870, -0.023, 389.313)
CENTER_MM = (245.1135, 907.839, 284.0553)
SPHERE_RADIUS_MM = 12.5
BALL_RADIUS_MM = 1.0
TOUCHES = 5
RING_POLAR_DEG = 45.0


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(r, v):
    return [sum(r[i][k] * v[k] for k in range(3)) for i in range(3)]


def rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def rot_y(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def abc_deg(r):
    """KUKA A, B, C (R = Rz(A)·Ry(B)·Rx(C)) in degrees."""
    b = math.asin(max(-1.0, min(1.0, -r[2][0])))
    a = math.atan2(r[1][0], r[0][0])
    c = math.atan2(r[2][1], r[2][2])
    return [math.degrees(x) for x in (a, b, c)]


def orientations():
    """24 flange orientations: tool down, tilted by 20/30/40 deg, at 8 turns, each also
    spun about the tool axis (so that the pose design is well conditioned)."""
    down = rot_x(math.pi)
    out = []
    for ring, tilt_deg in enumerate((20.0, 30.0, 40.0)):
        for k in range(8):
            turn = 2 * math.pi * k / 8 + ring * math.pi / 8
            tilt = rot_y(math.radians(tilt_deg))
            spin = rot_z(math.pi * (k + ring) / 3)
            out.append(matmul(rot_z(turn), matmul(tilt, matmul(down, spin))))
    return out


def normals(pole):
    """The pole and a ring of TOUCHES - 1 directions at RING_POLAR_DEG around it."""
    helper = (1.0, 0.0, 0.0) if abs(pole[0]) < 0.9 else (0.0, 1.0, 0.0)
    e1 = cross(pole, helper)
    n1 = math.sqrt(sum(x * x for x in e1))
    e1 = [x / n1 for x in e1]
    e2 = cross(pole, e1)
    polar = math.radians(RING_POLAR_DEG)
    out = [list(pole)]
    for i in range(TOUCHES - 1):
        az = 2 * math.pi * i / (TOUCHES - 1)
        v = [
            pole[j] * math.cos(polar)
            + (e1[j] * math.cos(az) + e2[j] * math.sin(az)) * math.sin(polar)
            for j in range(3)
        ]
        n = math.sqrt(sum(x * x for x in v))
        out.append([x / n for x in v])
    return out


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=int, default=1_000_080, help="rows to write (a multiple of 5)")
    p.add_argument("--sigma-mm", type=float, default=0.005, help="flange noise per axis, mm")
    p.add_argument("--seed", type=int, default=16)
    p.add_argument("--out", default="-", help="output file (default: stdout)")
    a = p.parse_args()
    if a.rows % TOUCHES:
        sys.exit(f"--rows must be a multiple of {TOUCHES}")
    rng = random.Random(a.seed)
    rho = SPHERE_RADIUS_MM + BALL_RADIUS_MM
    # Per orientation: the noise-free flange positions of its 5 touches and its A, B, C.
    groups = []
    for r in orientations():
        axis = apply(r, [0.0, 0.0, 1.0])  # the stylus points along flange z
        pole = [-x for x in axis]
        rt = apply(r, TCP_MM)
        flanges = [[CENTER_MM[j] + n[j] * rho - rt[j] for j in range(3)] for n in normals(pole)]
        groups.append((flanges, "%.9f,%.9f,%.9f" % tuple(abc_deg(r))))
    out = sys.stdout if a.out == "-" else open(a.out, "w", newline="\n")
    out.write("# issue 16's big log: tools/gen_big_log.py --rows %d --sigma-mm %g --seed %d\n"
              % (a.rows, a.sigma_mm, a.seed))
    out.write("# sphere_radius_mm=%g, ball_radius_mm=%g\n" % (SPHERE_RADIUS_MM, BALL_RADIUS_MM))
    out.write("# truth: stylus=main tcp_mm=%g,%g,%g\n" % TCP_MM)
    out.write("# truth: sphere_center_mm=%g,%g,%g\n" % CENTER_MM)
    out.write("stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n")
    g = 0
    written = 0
    while written < a.rows:
        flanges, abc = groups[g % len(groups)]
        g += 1
        lines = []
        for f in flanges:
            x, y, z = (f[j] + rng.gauss(0.0, a.sigma_mm) for j in range(3))
            lines.append("main,%d,sphere,%.6f,%.6f,%.6f,%s\n" % (g, x, y, z, abc))
        out.writelines(lines)
        written += TOUCHES
    if out is not sys.stdout:
        out.close()


if __name__ == "__main__":
    main()
