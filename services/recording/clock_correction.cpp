#include "recording/clock_correction.hpp"

#include <algorithm>
#include <cstdlib>
#include <set>

#include "recording/codec.hpp"

namespace ceac::recording {

ClockCorrection ClockCorrection::load(const StoreReader& store) {
  ClockCorrection c;
  {
    Codec<dds::HeartbeatTopic> codec;
    SampleQuery q;
    q.topics = {dds::HeartbeatTopic::name};
    store.for_each(q, [&](const TopicRow&, const Record& r) {
      msg::Heartbeat h;
      if (r.writer_guid.size() >= 24 && codec.deserialize(r.payload, h))
        c.prefix_host_[r.writer_guid.substr(0, 24)] = h.host();
      return true;
    });
  }
  {
    Codec<dds::ClockOffsetTopic> codec;
    SampleQuery q;
    q.topics = {dds::ClockOffsetTopic::name};
    store.for_each(q, [&](const TopicRow&, const Record& r) {
      msg::ClockOffset o;
      if (!codec.deserialize(r.payload, o)) return true;
      if (c.reference_host_.empty()) c.reference_host_ = o.reference_host();
      // One reference: estimates against another reference clock would mix two clocks.
      if (o.reference_host() != c.reference_host_) return true;
      c.timelines_[o.host()].add(o.measured_time_ns(), o.offset_ns());
      return true;
    });
  }
  return c;
}

int64_t ClockCorrection::to_reference_ns(const std::string& writer_guid, int64_t source_ns) const {
  if (writer_guid.size() < 24) return source_ns;
  const auto host = prefix_host_.find(writer_guid.substr(0, 24));
  if (host == prefix_host_.end() || host->second == reference_host_) return source_ns;
  const auto t = timelines_.find(host->second);
  if (t == timelines_.end() || t->second.empty()) return source_ns;
  return t->second.to_reference_ns(source_ns);
}

int64_t ClockCorrection::max_abs_offset_ns() const {
  int64_t m = 0;
  for (const auto& [host, t] : timelines_) {
    const auto [lo, hi] = t.range_ns();
    m = std::max<int64_t>({m, std::llabs(lo), std::llabs(hi)});
  }
  return m;
}

std::vector<std::string> ClockCorrection::unmeasured_hosts() const {
  std::set<std::string> out;
  for (const auto& [prefix, host] : prefix_host_)
    if (host != reference_host_ && !timelines_.count(host)) out.insert(host);
  // No offsets at all and one host: one clock, nothing to correct.
  if (reference_host_.empty() && out.size() <= 1) return {};
  return {out.begin(), out.end()};
}

nlohmann::json ClockCorrection::summary() const {
  nlohmann::json hosts = nlohmann::json::object();
  for (const auto& [host, t] : timelines_) {
    const auto [lo, hi] = t.range_ns();
    hosts[host] = {{"estimates", t.size()},
                   {"offset_min_ms", static_cast<double>(lo) * 1e-6},
                   {"offset_max_ms", static_cast<double>(hi) * 1e-6}};
  }
  nlohmann::json reference = nullptr;
  if (!reference_host_.empty()) reference = reference_host_;
  return {{"reference_host", reference},
          {"hosts", hosts},
          {"unmeasured_hosts", unmeasured_hosts()},
          {"corrected_topics", nlohmann::json::array({dds::ControllerStateTopic::name})}};
}

}  // namespace ceac::recording
