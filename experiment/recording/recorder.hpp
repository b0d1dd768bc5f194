#pragma once
// The logger's core without DDS: producers (DDS callbacks) only enqueue records into a bounded
// queue; one writer thread commits them to the store in batched transactions at least every
// `commit_period_s`. A full queue drops (and counts) the newest record rather than block a
// producer; a failed commit is counted and reported, and the recorder keeps running.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "recording/gaps.hpp"
#include "recording/store.hpp"

namespace ceac::recording {

struct RecorderConfig {
  double commit_period_s = 0.05;         ///< longest time between commits (s); the contract is 0.1
  size_t max_queued = 2'000'000;         ///< records waiting for the writer before drops start
  size_t max_queued_bytes = 512u << 20;  ///< payload bytes waiting before drops start
  size_t max_batch = 20'000;  ///< records per transaction at most (bounds commit latency)
  /// Topics (topics.id -> name) whose streams are watched for gaps (table `gaps`); empty = none.
  std::map<int64_t, std::string> gap_topics;
  GapConfig gaps;
};

struct RecorderCounters {
  uint64_t received = 0;            ///< records offered by the producers
  uint64_t committed = 0;           ///< rows durably in the store
  uint64_t duplicates = 0;          ///< already stored (same topic, writer, seq)
  uint64_t dropped_queue_full = 0;  ///< refused because the queue was full
  uint64_t write_errors = 0;        ///< failed commits
  uint64_t unstored = 0;            ///< records lost in failed commits
  uint64_t batches = 0;             ///< successful commits
  uint64_t gaps = 0;                ///< gap records stored
  size_t queued = 0;                ///< waiting now
};

class Recorder {
 public:
  /// Called on the writer thread after a failed commit (message) and after the first success
  /// following a failure (empty message).
  using ErrorCallback = std::function<void(const std::string&)>;

  /// Takes ownership of the store's writing; starts the writer thread.
  Recorder(StoreWriter& store, RecorderConfig config = {}, ErrorCallback on_error = {});
  ~Recorder();  ///< commits what is queued, then stops
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Thread-safe, never blocks on SQLite. False if the record was dropped (queue full).
  bool enqueue(Record&& record);
  /// Blocks until everything enqueued so far is committed or failed (tests, benchmarks, exit).
  void flush();
  RecorderCounters counters() const;

  /// Gap detection (RecorderConfig::gap_topics): thread-safe. What a heartbeat of participant
  /// `prefix` says about it: its name, and whether it is stopping (GapDetector).
  void describe_participant(const std::string& prefix, const std::string& service,
                            const std::string& host, bool stopping);
  /// Watched streams silent beyond their threshold at `now_ns` (wall clock).
  size_t silent_streams(int64_t now_ns) const;
  /// The recording ends at `now_ns`: flushes, then stores an "open" gap for every watched stream
  /// still silent. Call once, after the producers have stopped. False if the gaps could not be
  /// stored (counted as a write error).
  bool close_gaps(int64_t now_ns);

 private:
  void run();
  void detect_gaps(const std::vector<Record>& batch);
  void store_gaps(const std::vector<GapRecord>& gaps);

  StoreWriter& store_;
  RecorderConfig config_;
  ErrorCallback on_error_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<Record> queue_;
  size_t queued_bytes_ = 0;
  uint64_t enqueued_ = 0, handled_ = 0;  // records accepted / committed-or-failed
  bool stop_ = false;
  bool failing_ = false;
  bool flush_requested_ = false;
  RecorderCounters counters_;
  mutable std::mutex gaps_mutex_;  // the detector: writer thread, heartbeat callbacks, counters
  GapDetector detector_;
  std::thread thread_;
};

}  // namespace ceac::recording
