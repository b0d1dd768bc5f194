#!/usr/bin/env python3
"""ceac-openvr-reader: streams the VIVE Ultimate Tracker's pose from SteamVR (OpenVR) to
ceac-tracker as UDP rows, index,time,x,y,z,qw,qx,qy,qz (docs/tracker-udp.md).

Runs on the lab's tracker PC (Windows or Linux, Python 3.8+, `pip install openvr`); SteamVR must
be running (docs/tracker-pc.md). No headset is needed: the reader connects as a background
application and never renders.

  ceac_openvr_reader.py --list                              # the devices SteamVR sees
  ceac_openvr_reader.py --host 192.168.10.1                 # first generic tracker -> the Pi
  ceac_openvr_reader.py --serial SERIAL --host 192.168.10.1 --port 5005
  ceac_openvr_reader.py --dry-run                           # print the rows, send nothing

Exit codes: 0 stopped (Ctrl-C, SIGTERM, --max-rows), 1 the `openvr` bindings missing, 2 SteamVR
or the tracker not found within --wait, 3 SteamVR quit, 64 bad arguments.
"""
import argparse
import logging
import math
import signal
import socket
import sys
import time

# One datagram per row, the framing of ceac-sim's tracker link (services/sim/main.cpp): position
# to the micrometre, quaternion to 1e-9, '\n'-terminated. tests/tracker_pc checks both agree.
ROW_FORMAT = "%d,%.6f,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f\n"

EXIT_OK = 0
EXIT_NOT_FOUND = 2
EXIT_QUIT = 3
EXIT_USAGE = 64

# OpenVR enum values (openvr.h), for names in logs when the bindings lack a constant.
_CLASS_NAMES = {0: "invalid", 1: "hmd", 2: "controller", 3: "generic-tracker",
                4: "tracking-reference", 5: "display-redirect"}
_RESULT_NAMES = {1: "Uninitialized", 100: "Calibrating_InProgress",
                 101: "Calibrating_OutOfRange", 200: "Running_OK", 201: "Running_OutOfRange",
                 300: "Fallback_RotationOnly"}
_INIT_HINTS = {
    108: "no headset: set \"requireHmd\": false in steamvr.vrsettings (docs/tracker-pc.md)",
    121: "SteamVR is not running: start it (a background application never starts it)",
}

log = logging.getLogger("ceac-openvr-reader")


def import_openvr():
    """The `openvr` bindings, imported only when needed so that --help and the tests' pure
    functions work without them."""
    try:
        import openvr  # noqa: PLC0415
    except ImportError as e:
        raise SystemExit("cannot import the OpenVR bindings (%s): pip install openvr" % e)
    return openvr


# ---- pose conversion (pure) ----

def matrix_to_pose(m):
    """OpenVR's HmdMatrix34 (3 rows of 4, device -> standing universe: p_u = R p_d + t) to the
    row's (x, y, z, qw, qx, qy, qz). The row format is OpenVR's own frame (right-handed, +y up,
    -z forward, metres), so no axes are remapped: x, y, z = t and q is R as a unit quaternion
    (tracker frame -> universe). Shepperd's method: the largest of w, x, y, z is computed from
    the diagonal, so that no branch divides by a small number."""
    r00, r01, r02 = float(m[0][0]), float(m[0][1]), float(m[0][2])
    r10, r11, r12 = float(m[1][0]), float(m[1][1]), float(m[1][2])
    r20, r21, r22 = float(m[2][0]), float(m[2][1]), float(m[2][2])
    trace = r00 + r11 + r22
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    # The matrix arrives as float32: renormalise so that the row's norm is 1 to ~1e-9.
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    if w < 0.0:  # q and -q are one rotation; w >= 0 makes the row unique for a given matrix
        w, x, y, z = -w, -x, -y, -z
    return (float(m[0][3]), float(m[1][3]), float(m[2][3]), w, x, y, z)


def format_row(index, time_s, pose):
    """The datagram for one pose: ASCII bytes in ROW_FORMAT."""
    return (ROW_FORMAT % ((index, time_s) + tuple(pose))).encode("ascii")


