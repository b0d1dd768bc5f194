#pragma once
// Puts other hosts' DDS source timestamps on the reference host's clock (the laptop) for
// `ceac export`, from what the recording holds: heartbeats say which host each writer
// participant is on (writer GUID prefix -> Heartbeat.host), ClockOffset samples from the
// reference ceac-clock say how far each host's clock was off, when (docs/recording.md).
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clock/clock_offset.hpp"
#include "recording/store.hpp"

namespace ceac::recording {

class ClockCorrection {
 public:
  /// Reads the recording's heartbeats and clock offsets. Never throws for missing data: a
  /// recording without ClockOffset samples corrects nothing (and says so in summary()).
  static ClockCorrection load(const StoreReader& store);

  /// source_ns of a sample by `writer_guid` (32 hex digits) on the reference clock.
  int64_t to_reference_ns(const std::string& writer_guid, int64_t source_ns) const;
  /// The largest |offset| of any host (ns): how far to widen a source-time query.
  int64_t max_abs_offset_ns() const;
  const std::string& reference_host() const { return reference_host_; }
  /// Per host: samples, offset range; hosts with writers but no offset; for export.json.
  nlohmann::json summary() const;
  /// Hosts whose writers are in the recording but whose clock offset is not.
  std::vector<std::string> unmeasured_hosts() const;

 private:
  std::string reference_host_;
  std::map<std::string, std::string> prefix_host_;  // 24 hex digits -> host
  std::map<std::string, clock::OffsetTimeline> timelines_;
};

}  // namespace ceac::recording
