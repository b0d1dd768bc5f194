#pragma once
// Which DDS participant a sample came from, and which one is this process's: the GUID prefix
// that every entity of a participant shares. It tells processes apart where host name and pid
// do not (two Pis flashed from one image, two containers' pid 1).
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <string>

#include "dds/participant.hpp"

namespace ceac::dds {

using ParticipantPrefix = std::array<uint8_t, 12>;

/// The participant of the sample's writer.
inline ParticipantPrefix writer_participant(const fdds::SampleInfo& info) {
  ParticipantPrefix p{};
  std::memcpy(p.data(), info.sample_identity.writer_guid().guidPrefix.value, p.size());
  return p;
}

/// This participant's own prefix.
inline ParticipantPrefix participant_prefix(const Participant& participant) {
  ParticipantPrefix p{};
  std::memcpy(p.data(), participant.native()->guid().guidPrefix.value, p.size());
  return p;
}

/// 24 hex digits, for logs and for code that must not see DDS types (controller::PeerBeat).
inline std::string to_hex(const ParticipantPrefix& p) {
  char hex[2 * 12 + 1];
  for (size_t i = 0; i < p.size(); ++i) std::snprintf(hex + 2 * i, 3, "%02x", p[i]);
  return std::string(hex, 2 * p.size());
}

}  // namespace ceac::dds
