#pragma once
// Loop-health monitor core: subscribes to every topic of the table and keeps, per topic, rate,
// inter-arrival jitter, source-to-receipt latency and missed deadlines, and per service its last
// heartbeat. Front-ends: `ceac monitor` (live table, or --json).
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dds/participant.hpp"

namespace ceac::dds {

struct TopicStats {
  std::string topic;
  uint64_t samples = 0;
  uint64_t deadline_missed = 0;  ///< requested-deadline misses seen by the monitor's reader
  double rate_hz = 0.0;          ///< over the observation window
  double jitter_p50_ms = 0.0;    ///< |inter-arrival - mean inter-arrival|, percentiles (ms)
  double jitter_p99_ms = 0.0;
  double latency_p50_us = 0.0;  ///< DDS source timestamp -> receipt (us)
  double latency_p99_us = 0.0;
  double latency_max_us = 0.0;
  double last_age_s = -1.0;  ///< since the last sample (s); -1 if none
  int32_t writers = 0;       ///< matched publications
};

struct ServiceHealth {
  std::string service;
  std::string host;
  uint32_t pid = 0;
  std::string status;  ///< starting, ok, degraded, fault, stopping, missing
  std::string detail;
  uint64_t beats = 0;
  double age_s = 0.0;  ///< since the last heartbeat (s)
  std::map<std::string, uint64_t> counters;
  double loop_period_mean_s = 0, loop_period_p99_s = 0, loop_period_max_s = 0;
  uint64_t loop_iterations = 0, loop_overruns = 0;
};

class Monitor {
 public:
  /// Throws DdsError if a reader cannot be created.
  explicit Monitor(Participant& participant);
  ~Monitor();

  std::vector<TopicStats> topics() const;
  std::vector<ServiceHealth> services() const;
  /// The whole picture as one JSON document (the --json output).
  nlohmann::json to_json() const;
  /// A terminal table.
  std::string to_table() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

const char* to_string_status(int service_status);

}  // namespace ceac::dds
