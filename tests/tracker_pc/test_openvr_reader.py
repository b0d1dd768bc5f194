"""deploy/tracker-pc/ceac_openvr_reader.py against the fake OpenVR bindings (fake_openvr/):
the matrix -> row conversion, ceac-sim's framing, invalid poses, sequence numbers, device
selection, following the tracker's serial across slots, init retries, UDP sending and the ways
out (quit, Ctrl-C, SIGTERM).

  python3 -m unittest discover -s tests/tracker_pc -v       (ctest: test_tracker_pc_reader_py)
"""
import ctypes
import ctypes.util
import json
import logging
import math
import os
import random
import re
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import unittest
from unittest import mock

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
FAKE = os.path.join(HERE, "fake_openvr")
READER_DIR = os.path.join(ROOT, "deploy", "tracker-pc")
READER = os.path.join(READER_DIR, "ceac_openvr_reader.py")
sys.path[:0] = [FAKE, READER_DIR]

import ceac_openvr_reader as reader  # noqa: E402
import openvr  # noqa: E402  (the fake)

assert os.path.dirname(os.path.dirname(openvr.__file__)) == FAKE, openvr.__file__

S = math.sqrt(0.5)
LOG = "ceac-openvr-reader"


def rot(axis, deg, t=(0.0, 0.0, 0.0)):
    """The 3x4 OpenVR matrix of a rotation about a unit axis (Rodrigues), translated by t."""
    a = math.radians(deg)
    x, y, z = axis
    c, s, C = math.cos(a), math.sin(a), 1 - math.cos(a)
    r = [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
         [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
         [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]
    return [r[i] + [t[i]] for i in range(3)]


def quat_to_matrix(w, x, y, z):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def pose(m, valid=True, result=openvr.TrackingResult_Running_OK, connected=True):
    return {"m": m, "valid": valid, "result": result, "connected": connected}


DEVICES = [
    {"index": 0, "class": openvr.TrackedDeviceClass_HMD, "serial": "NULL-HMD", "model": "Null"},
    {"index": 1, "class": openvr.TrackedDeviceClass_Controller, "serial": "CTRL-1",
     "model": "Controller"},
    {"index": 4, "class": openvr.TrackedDeviceClass_GenericTracker, "serial": "VUT-A",
     "model": "VIVE Ultimate Tracker"},
    {"index": 5, "class": openvr.TrackedDeviceClass_GenericTracker, "serial": "VUT-B",
     "model": "VIVE Ultimate Tracker"},
]


class Clock:
    """A fake clock: each call advances by `step` seconds."""

    def __init__(self, start=1000.0, step=1.0 / 90):
        self.t, self.step = start, step

    def __call__(self):
        self.t += self.step
        return self.t


class Conversion(unittest.TestCase):
    def assertQuat(self, m, expected, places=9):
        p = reader.matrix_to_pose(m)
        for got, want in zip(p[3:], expected):
            self.assertAlmostEqual(got, want, places=places, msg="%s vs %s" % (p[3:], expected))

    def test_identity_and_translation_bytes(self):
        m = rot((0, 1, 0), 0, t=(0.1, 1.2, -0.3))
        self.assertEqual(
            reader.format_row(7, 1234.5, reader.matrix_to_pose(m)),
            b"7,1234.500000,0.100000,1.200000,-0.300000,1.000000000,0.000000000,0.000000000,"
            b"0.000000000\n")

    def test_quarter_turns_about_each_axis(self):
        self.assertQuat(rot((1, 0, 0), 90), (S, S, 0, 0))
        self.assertQuat(rot((0, 1, 0), 90), (S, 0, S, 0))
        self.assertQuat(rot((0, 0, 1), 90), (S, 0, 0, S))
        self.assertQuat(rot((0, 1, 0), -90), (S, 0, -S, 0))
        # The exact row for a quarter turn about +y (heading 90 deg to the left).
        row = reader.format_row(0, 0.0, reader.matrix_to_pose(
            [[0, 0, 1, 0], [0, 1, 0, 1.4], [-1, 0, 0, 0]]))
        self.assertEqual(row, b"0,0.000000,0.000000,1.400000,0.000000,0.707106781,0.000000000,"
                              b"0.707106781,0.000000000\n")

    def test_half_turns_take_the_other_branches(self):
        # trace = -1: w = 0, the largest of x, y, z comes from the diagonal.
        self.assertQuat(rot((1, 0, 0), 180), (0, 1, 0, 0))
        self.assertQuat(rot((0, 1, 0), 180), (0, 0, 1, 0))
        self.assertQuat(rot((0, 0, 1), 180), (0, 0, 0, 1))

    def test_random_rotations_round_trip_with_w_non_negative(self):
        rng = random.Random(17)
        for _ in range(2000):
            q = [rng.gauss(0, 1) for _ in range(4)]
            n = math.sqrt(sum(v * v for v in q))
            q = [v / n for v in q]
            r = quat_to_matrix(*q)
            m = [r[i] + [rng.uniform(-3, 3)] for i in range(3)]
            p = reader.matrix_to_pose(m)
            self.assertGreaterEqual(p[3], 0.0)
            sign = 1.0 if q[0] >= 0 else -1.0
            for got, want in zip(p[3:], q):
                self.assertAlmostEqual(got, sign * want, places=9)
            self.assertEqual(p[:3], (m[0][3], m[1][3], m[2][3]))

    def test_a_float32_matrix_gives_a_unit_quaternion(self):
        # OpenVR's matrix is float: a rotation rounded to 24 bits is not quite orthonormal.
        f32 = lambda v: struct.unpack("f", struct.pack("f", v))[0]  # noqa: E731
        m = [[f32(v) for v in row] for row in rot((0.36, 0.48, 0.8), 37.0)]
        p = reader.matrix_to_pose(m)
        self.assertAlmostEqual(sum(v * v for v in p[3:]), 1.0, places=12)

    def test_a_forward_lean_tilts_the_up_axis_to_minus_z(self):
        # Axis mapping (docs/tracker-pc.md): the row is OpenVR's standing universe, +y up,
        # -z forward. A tracker pitched 10 deg forward (about -x) sends q = (cos 5, -sin 5, 0, 0),
        # which rotates the tracker's up (+y) towards -z: what ceac-tracker reads as phi = +10.
        p = reader.matrix_to_pose(rot((1, 0, 0), -10))
        h = math.radians(5)
        for got, want in zip(p[3:], (math.cos(h), -math.sin(h), 0, 0)):
            self.assertAlmostEqual(got, want, places=9)
        up = quat_to_matrix(*p[3:])
        self.assertLess(up[2][1], 0.0)  # the image of +y has a negative z: forward


class SimFraming(unittest.TestCase):
    def test_the_format_is_ceac_sims(self):
        with open(os.path.join(ROOT, "services", "sim", "main.cpp")) as f:
            src = f.read()
        found = re.search(r'snprintf\(row, sizeof row, "([^"]+)"', src)
        self.assertIsNotNone(found, "ceac-sim's row format not found in services/sim/main.cpp")
        self.assertEqual(found.group(1).replace("%llu", "%d").replace("\\n", "\n"),
                         reader.ROW_FORMAT)

    @unittest.skipUnless(ctypes.util.find_library("c"), "no C library to compare with")
    def test_bytes_equal_c_snprintf_for_the_same_pose(self):
        libc = ctypes.CDLL(ctypes.util.find_library("c"))
        fmt = reader.ROW_FORMAT.replace("%d", "%llu").encode()
        rng = random.Random(5)
        cases = [(0, 0.0, (0.0, -0.0, 1e-7, 0.5, 0.5, -0.5, 0.5)),
                 (2 ** 40, 123456.7890125, (-0.0000005, 0.0000015, 2.5e-7, 1.0, 0.0, 0.0, 0.0))]
        for i in range(500):
            cases.append((i, rng.uniform(0, 1e6),
                          tuple(rng.uniform(-5, 5) for _ in range(3)) +
                          tuple(rng.uniform(-1, 1) for _ in range(4))))
        for index, t, p in cases:
            buf = ctypes.create_string_buffer(256)
            n = libc.snprintf(buf, 256, fmt, ctypes.c_ulonglong(index), ctypes.c_double(t),
                              *[ctypes.c_double(v) for v in p])
            self.assertEqual(reader.format_row(index, t, p), buf.raw[:n])


class Streaming(unittest.TestCase):
    def setUp(self):
        self.rows = []

    def streamer(self, frames, device=4, clock=None):
        openvr.configure({"devices": DEVICES, "frames": [{str(device): f} for f in frames]})
        system = openvr.init(openvr.VRApplication_Background)
        return reader.Streamer(openvr, system, device, self.rows.append, clock=clock or Clock())

    def test_invalid_poses_are_never_sent_and_logged_once_per_change(self):
        up = rot((0, 1, 0), 0, t=(0, 1.2, 0))
        far = rot((0, 1, 0), 0, t=(5, 5, 5))  # what an invalid pose holds: never sent
        frames = ([pose(up)] * 3 +
                  [pose(far, valid=False)] * 4 +
                  [pose(far, result=openvr.TrackingResult_Running_OutOfRange)] * 4 +
                  [pose(far, result=openvr.TrackingResult_Fallback_RotationOnly)] * 2 +
                  [pose(far, result=openvr.TrackingResult_Calibrating_InProgress)] * 2 +
                  [pose(far, connected=False, valid=False)] * 5 +
                  [pose(up)] * 3)
        s = self.streamer(frames)
        with self.assertLogs(LOG, level="INFO") as logs:
            sent = [s.step() for _ in frames]
        self.assertEqual(sum(r is not None for r in sent), 6)
        self.assertEqual(len(self.rows), 6)
        for row in self.rows:
            self.assertTrue(row.split(b",")[2:5] == [b"0.000000", b"1.200000", b"0.000000"], row)
        self.assertEqual(s.skipped, {"pose not valid": 4, "tracking Running_OutOfRange": 4,
                                     "tracking Fallback_RotationOnly": 2,
                                     "tracking Calibrating_InProgress": 2, "disconnected": 5})
        # One record per change of state (ok, 5 problems, ok), not one per frame.
        self.assertEqual(len(logs.records), 7, [r.getMessage() for r in logs.records])
        self.assertEqual(sum(r.levelno == logging.WARNING for r in logs.records), 5)

    def test_indices_count_sent_rows_and_times_increase(self):
        up = rot((0, 1, 0), 0)
        frames = [pose(up)] * 5 + [pose(up, valid=False)] * 3 + [pose(up)] * 5
        s = self.streamer(frames, clock=Clock(start=50.0, step=0.011))
        with self.assertLogs(LOG, level="INFO"):
            for _ in frames:
                s.step()
        fields = [row.decode().split(",") for row in self.rows]
        self.assertEqual([int(f[0]) for f in fields], list(range(10)))
        times = [float(f[1]) for f in fields]
        self.assertTrue(all(b > a for a, b in zip(times, times[1:])), times)
        # The invalid stretch is a gap in time, not in the indices.
        self.assertAlmostEqual(times[5] - times[4], 4 * 0.011, places=5)
        self.assertEqual(s.next_index, 10)

    def test_the_standing_universe_is_asked_for_the_pose_of_now(self):
        s = self.streamer([pose(rot((0, 1, 0), 0))])
        s.step()
        self.assertIn(("pose", openvr.TrackingUniverseStanding, 0.0), openvr.calls)

    def test_a_send_error_is_counted_and_the_index_not_used(self):
        s = self.streamer([pose(rot((0, 1, 0), 0))] * 4)
        fail = [True, True, False, False]

        def emit(row):
            if fail.pop(0):
                raise OSError(101, "Network is unreachable")
            self.rows.append(row)

        s.emit = emit
        with self.assertLogs(LOG, level="INFO") as logs:
            for _ in range(4):
                s.step()
        self.assertEqual(sum(r.levelno == logging.WARNING for r in logs.records), 1)
        self.assertEqual(s.send_errors, 2)
        self.assertEqual([r.split(b",")[0] for r in self.rows], [b"0", b"1"])


GT = openvr.TrackedDeviceClass_GenericTracker
A_AT = rot((0, 1, 0), 0, t=(0.0, 1.2, 0.0))  # the followed tracker's pose, wherever it is
OTHER_AT = rot((0, 1, 0), 0, t=(2.0, 2.0, 2.0))  # any other device's: must never be sent


def tracker(index, serial):
    return {"index": index, "class": GT, "serial": serial, "model": "VIVE Ultimate Tracker"}


class Reconnect(unittest.TestCase):
    """The tracker re-paired or its driver restarted: SteamVR may give it another slot and its
    old slot to another device. Followed by serial, never by slot."""

    def setUp(self):
        self.rows = []

    def streamer(self, frames, step=0.125):
        # 0.125 s polls (exact in binary) and the default 0.5 s rescan: one scan every 4 polls.
        openvr.configure({"devices": DEVICES, "frames": frames})
        system = openvr.init(openvr.VRApplication_Background)
        return reader.Streamer(openvr, system, 4, self.rows.append,
                               clock=Clock(start=100.0, step=step))

    def assertOnlyOurs(self, rows):
        for row in rows:
            self.assertEqual(row.split(b",")[2:5], [b"0.000000", b"1.200000", b"0.000000"], row)

    def test_follows_the_serial_to_another_slot_never_sending_the_old_slots_device(self):
        others = {"5": pose(OTHER_AT)}  # VUT-B, connected throughout: not ours either
        moved = [tracker(i, s) for i, s in ((4, "VUT-C"), (5, "VUT-B"))] + DEVICES[:2]
        frames = ([dict(others, **{"4": pose(A_AT)})] * 5 +           # polls 0-4: sent
                  [{"4": pose(A_AT, valid=False, connected=False)}] * 3 +  # 5-7: VUT-A gone
                  # 8-27: slot 4 is another tracker now, tracking well
                  [{"devices": moved, "4": pose(OTHER_AT)}] + [{}] * 19 +
                  # 28-37: VUT-A back, in slot 9
                  [{"devices": moved + [tracker(9, "VUT-A")], "9": pose(A_AT)}] + [{}] * 9)
        s = self.streamer(frames)  # no serial given: the one in slot 4 at start, VUT-A
        with self.assertLogs(LOG, level="INFO") as logs:
            for _ in frames:
                s.step()
        self.assertOnlyOurs(self.rows)
        # Scans at polls 5 (lost), 9, ..., 29: the one at 29 finds slot 9, sent from poll 30.
        self.assertEqual(len(self.rows), 5 + 8)
        self.assertEqual([int(r.split(b",")[0]) for r in self.rows], list(range(13)))
        self.assertEqual((s.device_index, s.lost, s.moves, s.scans), (9, 1, 1, 7))
        self.assertEqual(s.skipped, {"disconnected": 3, "another device in the slot": 22})
        # Logged per change, not per poll: ok, disconnected, slot taken, moved, ok.
        self.assertEqual(len(logs.records), 5, [r.getMessage() for r in logs.records])

    def test_slots_are_rescanned_at_a_bounded_rate_until_the_serial_returns(self):
        gone = [d for d in DEVICES if d["index"] != 4]
        frames = ([{"4": pose(A_AT)}] * 2 +
                  [{"devices": gone}] + [{}] * 39 +                   # 40 polls (5 s) lost
                  [{"devices": gone + [tracker(6, "VUT-A")], "6": pose(A_AT)}] + [{}] * 9)
        s = self.streamer(frames)
        with self.assertLogs(LOG, level="INFO"):
            for _ in frames[:42]:
                s.step()
            # Every 0.5 s (4 polls) from the loss, not every poll; each scan asks all 64 slots.
            queries = openvr.class_queries[0]
            self.assertEqual(queries, 10 * openvr.k_unMaxTrackedDeviceCount)
            self.assertEqual(s.scans, 10)
            for _ in frames[42:]:
                s.step()
        # Scans at polls 2, 6, ..., 38 above; the one at 42 finds slot 6, sent from poll 43.
        self.assertEqual(len(self.rows), 2 + 9)
        self.assertOnlyOurs(self.rows)
        self.assertEqual(s.device_index, 6)
        self.assertEqual(s.scans, 11)  # none while streaming again
        self.assertEqual(openvr.class_queries[0], queries + openvr.k_unMaxTrackedDeviceCount)

    def test_run_follows_the_tracker_it_picked_and_no_other(self):
        # No --serial: run() picks VUT-A (slot 4, the first generic tracker) and follows it.
        # VUT-B (slot 5) tracks throughout, VUT-C takes slot 4: neither is ever sent.
        moved = DEVICES[:2] + [tracker(4, "VUT-C"), tracker(5, "VUT-B")]
        openvr.configure({"devices": DEVICES, "after": "quit", "frames": (
            [{"4": pose(A_AT), "5": pose(OTHER_AT)}] * 5 +
            [{"devices": moved, "4": pose(OTHER_AT)}] * 30 +
            [{"devices": moved + [tracker(12, "VUT-A")], "12": pose(A_AT)}] * 30)})
        out = []
        with mock.patch.object(reader.time, "perf_counter", Clock(step=0.05)), \
                mock.patch.object(reader.time, "sleep"), \
                mock.patch("sys.stdout") as stdout, self.assertLogs(LOG, level="INFO"):
            stdout.write.side_effect = out.append
            self.assertEqual(reader.run(reader.parse_args(["--dry-run"]), openvr),
                             reader.EXIT_QUIT)
        rows = "".join(out).encode().splitlines(keepends=True)
        self.assertOnlyOurs(rows)
        self.assertGreater(len(rows), 5 + 20)  # resumed from slot 12
        self.assertEqual([int(r.split(b",")[0]) for r in rows], list(range(len(rows))))


class Devices(unittest.TestCase):
    def setUp(self):
        openvr.configure({"devices": DEVICES, "frames": [
            {"4": pose(rot((0, 1, 0), 0), connected=False), "5": pose(rot((0, 1, 0), 0))}]})
        self.system = openvr.init(openvr.VRApplication_Background)
        self.system.getDeviceToAbsoluteTrackingPose(1, 0.0, 64)  # plays the frame

    def test_list_and_selection(self):
        devices = reader.list_devices(openvr, self.system)
        self.assertEqual([d["index"] for d in devices], [0, 1, 4, 5])
        self.assertEqual(devices[2]["serial"], "VUT-A")
        self.assertFalse(devices[2]["connected"])
        # The first connected generic tracker; by serial whatever the class.
        self.assertEqual(reader.find_tracker(openvr, devices)["index"], 5)
        self.assertEqual(reader.find_tracker(openvr, devices, "VUT-A")["index"], 4)
        self.assertEqual(reader.find_tracker(openvr, devices, "CTRL-1")["index"], 1)
        self.assertIsNone(reader.find_tracker(openvr, devices, "NOPE"))
        self.assertIsNone(reader.find_tracker(openvr, devices[:2]))

    def test_no_match_exits_2_listing_the_devices_seen(self):
        a = reader.parse_args(["--serial", "NOPE", "--wait", "0.01", "--dry-run"])
        with self.assertLogs(LOG, level="ERROR") as logs, \
                mock.patch.object(reader.time, "sleep"):
            self.assertEqual(reader.run(a, openvr), reader.EXIT_NOT_FOUND)
        text = "\n".join(r.getMessage() for r in logs.records)
        for serial in ("NULL-HMD", "CTRL-1", "VUT-A", "VUT-B"):
            self.assertIn(serial, text)
        self.assertEqual(openvr.calls[-1], "shutdown")


    def test_steamvr_quitting_while_waiting_exits_3(self):
        openvr.configure({"devices": DEVICES[:2], "frames": [], "after": "quit"})
        a = reader.parse_args(["--wait", "0", "--dry-run"])
        with self.assertLogs(LOG, level="INFO"), mock.patch.object(reader.time, "sleep"):
            self.assertEqual(reader.run(a, openvr), reader.EXIT_QUIT)
        self.assertEqual(openvr.calls[-2:], ["acknowledgeQuit_Exiting", "shutdown"])


class Init(unittest.TestCase):
    def test_retries_until_steamvr_is_up_logging_each_error_once(self):
        openvr.configure({"init_errors": [121, 121, 121, 108, 108], "devices": DEVICES})
        sleeps = []
        with self.assertLogs(LOG, level="WARNING") as logs:
            system = reader.init_openvr(openvr, openvr.VRApplication_Background, 0,
                                        sleep=sleeps.append)
        self.assertIsNotNone(system)
        self.assertEqual(openvr.calls.count("init"), 6)
        self.assertEqual(len(sleeps), 5)
        self.assertEqual(len(logs.records), 2)  # 121 once, 108 once
        self.assertEqual(openvr.init_types, [openvr.VRApplication_Background] * 6)

    def test_gives_up_after_wait(self):
        openvr.configure({"init_errors": [121] * 100})
        clock = Clock(start=0.0, step=1.0)
        with self.assertLogs(LOG, level="WARNING"):
            self.assertIsNone(reader.init_openvr(openvr, openvr.VRApplication_Background, 5,
                                                 clock=clock, sleep=lambda s: None))
        self.assertLess(openvr.calls.count("init"), 10)

    def test_app_type_other(self):
        openvr.configure({"devices": DEVICES})
        with mock.patch.object(reader.time, "sleep"), mock.patch("sys.stdout") as out:
            reader.run(reader.parse_args(["--list", "--app-type", "other"]), openvr)
        self.assertEqual(openvr.init_types, [openvr.VRApplication_Other])
        self.assertIn("VUT-A", "".join(c.args[0] for c in out.write.call_args_list))

    def test_ctrl_c_while_streaming_shuts_openvr_down(self):
        openvr.configure({"devices": DEVICES, "frames": [{"4": pose(rot((0, 1, 0), 0))}]})
        ticks = []

        def sleep(s):
            ticks.append(s)
            if len(ticks) == 3:
                raise KeyboardInterrupt

        with mock.patch.object(reader.time, "sleep", sleep), mock.patch("sys.stdout"), \
                self.assertLogs(LOG, level="INFO"):
            self.assertRaises(KeyboardInterrupt, reader.run, reader.parse_args(["--dry-run"]),
                              openvr)
        self.assertEqual(openvr.calls[-1], "shutdown")


def script_file(script):
    f = tempfile.NamedTemporaryFile("w", suffix=".json", delete=False)
    json.dump(script, f)
    f.close()
    return f.name


def reader_env(script_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = FAKE + os.pathsep + env.get("PYTHONPATH", "")
    env["FAKE_OPENVR_SCRIPT"] = script_path
    return env


class Process(unittest.TestCase):
    """The reader as a program, with the fake on PYTHONPATH."""

    def setUp(self):
        up = rot((0, 1, 0), 0, t=(0.0, 1.2, 0.0))
        self.script = script_file({"devices": DEVICES, "frames": (
            [{"4": pose(up)}] * 10 + [{"4": pose(up, valid=False)}] * 5 + [{"4": pose(up)}] * 10),
            "after": "quit"})
        self.addCleanup(os.unlink, self.script)

    def run_reader(self, *args, timeout=20):
        return subprocess.run([sys.executable, READER, "--rate-hz", "200", *args],
                              env=reader_env(self.script), capture_output=True, timeout=timeout)

    def test_udp_rows_until_steamvr_quits(self):
        rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(5)
        self.addCleanup(rx.close)
        r = self.run_reader("--host", "127.0.0.1", "--port", str(rx.getsockname()[1]))
        self.assertEqual(r.returncode, reader.EXIT_QUIT, r.stderr.decode())
        rows = [rx.recv(1024) for _ in range(20)]
        rx.settimeout(0.2)
        self.assertRaises(socket.timeout, rx.recv, 1024)  # nothing for the invalid frames
        self.assertEqual([int(row.split(b",")[0]) for row in rows], list(range(20)))
        for row in rows:
            self.assertRegex(row.decode(), r"^\d+,[0-9.]+,0\.000000,1\.200000,0\.000000,"
                             r"1\.000000000,0\.000000000,0\.000000000,0\.000000000\n$")

    def test_dry_run_prints_rows_and_max_rows_stops(self):
        r = self.run_reader("--dry-run", "--max-rows", "7", "--serial", "VUT-A")
        self.assertEqual(r.returncode, reader.EXIT_OK, r.stderr.decode())
        lines = r.stdout.decode().splitlines()
        self.assertEqual([int(line.split(",")[0]) for line in lines], list(range(7)))

    def test_list(self):
        r = self.run_reader("--list")
        self.assertEqual(r.returncode, 0, r.stderr.decode())
        self.assertEqual(len(r.stdout.decode().splitlines()), 4)
        self.assertIn("VUT-B", r.stdout.decode())

    def test_log_file_holds_the_not_found_listing(self):
        log_path = os.path.join(tempfile.mkdtemp(), "reader.log")
        r = self.run_reader("--serial", "NOPE", "--wait", "0.01", "--log-file", log_path)
        self.assertEqual(r.returncode, reader.EXIT_NOT_FOUND)
        with open(log_path) as f:
            self.assertIn("VUT-B", f.read())
        self.assertEqual(r.stderr, b"")

    def test_bad_arguments_exit_64(self):
        self.assertEqual(self.run_reader("--port", "0").returncode, reader.EXIT_USAGE)
        self.assertEqual(self.run_reader("--no-such-option").returncode, reader.EXIT_USAGE)

    @unittest.skipIf(os.name == "nt", "POSIX signals")
    def test_sigint_and_sigterm_stop_cleanly(self):
        hold = script_file({"devices": DEVICES, "frames": [
            {"4": pose(rot((0, 1, 0), 0))}], "after": "hold"})
        self.addCleanup(os.unlink, hold)
        for sig in (signal.SIGINT, signal.SIGTERM):
            p = subprocess.Popen([sys.executable, READER, "--dry-run"], env=reader_env(hold),
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            self.assertRegex(p.stdout.readline().decode(), r"^0,")  # streaming
            p.send_signal(sig)
            _, err = p.communicate(timeout=10)
            self.assertEqual(p.returncode, 0, err.decode())
            self.assertIn(b"sent ", err)  # the summary: the stream's finally ran


if __name__ == "__main__":
    unittest.main()