def pose_problem(openvr, pose):
    """Why a TrackedDevicePose_t must not be sent, or None if it is a valid pose."""
    if not pose.bDeviceIsConnected:
        return "disconnected"
    if not pose.bPoseIsValid:
        return "pose not valid"
    ok = getattr(openvr, "TrackingResult_Running_OK", 200)
    result = int(pose.eTrackingResult)
    if result != ok:
        return "tracking " + _RESULT_NAMES.get(result, str(result))
    return None


# ---- devices ----

def class_name(device_class):
    return _CLASS_NAMES.get(int(device_class), str(int(device_class)))


def string_property(openvr, system, index, prop_name, fallback="?"):
    prop = getattr(openvr, prop_name, None)
    if prop is None:
        return fallback
    try:
        value = system.getStringTrackedDeviceProperty(index, prop)
    except openvr.OpenVRError:  # the property errors derive from it (openvr.error_code)
        return fallback
    if isinstance(value, bytes):  # old bindings return bytes
        value = value.decode("utf-8", "replace")
    return value or fallback


def list_devices(openvr, system):
    """Every slot SteamVR has seen: dicts of index, class, serial, model, connected."""
    invalid = getattr(openvr, "TrackedDeviceClass_Invalid", 0)
    devices = []
    for i in range(openvr.k_unMaxTrackedDeviceCount):
        c = system.getTrackedDeviceClass(i)
        if int(c) == int(invalid):
            continue
        devices.append({"index": i, "class": int(c),
                        "serial": string_property(openvr, system, i, "Prop_SerialNumber_String"),
                        "model": string_property(openvr, system, i, "Prop_ModelNumber_String"),
                        "connected": bool(system.isTrackedDeviceConnected(i))})
    return devices


def describe_devices(devices):
    if not devices:
        return "  (none: is the tracker paired and on, and SteamVR showing it?)"
    return "\n".join("  %2d  %-18s serial %-20s model %s%s" % (
        d["index"], class_name(d["class"]), d["serial"], d["model"],
        "" if d["connected"] else "  (disconnected)") for d in devices)


def find_tracker(openvr, devices, serial=None):
    """The device to stream: the one with `serial` (whatever its class, since a tracker can be
    given another role in SteamVR), else the first connected generic tracker, else None."""
    if serial:
        for d in devices:
            if d["serial"] == serial:
                return d
        return None
    generic = int(getattr(openvr, "TrackedDeviceClass_GenericTracker", 3))
    candidates = [d for d in devices if d["class"] == generic]
    connected = [d for d in candidates if d["connected"]]
    return (connected or candidates or [None])[0]


# ---- streaming ----

def steamvr_quitting(openvr, system):
    """True once SteamVR asks its applications to quit (it is shutting down); drains the
    event queue."""
    quit_event = getattr(openvr, "VREvent_Quit", 700)
    event = openvr.VREvent_t()
    while system.pollNextEvent(event):
        if int(event.eventType) == int(quit_event):
            return True
    return False


# How often the slots are searched for the followed serial while it is lost: a scan asks every
# one of the 64 slots for its class (and the devices for serials), too much for every 11 ms poll.
RESCAN_PERIOD_S = 0.5

# Values string_property returns when a serial cannot be read: not a serial to follow.
_NO_SERIAL = ("", "?")


def find_serial(openvr, system, serial):
    """The index of the connected device with `serial`, or None."""
    for d in list_devices(openvr, system):
        if d["serial"] == serial and d["connected"]:
            return d["index"]
    return None


