#pragma once
// The tracker's calibration kept across restarts: the pose it was taken on (so that a restarted
// tracker rebuilds exactly the same zero), its id, and what it is valid for (source, axes).
// File I/O only, no DDS. Format: a small YAML mapping (docs/tracker-udp.md, "Calibration").
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "util/status.hpp"

namespace ceac::hw {

struct StoredCalibration {
  uint32_t calibration_id = 0;               ///< as published in TrunkAngle.calibration_id
  std::string source_id;                     ///< the tracker it belongs to
  std::array<double, 4> q_wxyz{1, 0, 0, 0};  ///< the calibration pose (tracker -> world)
  std::array<double, 3> position_m{};
  double device_time_s = 0.0;         ///< the sender's time of that pose
  int64_t taken_wall_ns = 0;          ///< when it was taken (wall clock)
  std::array<double, 3> up{0, 1, 0};  ///< world axes it was taken with
  std::array<double, 3> forward{0, 0, -1};
  uint64_t request_id = 0;  ///< the TrackerCommand that asked for it (0: the first pose)
};

/// The state directory: $CEAC_STATE_DIR, else $STATE_DIRECTORY (systemd's StateDirectory=),
/// else $XDG_STATE_HOME/ceac, else $HOME/.local/state/ceac; empty if none can be named.
std::string state_directory();

/// The default calibration file of a source: <state dir>/tracker-<source_id>.calibration
/// (characters other than [A-Za-z0-9._-] in the id become '_'); empty without a state dir.
std::string default_calibration_file(const std::string& source_id);

/// nullopt if there is no file; an error Status if it exists but cannot be read or is not a
/// calibration (the caller must then not calibrate silently either).
util::Expected<std::optional<StoredCalibration>> load_calibration(const std::string& path);

/// Writes atomically (temporary file, fsync, rename), creating the directory if needed.
util::Status save_calibration(const std::string& path, const StoredCalibration& c);

/// An id unique across restarts: the wall-clock second, but always above `previous` (two
/// calibrations in one second, a clock set back). Never 0 ("not calibrated").
uint32_t next_calibration_id(uint32_t previous, int64_t wall_ns);

/// What `ceac calibrate` waits for, without DDS: the trunk angles of one source before and after
/// its request. A calibration is confirmed by a valid sample whose calibration_id differs from
/// the one the source published before the request (ids are unique across restarts).
class CalibrationWatch {
 public:
  explicit CalibrationWatch(std::string source_id) : source_id_(std::move(source_id)) {}
  /// Every trunk angle heard, in order.
  void observe(const std::string& source_id, uint32_t calibration_id, bool valid, double phi_deg) {
    if (source_id != source_id_) return;
    heard_ = true;
    if (!requested_) {
      before_ = calibration_id;
    } else if (valid && calibration_id != 0 && calibration_id != before_ && !confirmed_) {
      confirmed_ = calibration_id;
      phi_deg_ = phi_deg;
    }
  }
  /// The source has been heard: its calibration before the request is known.
  bool heard() const { return heard_; }
  /// The request is written: from now on a new id confirms it.
  void requested() { requested_ = true; }
  std::optional<uint32_t> confirmed() const { return confirmed_; }
  uint32_t before() const { return before_; }
  double phi_deg() const { return phi_deg_; }  ///< of the confirming sample

 private:
  std::string source_id_;
  bool heard_ = false, requested_ = false;
  uint32_t before_ = 0;
  std::optional<uint32_t> confirmed_;
  double phi_deg_ = 0.0;
};

}  // namespace ceac::hw
