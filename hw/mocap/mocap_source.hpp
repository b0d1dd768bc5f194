#pragma once
// Motion-capture input (OptiTrack in the paper, 60 Hz): the pen tip and the joint angles, from a
// source that yields frames. Sources: CSV replay, OptiTrack NatNet over UDP; the simulated
// participant publishes the same frames on DDS (ceac/mocap/frame) directly.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>

namespace ceac::hw::mocap {

struct MocapSample {
  uint64_t frame = 0;              ///< frame number of the source
  int64_t sample_time_ns = 0;      ///< capture time (wall clock, ns since epoch)
  Eigen::Vector3d pen_m{0, 0, 0};  ///< pen tip (m), in the source's frame
  bool pen_valid = false;          ///< pen tracked in this frame
  double trunk_deg = std::numeric_limits<double>::quiet_NaN();     ///< NaN if unknown
  double shoulder_deg = std::numeric_limits<double>::quiet_NaN();  ///< NaN if unknown
  double elbow_deg = std::numeric_limits<double>::quiet_NaN();     ///< NaN if unknown
};

class MocapSource {
 public:
  virtual ~MocapSource() = default;
  /// The next frame, waiting at most timeout_s; nullopt on timeout or end of input. Never throws
  /// inside the loop: bad input is counted (counters()) and skipped.
  virtual std::optional<MocapSample> next(double timeout_s) = 0;
  /// True once a finite source (a replay) has nothing more to give.
  virtual bool finished() const { return false; }
  /// "optitrack", "replay", ... (MocapFrame.source_id)
  virtual std::string id() const = 0;
  /// Named monotonic counters for the heartbeat (e.g. "bad_packets").
  virtual std::map<std::string, uint64_t> counters() const { return {}; }
};

}  // namespace ceac::hw::mocap