class Streamer:
    """Polls one device's pose and turns the valid ones into rows. `emit(bytes)` sends a row;
    `clock()` is the row's time stamp (s). One call of step() is one poll.

    The device is followed by its serial (`serial`, default: the one its slot has now), not by
    its slot: after a disconnect SteamVR may give it another slot and the old one to another
    device. While the slot does not hold the serial, connected, nothing is sent, the slot is
    re-checked every poll (a reconnect into the same slot resumes at once) and every slot is
    searched every `rescan_s` for the serial; a device with another serial is never sent."""

    def __init__(self, openvr, system, device_index, emit, clock=None, universe=None,
                 serial=None, rescan_s=RESCAN_PERIOD_S):
        self.openvr = openvr
        self.system = system
        self.device_index = device_index
        self.emit = emit
        self.clock = clock or time.perf_counter
        self.universe = (openvr.TrackingUniverseStanding if universe is None else universe)
        if serial is None:
            serial = string_property(openvr, system, device_index, "Prop_SerialNumber_String")
        # Without a serial a device in the slot cannot be told from ours: follow the slot only.
        self.serial = None if serial in _NO_SERIAL else serial
        if self.serial is None:
            log.warning("device %d: no serial number: a reconnect into another slot will not "
                        "be followed", device_index)
        self.rescan_s = rescan_s
        self.next_index = 0  # rows sent: a gap at the receiver is a lost datagram
        self.state = None    # None before the first poll, "ok", or the problem
        self.skipped = {}    # problem -> polls not sent
        self.send_errors = 0
        self.lost = 0        # times the device left its slot (disconnected or slot reused)
        self.moves = 0       # times it was found again in another slot
        self.scans = 0       # searches of every slot for the serial
        self._next_scan_s = None  # while lost: when to search next
        self._send_failing = False

    def _set_state(self, state):
        if state == self.state:
            return
        if state == "ok":
            log.info("device %d: tracking, sending rows (from index %d)", self.device_index,
                     self.next_index)
        elif state in ("disconnected", "another device in the slot") and self.serial:
            log.warning("device %d: %s: sending nothing; looking for serial %s in every slot "
                        "every %g s", self.device_index, state, self.serial, self.rescan_s)
        else:
            log.warning("device %d: %s: sending nothing until it tracks again",
                        self.device_index, state)
        self.state = state

    def _slot_problem(self, pose):
        """Why the followed slot does not hold our device now, or None. Checked after the
        poses are read: the previous poll's check (or the scan) saw our device before them."""
        if not pose.bDeviceIsConnected:
            return "disconnected"
        if self.serial is not None:
            serial = string_property(self.openvr, self.system, self.device_index,
                                     "Prop_SerialNumber_String")
            if serial != self.serial:
                return "another device in the slot"
        return None

    def _search(self, t):
        """While lost: every rescan_s, every slot for the serial; switches to its slot."""
        if self.serial is None or t < self._next_scan_s:
            return
        self._next_scan_s = t + self.rescan_s
        self.scans += 1
        index = find_serial(self.openvr, self.system, self.serial)
        if index is not None and index != self.device_index:
            log.info("serial %s is now device %d (was %d): following it there", self.serial,
                     index, self.device_index)
            self.device_index = index
            self.moves += 1

    def step(self):
        """One poll. Returns the row sent, or None."""
        # Stamped at the call: with 0 s of prediction OpenVR returns the pose of this instant.
        # perf_counter: a clock that never steps and, unlike time.monotonic on Windows
        # (15.6 ms ticks), resolves 11 ms periods, so no two rows share a time (duplicates).
        t = self.clock()
        poses = self.system.getDeviceToAbsoluteTrackingPose(
            self.universe, 0.0, self.openvr.k_unMaxTrackedDeviceCount)
        pose = poses[self.device_index]
        problem = self._slot_problem(pose)
        if problem:
            if self._next_scan_s is None:  # just lost: search at once, then every rescan_s
                self.lost += 1
                self._next_scan_s = t
            self._set_state(problem)
            self.skipped[problem] = self.skipped.get(problem, 0) + 1
            # A slot found now is used from the next poll on, checked again after its poses.
            self._search(t)
            return None
        self._next_scan_s = None
        problem = pose_problem(self.openvr, pose)
        self._set_state(problem or "ok")
        if problem:
            self.skipped[problem] = self.skipped.get(problem, 0) + 1
            return None
        row = format_row(self.next_index, t, matrix_to_pose(pose.mDeviceToAbsoluteTracking.m))
        try:
            self.emit(row)
        except OSError as e:  # no route, interface down: keep polling, report once
            self.send_errors += 1
            if not self._send_failing:
                log.warning("cannot send to the tracker: %s (retrying every row)", e)
                self._send_failing = True
            return None
        if self._send_failing:
            log.info("sending again")
            self._send_failing = False
        self.next_index += 1
        return row

    def quit_requested(self):
        return steamvr_quitting(self.openvr, self.system)

    def summary(self):
        skipped = ", ".join("%s %d" % kv for kv in sorted(self.skipped.items())) or "none"
        return ("sent %d rows; polls not sent: %s; send errors %d; device lost %d times, "
                "found in another slot %d times (%d slot scans)" % (
                    self.next_index, skipped, self.send_errors, self.lost, self.moves,
                    self.scans))


