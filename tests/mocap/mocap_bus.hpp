#pragma once
// A test's view of ceac-mocap over DDS: every MocapFrame it publishes and the counters of its
// latest heartbeat, on a participant of the test's domain.
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "dds_support.hpp"

namespace ceac::test {

struct MocapBus {
  MocapBus(int domain, const std::string& name) : participant(participant_options(name, domain)) {}
  uint64_t counter(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = counters.find(name);
    return it == counters.end() ? 0 : it->second;
  }
  /// A ceac-mocap heartbeat with counters has arrived.
  bool heard() {
    std::lock_guard<std::mutex> lock(mutex);
    return !counters.empty();
  }
  size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return frames.size();
  }
  /// Frames with a valid pen.
  size_t valid() {
    std::lock_guard<std::mutex> lock(mutex);
    size_t n = 0;
    for (const auto& f : frames) n += f.pen_valid() ? 1 : 0;
    return n;
  }

  dds::Participant participant;
  std::mutex mutex;  // frames and counters
  std::vector<msg::MocapFrame> frames;
  std::map<std::string, uint64_t> counters;
  dds::Reader<dds::MocapFrameTopic> frame_reader{
      participant, [this](const msg::MocapFrame& f, const dds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        frames.push_back(f);
      }};
  dds::Reader<dds::HeartbeatTopic> health{
      participant, [this](const msg::Heartbeat& h, const dds::fdds::SampleInfo&) {
        if (h.service() != "ceac-mocap") return;
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& c : h.counters()) counters[c.name()] = c.value();
      }};
};

}  // namespace ceac::test
