#pragma once
// Another controller on the domain: ceac-controller heartbeats from another DDS participant.
// Pure (no DDS): the controller's heartbeat reader hands each beat over (InboundQueue) and the
// loop asks for the verdict every iteration.
//
// The rule (docs/control.md "A second controller"): the instance started later yields: it holds
// its motor stopped while an older instance is alive, and resumes (re-seeded, as after a
// dropout) once that one stops or falls silent. The older one keeps driving and reports the
// other. Two started within kStartMargin of each other both yield: neither can tell reliably
// which came first, and a stopped elbow is the safe state.
#include <cstdint>
#include <map>
#include <string>
#include <utility>

namespace ceac::controller {

/// One heartbeat of a ceac-controller, as heard.
struct PeerBeat {
  /// Who sent it: its DDS participant (the writer's GUID prefix, as text). Not (host, pid): two
  /// Pis flashed from one image share a host name, and their boot-started services can share a
  /// pid, as can two containers' pid 1; DDS tells its participants apart or could not connect
  /// them at all.
  std::string instance;
  std::string host;  ///< for the operator: where it runs
  uint32_t pid = 0;
  int64_t uptime_ns = 0;      ///< the sender's time since its start, at sending (ns)
  bool stopping = false;      ///< its last beat (SERVICE_STOPPING)
  int64_t heard_mono_ns = 0;  ///< when it arrived here (monotonic ns)
};

class PeerWatch {
 public:
  /// Uptimes closer than this cannot be ordered (clock rates, heartbeat latency): both yield.
  static constexpr int64_t kStartMargin_ns = 1'000'000'000;

  /// `self_instance`: this process's PeerBeat::instance. `live_for_ns`: a peer silent for longer
  /// is gone (the monitor's missing time, 1.5 s).
  PeerWatch(std::string self_instance, int64_t live_for_ns)
      : self_instance_(std::move(self_instance)), live_for_ns_(live_for_ns) {}

  /// This process's own beats (its own instance) are ignored.
  void heard(const PeerBeat& beat) {
    if (beat.instance == self_instance_) return;
    auto [it, added] = peers_.try_emplace(beat.instance);
    if (added) ++instances_seen_;
    it->second = beat;
  }

  struct Verdict {
    size_t live_others = 0;  ///< other controllers alive now
    bool yield = false;      ///< one of them started earlier: this one must not drive
    std::string detail;      ///< for the status; empty when alone
  };

  /// `self_uptime_ns`: this process's time since its start, now.
  Verdict check(int64_t now_mono_ns, int64_t self_uptime_ns) {
    Verdict v;
    if (peers_.empty()) return v;
    std::string older, younger;
    for (auto it = peers_.begin(); it != peers_.end();) {
      const PeerBeat& p = it->second;
      const int64_t silent_ns = now_mono_ns - p.heard_mono_ns;
      if (silent_ns > 20 * live_for_ns_) {  // long gone: forget (the count stays)
        it = peers_.erase(it);
        continue;
      }
      if (!p.stopping && silent_ns <= live_for_ns_) {
        ++v.live_others;
        const std::string who = p.host + " pid " + std::to_string(p.pid);
        // Its uptime now, against ours: unless we are older by the margin, it counts as older.
        if (p.uptime_ns + silent_ns + kStartMargin_ns > self_uptime_ns)
          older += (older.empty() ? "" : ", ") + who;
        else
          younger += (younger.empty() ? "" : ", ") + who;
      }
      ++it;
    }
    if (v.live_others == 0) return v;
    v.yield = !older.empty();
    v.detail = "duplicate controller on this domain: ";
    if (v.yield)
      v.detail += "ceac-controller on " + older +
                  " started before this one (or at the same time); this one holds its motor "
                  "stopped until it is gone";
    else
      v.detail += "ceac-controller on " + younger +
                  " started later and holds its motor stopped; this one keeps driving";
    return v;
  }

  /// Other controller instances heard since the start: the duplicate_controller counter.
  uint64_t instances_seen() const { return instances_seen_; }

 private:
  std::string self_instance_;
  int64_t live_for_ns_;
  std::map<std::string, PeerBeat> peers_;  // by instance
  uint64_t instances_seen_ = 0;
};

}  // namespace ceac::controller