def init_openvr(openvr, app_type, wait_s, clock=None, sleep=None):
    """VR_Init, retried until `wait_s` (0 = forever) while SteamVR is not up. Each distinct
    error is logged once. Returns the IVRSystem, or None after wait_s."""
    clock, sleep = clock or time.monotonic, sleep or time.sleep
    start = clock()
    last_error = None
    while True:
        try:
            return openvr.init(app_type)
        except openvr.OpenVRError as e:
            code = getattr(e, "error_value", None)
            code = int(code) if code is not None else None
            if code != last_error:
                hint = _INIT_HINTS.get(code, "")
                log.warning("OpenVR init failed: %s%s%s (retrying)", type(e).__name__,
                            " (error %s)" % code if code is not None else "",
                            ": " + hint if hint else "")
                last_error = code
        if wait_s > 0 and clock() - start >= wait_s:
            return None
        sleep(1.0)


def wait_for_tracker(openvr, system, serial, wait_s, clock=None, sleep=None):
    """The device to stream, polled every 0.5 s until `wait_s` (0 = forever). Returns
    (device or None, the devices seen last); raises SteamVRQuit if SteamVR quits meanwhile."""
    clock, sleep = clock or time.monotonic, sleep or time.sleep
    start = clock()
    announced = False
    while True:
        devices = list_devices(openvr, system)
        device = find_tracker(openvr, devices, serial)
        if device is not None:
            return device, devices
        if not announced:
            log.info("waiting for %s; SteamVR sees:\n%s",
                     "the device with serial '%s'" % serial if serial else "a generic tracker",
                     describe_devices(devices))
            announced = True
        if wait_s > 0 and clock() - start >= wait_s:
            return None, devices
        if steamvr_quitting(openvr, system):
            raise SteamVRQuit()
        sleep(0.5)


class SteamVRQuit(Exception):
    pass


class _Stop(BaseException):  # SIGTERM: like KeyboardInterrupt, not caught as an error
    pass


def _raise_stop(signum, frame):  # noqa: ARG001
    raise _Stop()


def make_sender(host, port, bind):
    """A UDP socket and the destination; IPv4, like ceac-tracker's socket."""
    try:
        dest = socket.getaddrinfo(host, port, socket.AF_INET, socket.SOCK_DGRAM)[0][4]
    except socket.gaierror as e:
        raise SystemExit("cannot resolve --host %s: %s" % (host, e))
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    if bind:
        # The Pi checks the source address against udp.allowed_senders: on a PC with several
        # interfaces, send from the one the Pi knows.
        sock.bind((bind, 0))
    return sock, dest


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # 64 (EX_USAGE), so that 2 means only "not found"
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, "%s: error: %s\n" % (self.prog, message))


def parse_args(argv):
    ap = _Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--host", default="127.0.0.1", help="ceac-tracker's host (the Pi)")
    ap.add_argument("--port", type=int, default=5005, help="ceac-tracker's udp.port")
    ap.add_argument("--bind", default="", help="source address to send from (default: any)")
    ap.add_argument("--serial", default="",
                    help="the tracker's serial number (default: the first generic tracker)")
    ap.add_argument("--rate-hz", type=float, default=90.0,
                    help="poses polled per second (default 90, the tracker's rate)")
    ap.add_argument("--app-type", choices=["background", "other"], default="background",
                    help="background: needs SteamVR running, never starts it (default); "
                         "other: starts SteamVR if it is not running")
    ap.add_argument("--wait", type=float, default=10.0, metavar="S",
                    help="wait this long for SteamVR and the tracker (0 = forever, for a "
                         "service); then exit 2 with the devices seen")
    ap.add_argument("--list", action="store_true", help="list the devices SteamVR sees, exit")
    ap.add_argument("--dry-run", action="store_true", help="print the rows, send nothing")
    ap.add_argument("--max-rows", type=int, default=0,
                    help="exit after sending this many rows (0 = until stopped)")
    ap.add_argument("--log-level", default="info",
                    choices=["debug", "info", "warning", "error"])
    ap.add_argument("--log-file", default="",
                    help="append the log here (default: stderr; pythonw.exe has none)")
    a = ap.parse_args(argv)
    if not 1 <= a.port <= 65535:
        ap.error("--port %d is not 1..65535" % a.port)
    if not 1.0 <= a.rate_hz <= 1000.0:
        ap.error("--rate-hz %g is not 1..1000" % a.rate_hz)
    if a.wait < 0 or a.max_rows < 0:
        ap.error("--wait and --max-rows are not negative")
    return a


