"""A fake of the `openvr` Python bindings (pyopenvr), only the subset ceac_openvr_reader.py uses,
driven by a script instead of SteamVR.

The script (a dict, or JSON in the file named by $FAKE_OPENVR_SCRIPT):
  init_errors: [121, ...]  error codes the first VR_Init calls fail with, in turn
  devices: [{index, class, serial, model}]  the slots SteamVR has seen
  frames: [{"<index>": {m, valid, result, connected}}]  one entry per pose poll; a device
      missing from a frame (or a key missing from a pose) keeps its last value. m is the 3x4
      HmdMatrix34 (rows), valid bPoseIsValid, result eTrackingResult, connected
      bDeviceIsConnected. A disconnected device also reads false from isTrackedDeviceConnected.
      A frame may also hold "devices": a new slot table (as above) from that poll on, which is
      how a script moves a device to another slot or puts another device in an old one. A slot
      not in the table reads as empty (class Invalid, pose not connected) whatever it held.
  after: "hold" (default: the last frame forever) or "quit" (VREvent_Quit once the frames are
      used up)
Calls are recorded in `calls` (names), `init_types` (application types) and `class_queries`
(getTrackedDeviceClass calls: a scan of the slots asks every one) for the tests.
"""
import json
import os

from . import error_code
from .error_code import OpenVRError

k_unMaxTrackedDeviceCount = 64

TrackedDeviceClass_Invalid = 0
TrackedDeviceClass_HMD = 1
TrackedDeviceClass_Controller = 2
TrackedDeviceClass_GenericTracker = 3
TrackedDeviceClass_TrackingReference = 4

TrackingResult_Uninitialized = 1
TrackingResult_Calibrating_InProgress = 100
TrackingResult_Calibrating_OutOfRange = 101
TrackingResult_Running_OK = 200
TrackingResult_Running_OutOfRange = 201
TrackingResult_Fallback_RotationOnly = 300

TrackingUniverseSeated = 0
TrackingUniverseStanding = 1
TrackingUniverseRawAndUncalibrated = 2

Prop_ModelNumber_String = 1001
Prop_SerialNumber_String = 1002

VRApplication_Other = 0
VRApplication_Scene = 1
VRApplication_Overlay = 2
VRApplication_Background = 3
VRApplication_Utility = 4

VREvent_None = 0
VREvent_Quit = 700

IDENTITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]

calls = []
init_types = []
class_queries = [0]
_script = None
_state = {}


class HmdMatrix34_t:
    def __init__(self, rows):
        self.m = [list(map(float, r)) for r in rows]


class TrackedDevicePose_t:
    def __init__(self, m=None, valid=False, result=TrackingResult_Uninitialized,
                 connected=False):
        self.mDeviceToAbsoluteTracking = HmdMatrix34_t(m or IDENTITY)
        self.bPoseIsValid = valid
        self.eTrackingResult = result
        self.bDeviceIsConnected = connected


class VREvent_t:
    def __init__(self):
        self.eventType = VREvent_None
        self.trackedDeviceIndex = 0


def configure(script):
    """Loads a script (dict) and resets the recorded calls and the playback."""
    global _script
    _script = script
    calls.clear()
    init_types.clear()
    class_queries[0] = 0
    _state.clear()
    _state.update(init_calls=0, frame=0, poses={}, quit_sent=False, initialised=False,
                  devices=list(script.get("devices", [])))


def _ensure():
    if _script is None:
        path = os.environ.get("FAKE_OPENVR_SCRIPT")
        if path:
            with open(path) as f:
                configure(json.load(f))
        else:
            configure({})


def frames_played():
    return _state.get("frame", 0)


def init(application_type, startup_info=None):
    _ensure()
    calls.append("init")
    init_types.append(application_type)
    errors = _script.get("init_errors", [])
    n = _state["init_calls"]
    _state["init_calls"] = n + 1
    if n < len(errors):
        raise error_code.InitError.error_index.get(errors[n], error_code.InitError)(errors[n])
    _state["initialised"] = True
    return _System()


def shutdown():
    calls.append("shutdown")
    _state["initialised"] = False


class _System:
    def _device(self, index):
        for d in _state["devices"]:
            if d["index"] == index:
                return d
        return None

    def _check(self):
        if not _state.get("initialised"):
            raise OpenVRError("IVRSystem used after shutdown")

    def getTrackedDeviceClass(self, index):
        self._check()
        class_queries[0] += 1
        d = self._device(index)
        return d["class"] if d else TrackedDeviceClass_Invalid

    def isTrackedDeviceConnected(self, index):
        self._check()
        d = self._device(index)
        if d is None:
            return False
        return _state["poses"].get(index, {}).get("connected", d.get("connected", True))

    def getStringTrackedDeviceProperty(self, index, prop):
        self._check()
        d = self._device(index)
        if d is None:
            raise error_code.TrackedProp_InvalidDevice(8)
        key = {Prop_SerialNumber_String: "serial", Prop_ModelNumber_String: "model"}.get(prop)
        if key is None or key not in d:
            raise error_code.TrackedProp_UnknownProperty(4)
        return d[key]

    def getDeviceToAbsoluteTrackingPose(self, origin, predicted_s, count):
        self._check()
        calls.append(("pose", origin, predicted_s))
        frames = _script.get("frames", [])
        frame = _state["frame"]
        if frame < len(frames):
            for key, update in frames[frame].items():
                if key == "devices":
                    _state["devices"] = list(update)
                else:
                    _state["poses"].setdefault(int(key), {}).update(update)
        _state["frame"] = frame + 1
        n = count if isinstance(count, int) else k_unMaxTrackedDeviceCount
        out = [TrackedDevicePose_t() for _ in range(n)]
        for index, p in _state["poses"].items():
            if self._device(index) is None:
                continue  # an empty slot
            out[index] = TrackedDevicePose_t(p.get("m"), p.get("valid", False),
                                             p.get("result", TrackingResult_Uninitialized),
                                             p.get("connected", False))
        return out

    def pollNextEvent(self, event):
        self._check()
        frames_done = _state["frame"] >= len(_script.get("frames", []))
        if _script.get("after") == "quit" and frames_done and not _state["quit_sent"]:
            _state["quit_sent"] = True
            event.eventType = VREvent_Quit
            return True
        return False

    def acknowledgeQuit_Exiting(self):
        calls.append("acknowledgeQuit_Exiting")
