#pragma once
// Loop-health monitor core: subscribes to every topic of the table and keeps, per topic, rate,
// inter-arrival jitter, source-to-receipt latency and missed deadlines, per service its last
// heartbeat (per instance: service, host, pid, DDS participant), and per host its clock offset
// (its own clock probe, dds/clock_probe.hpp) and whether it is reachable. Front-ends: `ceac
// monitor` (live table, or --json).
//
// Latency across hosts is source timestamp (the writer's clock) -> receipt (this clock): it is
// corrected by the writer's host's measured offset. A sample from a host whose offset is not
// measured is not mixed into the figures; it is counted (latency_unknown_clock) and warned
// about, never dropped silently.
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dds/participant.hpp"

namespace ceac::dds {

struct MonitorOptions {
  bool probe_clocks = true;     ///< send clock probes to every host's ceac-clock
  double probe_period_s = 1.0;  ///< one probe per host per period (s)
  /// |offset| above this is warned about (ms): 2 ms is twice the control path's own latency
  /// (docs/benchmarks.md), above which uncorrected cross-host figures mean nothing.
  double clock_warn_ms = 2.0;
  double missing_after_s = 1.5;       ///< heartbeat silence that makes a service missing (s)
  double probe_silent_after_s = 3.0;  ///< no probe answer for this long: the probe is silent (s)
  std::string self_host;              ///< this host's name; empty = its hostname
};

struct TopicStats {
  std::string topic;
  uint64_t samples = 0;
  uint64_t deadline_missed = 0;  ///< requested-deadline misses seen by the monitor's reader
  /// Mean over the observation window while samples flow; 0 once the topic has been silent
  /// for five of its periods (at least 1 s).
  double rate_hz = 0.0;
  double jitter_p50_ms = 0.0;  ///< |inter-arrival - mean inter-arrival|, percentiles (ms)
  double jitter_p99_ms = 0.0;
  double latency_p50_us = 0.0;  ///< DDS source timestamp -> receipt, clock-corrected (us)
  double latency_p99_us = 0.0;
  double latency_max_us = 0.0;
  uint64_t latency_samples = 0;    ///< samples in the latency figures (of the kept window)
  uint64_t latency_corrected = 0;  ///< of those, from another host, corrected by its offset
  uint64_t latency_negative = 0;   ///< of those, below 0 (within the offset's uncertainty); kept
  /// Samples from a host whose clock offset is not measured: not in the figures.
  uint64_t latency_unknown_clock = 0;
  double latency_unknown_clock_p50_us = 0.0;  ///< their raw (uncorrected) median (us)
  double last_age_s = -1.0;                   ///< since the last sample (s); -1 if none
  int32_t writers = 0;                        ///< matched publications
};

struct ServiceHealth {
  std::string service;
  std::string host;
  uint32_t pid = 0;
  /// starting, ok, degraded, fault, stopping; missing (its host still answers: it died or
  /// hangs); unreachable (its whole host went silent: the link, most likely)
  std::string status;
  std::string detail;
  bool stale = false;  ///< detail and counters are the last ones heard, age_s ago
  /// Another instance of this service (another host, pid or DDS participant) is alive too and
  /// their heartbeats overlap: two controllers on one domain. A failure (Monitor::failures()).
  bool duplicate = false;
  uint64_t beats = 0;
  double age_s = 0.0;  ///< since the last heartbeat (s)
  std::map<std::string, uint64_t> counters;
  double loop_period_mean_s = 0, loop_period_p99_s = 0, loop_period_max_s = 0;
  uint64_t loop_iterations = 0, loop_overruns = 0;
};

struct HostView {
  std::string host;
  bool self = false;  ///< the monitor's own host (its clock is the reference)
  /// ok; degraded (some of its services missing); unreachable (all silent, probe too)
  std::string state;
  size_t services = 0, services_alive = 0;
  bool probed = false;         ///< its ceac-clock has answered
  bool probe_silent = false;   ///< ... but not for probe_silent_after_s
  double probe_age_s = -1.0;   ///< since its last answer (s)
  int64_t offset_ns = 0;       ///< its clock - this clock (probed, or 0 for self)
  int64_t round_trip_ns = 0;   ///< of the probe behind offset_ns
  bool clock_known = false;    ///< offset_ns is measured (or this host)
  bool clock_warning = false;  ///< |offset| > clock_warn_ms, or not measured
  std::string clock_note;      ///< e.g. "40.000 ms ahead of ceac-monitor's host"
};

/// A service's heartbeats came back after a silence: what happened meanwhile.
struct LinkEvent {
  std::string service, host;
  /// outage (its host was silent: the link); stall (only it was silent); restarted (new pid)
  std::string kind;
  double silent_s = 0.0;
  uint64_t beats_lost = 0;                         ///< heartbeat sequence numbers skipped
  std::map<std::string, uint64_t> counter_deltas;  ///< counters that rose across the silence
  std::string status_before, detail_before, status_after, detail_after;
  /// The last stop reason known: the detail on return if still stopped, else the reason the
  /// running controller keeps in its detail (contracts::running_detail), else "unknown".
  std::string last_stop_reason;
  int64_t returned_wall_ns = 0;
};

class Monitor {
 public:
  /// Throws DdsError if a reader cannot be created.
  explicit Monitor(Participant& participant, MonitorOptions options = MonitorOptions());
  ~Monitor();

  std::vector<TopicStats> topics() const;
  /// One per instance: (service, host, pid, DDS participant). A new instance of a service on a
  /// host whose previous one went silent or stopped replaces it (a restart: one row, a
  /// "restarted" return).
  std::vector<ServiceHealth> services() const;
  std::vector<HostView> hosts() const;
  /// Returns of silent services, oldest first (the last 50).
  std::vector<LinkEvent> events() const;
  /// What the operator must see: clock offsets over the threshold, unmeasured clocks with
  /// cross-host samples, unreachable hosts, missing services.
  std::vector<std::string> warnings() const;
  /// What makes the picture wrong, not only degraded: a service name alive in more than one
  /// process (one line per such service); a service whose every row is missing or unreachable
  /// (a restarted one's old row is not: another row of it is alive); a live service reporting
  /// fault. In the JSON as "failures" (and "ok": false); warnings() begins with them.
  std::vector<std::string> failures() const;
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