def run(a, openvr):
    app_type = (openvr.VRApplication_Background if a.app_type == "background"
                else openvr.VRApplication_Other)
    system = init_openvr(openvr, app_type, a.wait)
    if system is None:
        log.error("SteamVR not reached within %g s", a.wait)
        return EXIT_NOT_FOUND
    try:
        if a.list:
            print(describe_devices(list_devices(openvr, system)))
            return EXIT_OK
        try:
            device, devices = wait_for_tracker(openvr, system, a.serial, a.wait)
        except SteamVRQuit:
            system.acknowledgeQuit_Exiting()
            log.warning("SteamVR is quitting")
            return EXIT_QUIT
        if device is None:
            log.error("no %s among the devices SteamVR sees:\n%s",
                      "device with serial '%s'" % a.serial if a.serial else "generic tracker",
                      describe_devices(devices))
            return EXIT_NOT_FOUND
        log.info("streaming device %d (%s, serial %s, model %s) at %g Hz to %s", device["index"],
                 class_name(device["class"]), device["serial"], device["model"], a.rate_hz,
                 "stdout (dry run)" if a.dry_run else "%s:%d" % (a.host, a.port))
        if a.dry_run:
            def emit(row):
                sys.stdout.write(row.decode("ascii"))
                sys.stdout.flush()
        else:
            sock, dest = make_sender(a.host, a.port, a.bind)

            def emit(row):
                sock.sendto(row, dest)
        # Followed by the serial seen now, also when --serial was not given (Streamer).
        streamer = Streamer(openvr, system, device["index"], emit, serial=device["serial"])
        return stream(streamer, a.rate_hz, a.max_rows)
    finally:
        openvr.shutdown()  # VR_Shutdown, on every way out (Ctrl-C included)


def stream(streamer, rate_hz, max_rows, clock=None, sleep=None):
    clock, sleep = clock or time.perf_counter, sleep or time.sleep
    period = 1.0 / rate_hz
    deadline = clock()
    try:
        while True:
            streamer.step()
            if max_rows and streamer.next_index >= max_rows:
                return EXIT_OK
            if streamer.quit_requested():
                streamer.system.acknowledgeQuit_Exiting()
                log.warning("SteamVR is quitting")
                return EXIT_QUIT
            # Absolute deadlines: a late wake-up shortens the next wait, so the mean rate holds
            # even where sleep() is coarse; after a long stall, restart from now (no burst).
            deadline += period
            delay = deadline - clock()
            if delay > 0:
                sleep(delay)
            elif delay < -period:
                deadline = clock()
    finally:
        log.info("%s", streamer.summary())


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    logging.basicConfig(level=getattr(logging, a.log_level.upper()),
                        format="%(asctime)s ceac-openvr-reader %(levelname)s %(message)s",
                        **({"filename": a.log_file} if a.log_file else {"stream": sys.stderr}))
    # Ctrl-C is KeyboardInterrupt; SIGTERM (systemd stop) and Ctrl-Break (Windows) stop the same
    # way, through run()'s VR_Shutdown.
    for name in ("SIGTERM", "SIGBREAK"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _raise_stop)
    openvr = import_openvr()
    try:
        return run(a, openvr)
    except (KeyboardInterrupt, _Stop):
        log.info("stopped")
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
