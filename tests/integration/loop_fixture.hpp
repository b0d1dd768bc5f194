#pragma once
// Shared set-up of the control-loop service tests: the real ceac-tracker and ceac-controller
// processes on the test's own DDS domain, and a test participant that watches their topics.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds_support.hpp"
#include "support.hpp"

namespace ceac::test {

namespace cdds = ceac::dds;

/// Collects every sample of a topic (thread-safe copies).
template <typename TopicT>
class Collector {
 public:
  using Sample = typename TopicT::type;
  explicit Collector(cdds::Participant& p)
      : reader_(p, [this](const Sample& s, const cdds::fdds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex_);
          samples_.push_back(s);
        }) {}
  std::vector<Sample> all() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }
  size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_.size();
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    samples_.clear();
  }
  int32_t matched() const { return reader_.matched(); }

 private:
  mutable std::mutex mutex_;
  std::vector<Sample> samples_;
  cdds::Reader<TopicT> reader_;
};

/// The counters of the newest heartbeat of `service` among `beats` (empty if none yet): what a
/// test waits on instead of sleeping until "the heartbeats caught up".
inline std::map<std::string, uint64_t> latest_counters(const Collector<cdds::HeartbeatTopic>& beats,
                                                       const std::string& service) {
  std::map<std::string, uint64_t> counters;
  uint64_t newest = 0;
  for (const auto& b : beats.all()) {
    if (b.service() != service || (!counters.empty() && b.sequence_number() < newest)) continue;
    newest = b.sequence_number();
    counters.clear();
    for (const auto& c : b.counters()) counters[c.name()] = c.value();
  }
  return counters;
}

/// The sum of the tracker's rejected_* counters in `counters`.
inline uint64_t rejected_total(const std::map<std::string, uint64_t>& counters) {
  uint64_t n = 0;
  for (const auto& [name, value] : counters)
    if (name.rfind("rejected_", 0) == 0) n += value;
  return n;
}

class LoopTest : public ::testing::Test {
 protected:
  int domain() const { return test_domain(); }
  int udp_port() const { return 21000 + domain() * 10; }
  std::string domain_arg() const { return std::to_string(domain()); }

  cdds::ParticipantOptions options() const { return participant_options("test", domain()); }

  std::unique_ptr<Process> start_tracker(std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"--domain", domain_arg(), "--log-level", "debug"};
    // The synthetic participant stands upright at the start: calibrate on the first pose, and
    // keep it in the test's own directory (a restart in a test finds it, as in the lab).
    auto given = [&](const char* flag) {
      return std::find(extra.begin(), extra.end(), flag) != extra.end() ||
             std::find(extra.begin(), extra.end(), "--config") != extra.end();
    };
    if (!given("--calibration-file"))
      args.insert(args.end(), {"--calibration-file", dir_.file("tracker.calibration"),
                               "--calibrate-on-first-pose"});
    // These tests' rows carry made-up times (t0 + k dt, sent on sleeps), not a clock: their age
    // against arrival means nothing (test_tracker_integrity tests ages with real time stamps).
    if (!given("--max-age")) args.insert(args.end(), {"--max-age", "0"});
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(bin("ceac-tracker"), args, dir_.file("tracker.log"));
  }
  std::unique_ptr<Process> start_controller(
      std::vector<std::string> extra = {},
      const std::vector<std::pair<std::string, std::string>>& env = {}) {
    std::vector<std::string> args{"--domain", domain_arg(), "--sim"};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(bin("ceac-controller"), args, dir_.file("controller.log"),
                                     env);
  }
  std::string logs() const {
    return "--- tracker ---\n" + read_file(dir_.file("tracker.log")) + "--- controller ---\n" +
           read_file(dir_.file("controller.log"));
  }

  /// Upright rows at t0 + k dt until `want` angles are published end to end (discovery is not
  /// instantaneous on both sides); `sent` counts the rows.
  static bool send_upright_until_flowing(const UdpSender& udp,
                                         const Collector<cdds::TrunkAngleTopic>& angles, double t0,
                                         double dt, size_t want, int& sent) {
    using namespace std::chrono_literals;
    return eventually(
        [&] {
          udp.send(row(sent, t0 + sent * dt, 0.0));
          ++sent;
          std::this_thread::sleep_for(5ms);
          return angles.size() >= want;
        },
        10s);
  }

  /// A pose row as the lab's reader writes it: index,time,x,y,z,qw,qx,qy,qz, flexion phi (deg).
  static std::string row(uint64_t index, double t, double phi_deg, double x = 0.0) {
    const double h = phi_deg * M_PI / 360.0;
    std::ostringstream s;
    s.precision(12);
    s << index << "," << t << "," << x << ",1.4,0," << std::cos(h) << "," << -std::sin(h) << ",0,0";
    return s.str();
  }

  TempDir dir_;
};

}  // namespace ceac::test
