#pragma once
// One tracker pose as it arrives, its parsing from the lab's text rows, and its validation.
//
// Row layout (the paper's OpenVR reader): index,time,x,y,z,qw,qx,qy,qz
//   index: sample counter; time: the tracker PC's timestamp (s); x,y,z: position (m);
//   qw..qz: orientation quaternion (tracker -> universe). See docs/tracker-udp.md.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ceac::hw {

struct PoseSample {
  uint64_t index = 0;          ///< source's sample counter
  double device_time_s = 0.0;  ///< source's timestamp (s)
  int64_t arrival_ns = 0;      ///< wall clock when it reached us (ns)
  std::array<double, 3> position_m{};
  std::array<double, 4> q_wxyz{1, 0, 0, 0};
  bool tracking_valid = true;  ///< the source says tracking is OK
};

/// Why an input was refused. Each kind has its own counter in the heartbeat.
enum class Rejection {
  kUnparsable,            ///< not a row of 9 numbers
  kNonFinite,             ///< NaN / Inf in a field
  kDegenerateQuaternion,  ///< norm far from 1
  kTimeBackwards,         ///< device time earlier than the previous sample's
  kJump,                  ///< position / orientation jump beyond the limit (SLAM relocalisation)
};
constexpr int kRejectionKinds = 5;
const char* to_string(Rejection r);  ///< counter name, e.g. "rejected_jump"

/// Parses one row. nullopt = unparsable (the caller counts it).
std::optional<PoseSample> parse_pose_row(const std::string& row);
/// Splits a datagram into rows (one datagram may carry several, newline-separated).
std::vector<std::string> split_rows(const std::string& datagram);

struct PoseValidatorConfig {
  double max_jump_m = 0.15;  ///< position change between samples beyond which it is a jump (m)
  double max_jump_deg =
      30.0;  ///< orientation change between samples beyond which it is a jump (deg)
  double quaternion_norm_tolerance = 0.05;  ///< |‖q‖ - 1| accepted (then normalised)
};

/// Stateful checks across samples. A rejected sample does not become the new reference, except
/// after a jump: the new pose is the next comparison base, so a genuine relocalisation is
/// accepted from the following sample on (the consumer re-seeds; nothing moves meanwhile).
class PoseValidator {
 public:
  explicit PoseValidator(PoseValidatorConfig config = {}) : config_(config) {}
  /// nullopt if accepted (the quaternion is normalised in place), else the reason.
  std::optional<Rejection> check(PoseSample& sample);
  void reset() { have_last_ = false; }

 private:
  PoseValidatorConfig config_;
  bool have_last_ = false;
  PoseSample last_;
};

}  // namespace ceac::hw
