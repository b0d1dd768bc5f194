#pragma once
// `ceac play`: republishes a recording on DDS with the topic table's writers, at the original
// timing (receipt times, scaled by `speed`) or as fast as possible.
#include <atomic>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "dds/participant.hpp"

namespace ceac::recording {

/// The control-path topics: what a live controller consumes (ceac/trunk/angle, whose followed
/// source drives the elbow, and ceac/controller/parameters, its mode and gains) and what the
/// tracker consumes (ceac/tracker/command: a replayed "calibrate" re-zeroes the live trunk
/// angle). Replayed on a domain with a real controller, they could move the elbow: a
/// controller's source lock follows another source once its tracker has been silent for 1 s.
const std::vector<std::string>& control_topics();
bool is_control_topic(const std::string& name);

/// The service name of the controller's heartbeats (ceac/health/heartbeat).
inline constexpr const char* kControllerService = "ceac-controller";

struct PlayOptions {
  double speed = 1.0;  ///< time scale (2 = twice as fast); 0: as fast as possible
  /// Topic names to play; empty = every recorded topic but heartbeats and control_topics().
  /// Naming a control-path topic here is the opt-in to play it.
  std::vector<std::string> topics;
  bool control_topics = false;    ///< also play the recorded control-path topics
  double discovery_wait_s = 1.0;  ///< pause after creating the writers, for readers to match
  double ack_timeout_s = 5.0;     ///< wait for reliable readers to acknowledge at the end
  /// Before a control-path topic is played: listen this long for live controllers (their
  /// heartbeat is every 0.5 s; discovery on a LAN takes well under a second).
  double controller_wait_s = 2.0;
};

/// A controller heard on the domain: its heartbeat, and the backend of the elbow states its
/// participant publishes ("" = none heard). The heartbeat does not say sim or real; the elbow
/// state (ceac/elbow/state, `backend`) does, so only "sim" counts as simulated.
struct LiveController {
  std::string host;
  uint32_t pid = 0;
  std::string backend;
  bool simulated() const { return backend == "sim"; }
  std::string describe() const;
};

/// Thrown by play() before anything is published: a control-path topic was asked for and a
/// controller that is not known to be simulated is live on the domain.
class LiveControllerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlayResult {
  std::map<std::string, uint64_t> published;  ///< per topic
  uint64_t undecodable = 0;                   ///< payloads that did not deserialize
  uint64_t unknown_topics = 0;  ///< samples of topics not in the topic table (skipped)
  uint64_t write_failures = 0;  ///< DDS refused the write
  double duration_s = 0.0;
  /// Non-empty: play stopped early because a controller not known to be simulated appeared
  /// on the domain while control-path topics were playing (what was heard).
  std::string stopped_for_controller;
  /// Recorded control-path topics left out of the default set (not asked for).
  std::vector<std::string> control_topics_left_out;
};

/// Plays `db_path` on `participant`; stops early when `stop()` returns true. Throws StoreError /
/// DdsError at start-up, LiveControllerError when control-path topics would be played with a
/// live controller that is not simulated on the domain (heard for `controller_wait_s` first,
/// and watched during the play, which stops if one appears).
PlayResult play(dds::Participant& participant, const std::string& db_path,
                const PlayOptions& options, const std::function<bool()>& stop = {});

}  // namespace ceac::recording
