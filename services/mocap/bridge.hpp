#pragma once
// The ceac-mocap bridge logic, without DDS: NatNet datagrams (or CSV rows) -> pen-tip samples in
// the task frame, with every refused datagram counted by kind. The UDP socket is a thin wrapper
// here because the bridge needs each datagram's parse outcome (NatNetSource only counts a total).
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "mocap/mocap_source.hpp"
#include "mocap/natnet.hpp"

namespace ceac::mocap {

/// Why a datagram was refused (heartbeat counters "bad_packets_<kind>").
enum class BadPacket {
  kShortHeader,     ///< fewer than the 4 header bytes
  kLengthMismatch,  ///< header announces more payload than the datagram holds
  kTruncated,       ///< a section runs past the payload (or a name is unterminated)
  kBadCount,        ///< a negative count or one whose elements cannot fit
  kOther,           ///< any other refusal of the parser
};
constexpr size_t kBadPacketKinds = 5;
const char* to_string(BadPacket kind);
/// Maps a parser refusal (NatNetParse::error) to its kind.
BadPacket classify_natnet_error(const std::string& error);

struct BridgeOptions {
  /// Bitstream version Motive streams; nullopt = not known yet (each datagram is read as 4.1+,
  /// Motive 3.x's default, or else as 3.x/4.0). set_natnet_version() updates it.
  std::optional<hw::mocap::NatNetVersion> natnet_version = hw::mocap::NatNetVersion{3, 0};
  int pen_rigid_body_id = 1;  ///< Motive's streaming id of the pen rigid body
  /// Pen rigid body by its Motive name (resolved through the model definitions); empty = by id.
  std::string pen_rigid_body_name;
  Eigen::Vector3d pen_tip_offset_m{0, 0, 0};  ///< pen tip in the pen body frame (m)
  /// Fixed rigid transform motion-capture frame -> task (screen) frame, applied to the pen tip.
  Eigen::Isometry3d mocap_to_task = Eigen::Isometry3d::Identity();
};

/// Counters of the bridge (monotonic, for the heartbeat).
struct BridgeCounters {
  uint64_t datagrams = 0;       ///< every datagram received
  uint64_t frames_in = 0;       ///< valid frames of data (or CSV rows)
  uint64_t other_messages = 0;  ///< well-formed NatNet messages of another id (ignored)
  uint64_t bad_packets = 0;     ///< refused datagrams, all kinds
  std::array<uint64_t, kBadPacketKinds> bad_by_kind{};
  uint64_t pen_missing = 0;     ///< frames whose pen body is absent or untracked (pen_valid false)
  uint64_t pen_untracked = 0;   ///< ... of which the body was present but not tracked
  uint64_t pen_unresolved = 0;  ///< ... of which the pen's name is not (yet) in the model defs
  uint64_t models_changed = 0;  ///< frames flagging "tracked models changed"
  std::string last_error;       ///< the last refusal, for the log

  std::map<std::string, uint64_t> as_map() const;
};

class Bridge {
 public:
  explicit Bridge(BridgeOptions options);

  /// One NatNet datagram received at arrival_wall_ns; a sample in the task frame if it was a
  /// frame of data (pen_valid false when the pen is missing), nullopt otherwise (counted).
  std::optional<hw::mocap::MocapSample> ingest_datagram(const uint8_t* data, size_t size,
                                                        int64_t arrival_wall_ns);
  /// A sample from another source (CSV replay) into the task frame (counted as a frame in).
  hw::mocap::MocapSample ingest_sample(hw::mocap::MocapSample sample);

  const BridgeCounters& counters() const { return counters_; }
  const BridgeOptions& options() const { return options_; }

  /// The version learnt from the server (or nullopt while unknown).
  void set_natnet_version(const std::optional<hw::mocap::NatNetVersion>& version);
  /// Resolves pen_rigid_body_name against the server's model definitions.
  void set_model_defs(const hw::mocap::NatNetModelDefs& defs);
  /// The pen's streaming id in use (nullopt while its name is unresolved).
  std::optional<int32_t> pen_id() const { return pen_id_; }
  /// True once per frame that flagged "tracked models changed" (the caller re-requests defs).
  bool take_models_changed() { return std::exchange(models_changed_, false); }

 private:
  BridgeOptions options_;
  BridgeCounters counters_;
  std::optional<int32_t> pen_id_;
  bool models_changed_ = false;
};

/// Paces replayed samples at `speed` x real time (speed <= 0: as fast as possible) and rebases
/// their sample time onto the wall clock at which they are due, so sample and publish times agree.
class ReplayPacer {
 public:
  explicit ReplayPacer(double speed) : speed_(speed) {}
  /// Monotonic time (ns) at which the sample is due; rewrites sample.sample_time_ns.
  int64_t schedule(hw::mocap::MocapSample& sample, int64_t now_mono_ns, int64_t now_wall_ns);

 private:
  double speed_;
  bool started_ = false;
  int64_t first_sample_ns_ = 0, start_mono_ns_ = 0, start_wall_ns_ = 0;
};

}  // namespace ceac::mocap
