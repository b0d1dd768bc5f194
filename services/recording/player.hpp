#pragma once
// `ceac play`: republishes a recording on DDS with the topic table's writers, at the original
// timing (receipt times, scaled by `speed`) or as fast as possible.
#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "dds/participant.hpp"

namespace ceac::recording {

struct PlayOptions {
  double speed = 1.0;               ///< time scale (2 = twice as fast); <= 0: as fast as possible
  std::vector<std::string> topics;  ///< topic names to play; empty = all but heartbeats
  double discovery_wait_s = 1.0;    ///< pause after creating the writers, for readers to match
  double ack_timeout_s = 5.0;       ///< wait for reliable readers to acknowledge at the end
};

struct PlayResult {
  std::map<std::string, uint64_t> published;  ///< per topic
  uint64_t undecodable = 0;                   ///< payloads that did not deserialize
  uint64_t unknown_topics = 0;  ///< samples of topics not in the topic table (skipped)
  uint64_t write_failures = 0;  ///< DDS refused the write
  double duration_s = 0.0;
};

/// Plays `db_path` on `participant`; stops early when `stop()` returns true. Throws StoreError /
/// DdsError at start-up.
PlayResult play(dds::Participant& participant, const std::string& db_path,
                const PlayOptions& options, const std::function<bool()>& stop = {});

}  // namespace ceac::recording
