#include "bridge.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace ceac::mocap {

const char* to_string(BadPacket kind) {
  switch (kind) {
    case BadPacket::kShortHeader:
      return "short_header";
    case BadPacket::kLengthMismatch:
      return "length_mismatch";
    case BadPacket::kTruncated:
      return "truncated";
    case BadPacket::kBadCount:
      return "bad_count";
    case BadPacket::kOther:
      return "other";
  }
  return "other";
}

BadPacket classify_natnet_error(const std::string& error) {
  // The parser's messages (hw/mocap/natnet.cpp) are the contract; an unknown one is "other".
  if (error.find("shorter than its 4-byte header") != std::string::npos)
    return BadPacket::kShortHeader;
  if (error.find("header announces") != std::string::npos) return BadPacket::kLengthMismatch;
  if (error.find(": bad ") != std::string::npos) return BadPacket::kBadCount;
  if (error.find("truncated") != std::string::npos ||
      error.find("unterminated") != std::string::npos)
    return BadPacket::kTruncated;
  return BadPacket::kOther;
}

std::map<std::string, uint64_t> BridgeCounters::as_map() const {
  std::map<std::string, uint64_t> m{
      {"datagrams", datagrams},           {"frames_in", frames_in},
      {"other_messages", other_messages}, {"bad_packets", bad_packets},
      {"pen_missing", pen_missing},       {"pen_untracked", pen_untracked},
      {"pen_unresolved", pen_unresolved}, {"models_changed", models_changed}};
  for (size_t k = 0; k < kBadPacketKinds; ++k)
    m[std::string("bad_packets_") + to_string(static_cast<BadPacket>(k))] = bad_by_kind[k];
  return m;
}

Bridge::Bridge(BridgeOptions options) : options_(std::move(options)) {
  if (options_.pen_rigid_body_name.empty()) pen_id_ = options_.pen_rigid_body_id;
}

void Bridge::set_natnet_version(const std::optional<hw::mocap::NatNetVersion>& version) {
  options_.natnet_version = version;
}

void Bridge::set_model_defs(const hw::mocap::NatNetModelDefs& defs) {
  if (options_.pen_rigid_body_name.empty()) return;
  pen_id_ = defs.find_id(options_.pen_rigid_body_name);
}

std::optional<hw::mocap::MocapSample> Bridge::ingest_datagram(const uint8_t* data, size_t size,
                                                              int64_t arrival_wall_ns) {
  ++counters_.datagrams;
  using hw::mocap::NatNetVersion;
  hw::mocap::NatNetParse parsed = hw::mocap::parse_natnet_packet(
      data, size, options_.natnet_version.value_or(NatNetVersion{4, 1}));
  if (!options_.natnet_version && !parsed.frame && !parsed.other_message) {
    // Version not known yet (no server reply): Motive 3.x's default first, then the 3.x layout.
    auto older = hw::mocap::parse_natnet_packet(data, size, NatNetVersion{3, 1});
    if (older.frame) parsed = std::move(older);
  }
  if (parsed.other_message) {
    ++counters_.other_messages;
    return std::nullopt;
  }
  if (!parsed.frame) {
    ++counters_.bad_packets;
    ++counters_.bad_by_kind[static_cast<size_t>(classify_natnet_error(parsed.error))];
    counters_.last_error = parsed.error;
    return std::nullopt;
  }
  ++counters_.frames_in;
  hw::mocap::MocapSample s;
  s.frame = parsed.frame->frame_number;
  s.sample_time_ns = arrival_wall_ns;  // Motive's clock is not ours: time of arrival
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (parsed.frame->models_changed) {
    ++counters_.models_changed;
    models_changed_ = true;
  }
  const hw::mocap::NatNetRigidBody* pen = pen_id_ ? parsed.frame->find(*pen_id_) : nullptr;
  s.pen_valid = pen != nullptr && pen->tracked && pen->position.allFinite() &&
                pen->orientation.coeffs().allFinite() && pen->orientation.norm() > 0.5f;
  if (s.pen_valid) {
    const Eigen::Quaterniond q = pen->orientation.cast<double>().normalized();
    const Eigen::Vector3d tip = pen->position.cast<double>() + q * options_.pen_tip_offset_m;
    s.pen_m = options_.mocap_to_task * tip;
  } else {
    // Never a stale or zero position that a consumer could mistake for a real one.
    s.pen_m = {nan, nan, nan};
    ++counters_.pen_missing;
    if (pen != nullptr) ++counters_.pen_untracked;
    if (!pen_id_) ++counters_.pen_unresolved;
  }
  return s;
}

hw::mocap::MocapSample Bridge::ingest_sample(hw::mocap::MocapSample s) {
  ++counters_.frames_in;
  if (s.pen_valid && s.pen_m.allFinite()) {
    s.pen_m = options_.mocap_to_task * s.pen_m;
  } else {
    s.pen_valid = false;
    s.pen_m.setConstant(std::numeric_limits<double>::quiet_NaN());
    ++counters_.pen_missing;
  }
  return s;
}

int64_t ReplayPacer::schedule(hw::mocap::MocapSample& sample, int64_t now_mono_ns,
                              int64_t now_wall_ns) {
  if (!started_) {
    started_ = true;
    first_sample_ns_ = sample.sample_time_ns;
    start_mono_ns_ = now_mono_ns;
    start_wall_ns_ = now_wall_ns;
  }
  if (speed_ <= 0.0) {
    sample.sample_time_ns = now_wall_ns;
    return now_mono_ns;
  }
  const auto offset_ns =
      static_cast<int64_t>(static_cast<double>(sample.sample_time_ns - first_sample_ns_) / speed_);
  sample.sample_time_ns = start_wall_ns_ + offset_ns;
  return start_mono_ns_ + offset_ns;
}

}  // namespace ceac::mocap
