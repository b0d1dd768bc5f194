#pragma once
// The real ceac-logger under test, and its heartbeat counters seen on DDS.
#include <map>
#include <mutex>
#include <optional>

#include "dds/endpoint.hpp"
#include "dds_support.hpp"
#include "support.hpp"

namespace ceac::test {

/// Latest ceac-logger heartbeat (status, detail, counters).
class LoggerHealth {
 public:
  explicit LoggerHealth(dds::Participant& p)
      : reader_(p, [this](const msg::Heartbeat& b, const dds::fdds::SampleInfo&) {
          if (b.service() != "ceac-logger") return;
          std::lock_guard<std::mutex> lock(mutex_);
          last_ = b;
          if (b.status() == msg::SERVICE_FAULT) last_fault_ = b;
          for (const auto& c : b.counters()) counters_[c.name()] = c.value();
        }) {}
  uint64_t counter(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = counters_.find(name);
    return it == counters_.end() ? 0 : it->second;
  }
  std::optional<msg::Heartbeat> last() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_;
  }
  /// The newest FAULT heartbeat seen (a later STOPPING one does not hide it).
  std::optional<msg::Heartbeat> last_fault() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_fault_;
  }
  bool ok() const {
    auto b = last();
    return b && b->status() == msg::SERVICE_OK;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<msg::Heartbeat> last_;
  std::optional<msg::Heartbeat> last_fault_;
  std::map<std::string, uint64_t> counters_;
  dds::Reader<dds::HeartbeatTopic> reader_;
};

inline dds::Participant make_participant(const std::string& name) {
  return dds::Participant(participant_options(name));
}

template <typename W>
bool matched(const W& writer) {
  return eventually([&] { return writer.matched() >= 1; }, std::chrono::seconds(10));
}

}  // namespace ceac::test
