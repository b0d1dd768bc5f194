#!/usr/bin/env python3
"""Streams a recorded tracker CSV over UDP at its original timing, one row per datagram, in the
row layout ceac-tracker reads: index,time,x,y,z,qw,qx,qy,qz (docs/tracker-udp.md).

The input needs a header with `time` or `t` (s) and `qw,qx,qy,qz`; `x,y,z` and `index` are
optional. Labs can adapt this to forward their own tracker reader's output.

  deploy/tools/udp_pose_sender.py --host 127.0.0.1 --port 5005 deploy/data/trunk_demo.csv
  deploy/tools/udp_pose_sender.py --speed 0 ...      # as fast as possible
"""
import argparse, csv, socket, sys, time


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=5005)
    ap.add_argument("--speed", type=float, default=1.0, help="timing factor; 0 = as fast as possible")
    ap.add_argument("--loop", action="store_true")
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    if not rows:
        sys.exit(f"{a.csv}: no data rows")
    tkey = "time" if "time" in rows[0] else "t"
    for key in (tkey, "qw", "qx", "qy", "qz"):
        if key not in rows[0]:
            sys.exit(f"{a.csv}:1: missing column '{key}'")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    lap = 0
    # Each lap continues the recording's clock (as ceac-tracker's CSV source does): resending the
    # raw times would look like a tracker clock going backwards.
    span = float(rows[-1][tkey]) - float(rows[0][tkey]) + 0.01
    while True:
        t0 = float(rows[0][tkey])
        start = time.monotonic()
        for i, r in enumerate(rows):
            t = float(r[tkey]) - t0
            if a.speed > 0:
                delay = start + t / a.speed - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            index = r.get("index", str(i + lap * len(rows)))
            stamp = repr(float(r[tkey]) + lap * span) if lap else r[tkey]
            line = ",".join([index, stamp, r.get("x", "0"), r.get("y", "0"), r.get("z", "0"),
                             r["qw"], r["qx"], r["qy"], r["qz"]])
            sock.sendto(line.encode(), (a.host, a.port))
        if not a.loop:
            break
        lap += 1


if __name__ == "__main__":
    main()
