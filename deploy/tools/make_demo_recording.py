#!/usr/bin/env python3
"""Writes the bundled demo trunk recording (deploy/data/trunk_demo.csv): a tracker on the back,
OpenVR axes (+y up, -z forward), 60 Hz, the row layout of the lab's reader plus a header:
t,x,y,z,qw,qx,qy,qz. Upright, then forward lean-and-hold (elbow extends), slow drift (below the
no-effect speed: nothing), a lean back (flexes), sway throughout. Deterministic."""
import math, random, sys

random.seed(7)
rate = 60.0
rows = ["t,x,y,z,qw,qx,qy,qz"]
def flexion(t):
    f = 0.0
    if 3 <= t < 5: f = 12.0 * (t - 3) / 2
    elif 5 <= t < 12: f = 12.0
    elif 12 <= t < 22: f = 12.0 + 0.8 * (t - 12)     # 0.8 deg/s < 2*pi*0.1*2 = 1.26 deg/s
    elif 22 <= t < 24: f = 20.0 - 14.0 * (t - 22) / 2
    elif t >= 24: f = 6.0
    return f + 0.6 * math.sin(2 * math.pi * 0.3 * t) + random.gauss(0, 0.05)
for i in range(int(32 * rate)):
    t = i / rate
    a = math.radians(flexion(t)) / 2
    # rotation about the mediolateral axis (-x): forward flexion; tracker mounted with a 10 deg yaw
    qf = (math.cos(a), -math.sin(a), 0.0, 0.0)
    b = math.radians(10) / 2
    qm = (math.cos(b), 0.0, math.sin(b), 0.0)
    w1, x1, y1, z1 = qf; w2, x2, y2, z2 = qm
    q = (w1*w2 - x1*x2 - y1*y2 - z1*z2, w1*x2 + x1*w2 + y1*z2 - z1*y2,
         w1*y2 - x1*z2 + y1*w2 + z1*x2, w1*z2 + x1*y2 - y1*x2 + z1*w2)
    rows.append("%.4f,%.5f,%.5f,%.5f,%.8f,%.8f,%.8f,%.8f" % (t, 0.0, 1.35, 0.1, *q))
open(sys.argv[1] if len(sys.argv) > 1 else "deploy/data/trunk_demo.csv", "w").write("\n".join(rows) + "\n")
