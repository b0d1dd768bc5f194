#pragma once
// Gap detection of the recording (issue 17): a stream (one topic from one writer) that was
// periodic and falls silent for longer than a threshold leaves an explicit gap record, written
// when it resumes, when its service's next instance (a restart: a new writer) publishes it, or
// as an "open" gap when the logger stops before either. Times are the
// logger's receipt times (one clock, the logger's host's wall clock), never the writers' clocks.
// Pure logic: the caller passes the times (tests use a fake clock). Format: docs/data-formats.md.
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ceac::recording {

struct GapConfig {
  /// A silence longer than this many of the stream's own periods (median of its recent
  /// intervals) is a gap ...
  double periods = 5.0;
  /// ... and never one shorter than this (s): the scheduling jitter of a loaded host.
  double min_s = 1.0;
  /// Intervals a stream must have shown before its period is trusted (a stream with fewer is not
  /// watched: one-off samples are not a periodic stream).
  size_t min_intervals = 4;
};

/// One row of table `gaps`.
struct GapRecord {
  int64_t id = 0;  ///< gaps.id (read side)
  /// "silence" (it resumed), "restart" (its service's next instance took over), "open" (never
  /// resumed), "logger" (no logger ran)
  std::string kind;
  std::string topic;        ///< topic name; "" for a logger gap (every topic)
  std::string writer_guid;  ///< writer GUID (32 hex digits); "" for a logger gap
  std::string service;      ///< publishing service (its heartbeat's `service`); "" if unknown
  std::string host;         ///< its heartbeat's `host`; "" if unknown
  int64_t start_ns = 0;     ///< receipt of the last sample before the silence (logger clock)
  /// Receipt of the first sample after it (restart: the new writer's first); open: the logger's
  /// stop.
  int64_t end_ns = 0;
  double period_s = 0;        ///< the stream's period before the silence (median interval, s)
  double threshold_s = 0;     ///< the silence that made it a gap (s)
  int64_t seq_before = 0;     ///< writer sequence number of the last sample before
  int64_t seq_after = 0;      ///< ... of the first sample after; 0 when restart, open, logger
  int64_t samples_lost = -1;  ///< seq_after - seq_before - 1 (not recorded); -1 = unknown
  double duration_s() const { return static_cast<double>(end_ns - start_ns) * 1e-9; }
};

/// The first 24 hex digits of a writer GUID: its participant (its process, usually).
std::string participant_prefix(const std::string& writer_guid);

class GapDetector {
 public:
  explicit GapDetector(GapConfig config = {});

  /// A sample of `topic` from `writer_guid` (its sequence number `seq`) received at
  /// `receipt_ns`. Returns the gap this sample ends, if the silence before it was one.
  std::optional<GapRecord> on_sample(const std::string& topic, const std::string& writer_guid,
                                     int64_t seq, int64_t receipt_ns);
  /// Names the participant `prefix` (from its heartbeats): gaps of its streams carry them. A new
  /// participant with the service and host of a known one is that service restarted: each
  /// stream of the old one ends with a "restart" gap when the new one first publishes its topic
  /// (returned by on_sample, or by take_ready() if it had published before this call), if the
  /// silence was one.
  void describe_participant(const std::string& prefix, const std::string& service,
                            const std::string& host);
  /// Gaps found outside on_sample (restarts): returned once.
  std::vector<GapRecord> take_ready();
  /// The participant said it stops (heartbeat SERVICE_STOPPING): its streams ended, their
  /// silence from now on is no gap.
  void participant_stopped(const std::string& prefix);
  /// Streams silent beyond their threshold at `now_ns` (gaps in progress; for the heartbeat).
  size_t silent(int64_t now_ns) const;
  /// The logger stops at `now_ns`: an "open" gap for every stream silent beyond its threshold.
  /// Forgets all streams.
  std::vector<GapRecord> close(int64_t now_ns);
  size_t streams() const { return streams_.size(); }

 private:
  struct Stream {
    int64_t last_ns = 0, last_seq = 0;
    std::deque<int64_t> intervals_ns;  // the most recent ones
    int64_t first_ns = 0;
    bool ended = false;      // its service said it stops
    bool succeeded = false;  // its service's next instance publishes the topic
  };
  using Key = std::pair<std::string, std::string>;  // (topic, writer)
  bool watched(const Stream& s) const { return s.intervals_ns.size() >= config_.min_intervals; }
  /// The restart gap of `old` (if its silence was one) up to its successor's first sample.
  std::optional<GapRecord> succeed(const Key& old, int64_t successor_first_ns);
  double period_s(const Stream& s) const;
  double threshold_s(const Stream& s) const;
  GapRecord record(const std::string& kind, const std::string& topic, const std::string& guid,
                   const Stream& s) const;

  GapConfig config_;
  std::map<Key, Stream> streams_;
  std::map<std::string, std::pair<std::string, std::string>> participants_;  // -> service, host
  /// (topic, new participant) -> the stream of the restarted service's previous instance.
  std::map<std::pair<std::string, std::string>, Key> successors_;
  std::vector<GapRecord> ready_;
};

}  // namespace ceac::recording
