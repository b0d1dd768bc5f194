#pragma once
// The whole stack as real processes on the test's own DDS domain: ceac-tracker (UDP from the
// simulated participant), ceac-controller --sim (prosthesis only), ceac-task --headless and
// ceac-sim; this process plays the protocol runner (TaskCommand) and watches the topics.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds_support.hpp"
#include "support.hpp"
#include "util/clock.hpp"

namespace ceac::test {

namespace cdds = ceac::dds;

/// Every sample of a topic with its arrival time (monotonic ns).
template <typename TopicT>
class Recorder {
 public:
  using Sample = typename TopicT::type;
  explicit Recorder(cdds::Participant& p)
      : reader_(p, [this](const Sample& s, const cdds::fdds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex_);
          samples_.push_back({s, util::monotonic_ns()});
        }) {}
  struct Entry {
    Sample sample;
    int64_t arrival_ns;
  };
  std::vector<Entry> all() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }
  template <typename Pred>
  bool any(Pred pred) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& e : samples_)
      if (pred(e.sample)) return true;
    return false;
  }
  int32_t matched() const { return reader_.matched(); }

 private:
  mutable std::mutex mutex_;
  std::vector<Entry> samples_;
  cdds::Reader<TopicT> reader_;
};

/// ceac-sim's heartbeat reports counter `name` at `value` or more.
inline bool sim_counter_reached(const Recorder<cdds::HeartbeatTopic>& beats,
                                const std::string& name, uint64_t value) {
  return beats.any([&](const msg::Heartbeat& h) {
    if (h.service() != "ceac-sim") return false;
    for (const auto& c : h.counters())
      if (c.name() == name && c.value() >= value) return true;
    return false;
  });
}

class StackTest : public ::testing::Test {
 protected:
  int domain() const { return test_domain(); }
  int udp_port() const { return 23000 + domain() * 10; }  // unique per test domain
  std::string d() const { return std::to_string(domain()); }

  cdds::ParticipantOptions options() const { return participant_options("test-runner", domain()); }

  /// Starts the stack. The task server's display is small (fast headless rendering).
  void start_stack(const std::string& arm, double dwell_s = 2.0) {
    write_file(dir_.file("task.yaml"),
               "reaching:\n  dwell_s: " + std::to_string(dwell_s) +
                   "\ndisplay:\n  width_px: 320\n  height_px: 240\n  px_per_m: 500\n"
                   "output:\n  video: false\nheartbeat_period_s: 0.2\n");
    tracker_ = std::make_unique<Process>(
        bin("ceac-tracker"),
        std::vector<std::string>{"--source", "udp", "--port", std::to_string(udp_port()),
                                 "--domain", d(), "--calibration-file", "none",
                                 "--calibrate-on-first-pose"},
        dir_.file("tracker.log"));
    if (arm == "prosthesis")
      controller_ = std::make_unique<Process>(bin("ceac-controller"),
                                              std::vector<std::string>{"--sim", "--domain", d()},
                                              dir_.file("controller.log"));
    task_ = std::make_unique<Process>(
        bin("ceac-task"),
        std::vector<std::string>{"--config", dir_.file("task.yaml"), "--headless", "--output",
                                 dir_.file("out"), "--domain", d(), "--log-level", "info"},
        dir_.file("task.log"));
    sim_ = std::make_unique<Process>(
        bin("ceac-sim"),
        std::vector<std::string>{"--arm", arm, "--tracker-port", std::to_string(udp_port()),
                                 "--domain", d(), "--seed", "1"},
        dir_.file("sim.log"));
  }

  std::string logs() const {
    std::string s;
    for (const char* name : {"tracker", "controller", "task", "sim"})
      s += std::string("--- ") + name + " ---\n" + read_file(dir_.file(std::string(name) + ".log"));
    return s;
  }

  void TearDown() override {
    // SIGTERM first: the services stop cleanly (the controller stops the motor).
    for (auto* p : {sim_.get(), task_.get(), controller_.get(), tracker_.get()})
      if (p) p->kill(SIGTERM);
    for (auto* p : {sim_.get(), task_.get(), controller_.get(), tracker_.get()})
      if (p) p->wait(std::chrono::milliseconds(3000));
  }

  TempDir dir_;
  std::unique_ptr<Process> tracker_, controller_, task_, sim_;
};

}  // namespace ceac::test
