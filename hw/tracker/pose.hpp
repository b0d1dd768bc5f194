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

#include "util/status.hpp"

namespace ceac::hw {

struct PoseSample {
  uint64_t index = 0;           ///< source's sample counter
  double device_time_s = 0.0;   ///< source's timestamp (s)
  int64_t arrival_ns = 0;       ///< wall clock when it reached us (ns)
  int64_t arrival_mono_ns = 0;  ///< the same instant on the monotonic clock (ages, silences)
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
  kDuplicate,             ///< the same device time as the previous sample (a resent datagram)
  kTimeJump,              ///< device time more than max_time_gap_s ahead (a clock jump)
  kBadIndex,              ///< index not an integer in [0, 2^64) (e.g. -4e18, 2^64, 1.5)
  kStale,                 ///< older than max_age_s by its device time against arrival
  kSender,                ///< a datagram from an address not in udp.allowed_senders
  kTooManyRows,           ///< a datagram with more rows than udp.max_rows_per_datagram
  kOtherSender,           ///< a datagram from a second sender while another one is followed
};
constexpr int kRejectionKinds = 12;
const char* to_string(Rejection r);  ///< counter name, e.g. "rejected_jump"

/// Parses one row; an unparsable row is a Status that says why (the caller counts it), and
/// `*kind` (if given) says which rejection: kBadIndex for an index that is not a non-negative
/// 64-bit integer, else kUnparsable.
util::Expected<PoseSample> parse_pose_row(const std::string& row, Rejection* kind = nullptr);
/// Splits a datagram into rows (one datagram may carry several, newline-separated).
std::vector<std::string> split_rows(const std::string& datagram);

struct PoseValidatorConfig {
  double max_jump_m = 0.15;  ///< position change between samples beyond which it is a jump (m)
  double max_jump_deg =
      30.0;  ///< orientation change between samples beyond which it is a jump (deg)
  /// Fastest the orientation may turn between two samples (deg/s; 0 = no rate check): a
  /// change beyond max_rate_deg_s * dt + 3 deg is a jump too (kJump), so that rows each within
  /// max_jump_deg but together no trunk's motion (0 and 25 deg alternating at 90 Hz) are refused.
  /// A trunk flexes at ~100-200 deg/s at most.
  double max_rate_deg_s = 360.0;
  double quaternion_norm_tolerance = 0.05;  ///< |‖q‖ - 1| accepted (then normalised)
  /// A new pose after a jump is accepted once it has held this long (s). Longer than the
  /// controller's input.max_dt_s (0.2 s), so that the controller re-seeds on the gap instead of
  /// turning the jump into elbow motion.
  double relocalisation_holdoff_s = 0.25;
  double max_time_gap_s = 5.0;  ///< a device time further ahead than this is a clock jump (s)
  int rebase_samples = 3;  ///< consecutive samples that establish a new time base after a reset
  /// ... and only once the current time base has been silent this long (s, by arrival): rows
  /// older than the live stream (replays) interleaved with it never become a new base.
  double rebase_silence_s = 0.1;
  /// A row older than this by its device time against arrival is never accepted (s; 0 = no
  /// age check, e.g. for recordings replayed at another speed). Default ~4.5 periods at 90 Hz.
  double max_age_s = 0.05;
  /// How fast the two clocks may drift apart (ppm): the minimum offset is let rise by this.
  double clock_drift_ppm = 500.0;
  /// How far ahead of the stream's clock relation a row may be stamped (s; with the age check
  /// only). Further ahead, it is refused (kTimeJump) until rebase_samples consecutive rows agree
  /// on the new relation (the sender's clock stepped forward): one early time stamp used to
  /// lower the minimum offset and make every later row look stale for (early - max_age_s) /
  /// clock_drift_ppm seconds (100 s for 0.1 s). Also the tolerance by which rows after a
  /// backward step must keep their pace to be taken as the sender's clock set back.
  double max_early_s = 0.02;
};

/// The age of rows from a sender whose clock is not synchronised with ours. offset = arrival -
/// device time; its minimum over the stream is the fastest the link has been (latency + the
/// clocks' difference), so a row's age beyond that minimum is offset - min + (now - arrival).
/// The minimum rises at clock_drift_ppm so that a sender clock running slow is followed.
/// A row's offset more than max_early_s below the minimum is early (stamped ahead of the clock
/// relation the stream has shown): it does not move the minimum unless `confirm` consecutive
/// early rows agree with each other (within max_early_s), which is the sender's clock stepping
/// forward.
class AgeEstimator {
 public:
  struct Estimate {
    double age_s = 0.0;  ///< as of the `now` given (s); 0 for an early row
    bool early = false;  ///< stamped ahead of the clock relation, not (yet) confirmed
  };
  explicit AgeEstimator(double clock_drift_ppm = 500.0, double max_early_s = 0.02, int confirm = 3)
      : drift_(clock_drift_ppm * 1e-6), max_early_s_(max_early_s), confirm_(confirm) {}
  /// The row's age as of now_mono_ns; a row that is not early updates the minimum offset.
  Estimate observe(double device_time_s, int64_t arrival_mono_ns, int64_t now_mono_ns);
  /// A new time base: forget the minimum.
  void reset() {
    have_min_ = false;
    early_count_ = 0;
  }

 private:
  double drift_;
  double max_early_s_;
  int confirm_;
  bool have_min_ = false;
  double min_offset_s_ = 0.0;
  double min_at_s_ = 0.0;  // arrival (monotonic, s) of the row that set the minimum
  int early_count_ = 0;    // consecutive early rows that agree with each other
  double early_offset_s_ = 0.0;
};

/// Stateful checks across samples. A rejected sample does not become the comparison base, with
/// two exceptions, so that a source never gets stuck rejecting:
///   - a jump (SLAM relocalisation): once the new pose has held for relocalisation_holdoff_s it
///     is accepted (samples back at the old pose are accepted at once: a glitch);
///   - a clock reset or jump: rebase_samples consecutive samples on a consistent new time base
///     are accepted as the new base, once the current base has been silent rebase_silence_s.
/// A row that passes becomes the base even if it is too old (kStale): it is the stream's own.
/// Both end with a gap or a backward step in device time, on which the controller re-seeds.
class PoseValidator {
 public:
  explicit PoseValidator(PoseValidatorConfig config = {})
      : config_(config), age_(config.clock_drift_ppm, config.max_early_s, config.rebase_samples) {}
  /// nullopt if accepted (the quaternion is normalised in place), else the reason. now_mono_ns
  /// is when the row is handled (0 = at its arrival): the age check uses it.
  std::optional<Rejection> check(PoseSample& sample, int64_t now_mono_ns = 0);
  void reset() {
    have_last_ = false;
    clock_candidates_ = 0;
    have_pose_candidate_ = false;
    age_.reset();
  }
  /// Another sender is followed: its clock's offset is not the last one's. The last pose stays
  /// the base of the jump check (a new sender must agree with where the trunk was).
  void forget_clock() { age_.reset(); }
  /// The age (s) of the last row that reached the age check.
  double last_age_s() const { return last_age_s_; }

 private:
  bool far(const PoseSample& a, const PoseSample& b) const;

  PoseValidatorConfig config_;
  AgeEstimator age_;
  double last_age_s_ = 0.0;
  bool have_last_ = false;
  PoseSample last_;
  int clock_candidates_ = 0;  // consecutive samples on a new time base
  PoseSample clock_candidate_;
  bool have_pose_candidate_ = false;  // a pose after a jump, waiting for its hold-off
  PoseSample pose_candidate_;
  double pose_candidate_since_s_ = 0.0;
};

}  // namespace ceac::hw
