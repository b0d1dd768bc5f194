#include "dds/monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "dds/endpoint.hpp"
#include "util/clock.hpp"

namespace ceac::dds {

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

/// Rolling record of one topic (bounded memory: the last kWindow samples).
struct TopicRecord {
  static constexpr size_t kWindow = 20000;
  std::string name;
  uint64_t samples = 0;
  int64_t first_ns = 0, last_ns = 0;
  std::vector<double> inter_arrival_s;
  std::vector<double> latency_us;
  size_t next = 0;

  void add(int64_t now_ns, double latency) {
    if (samples > 0) push(inter_arrival_s, static_cast<double>(now_ns - last_ns) * 1e-9);
    if (latency >= 0) push(latency_us, latency);
    if (samples == 0) first_ns = now_ns;
    last_ns = now_ns;
    ++samples;
  }
  static void push(std::vector<double>& v, double x) {
    if (v.size() < kWindow) {
      v.push_back(x);
    } else {
      v[static_cast<size_t>(std::rand()) % kWindow] = x;  // reservoir-ish: keep a sample of all
    }
  }
};

}  // namespace

const char* to_string_status(int s) {
  switch (s) {
    case msg::SERVICE_STARTING:
      return "starting";
    case msg::SERVICE_OK:
      return "ok";
    case msg::SERVICE_DEGRADED:
      return "degraded";
    case msg::SERVICE_FAULT:
      return "fault";
    case msg::SERVICE_STOPPING:
      return "stopping";
  }
  return "?";
}

struct Monitor::Impl {
  mutable std::mutex mutex;
  std::map<std::string, TopicRecord> records;
  std::map<std::string, ServiceHealth> services;
  std::map<std::string, int64_t> last_beat_ns;
  std::vector<std::function<void(TopicStats&)>> fill;  // matched / deadline counters per reader
  std::vector<std::shared_ptr<void>> readers;

  template <typename TopicT>
  void watch(Participant& participant) {
    const std::string name = TopicT::name;
    records[name].name = name;
    typename Reader<TopicT>::Callbacks callbacks;
    callbacks.on_sample = [this, name](const typename TopicT::type& sample,
                                       const fdds::SampleInfo& info) {
      const int64_t now = util::wall_ns();
      const int64_t source = info.source_timestamp.to_ns();
      const double latency = source > 0 ? static_cast<double>(now - source) * 1e-3 : -1.0;
      std::lock_guard<std::mutex> lock(mutex);
      records[name].add(now, latency);
      on_sample(sample, now);
    };
    auto reader =
        std::make_shared<Reader<TopicT>>(participant, callbacks, EndpointOptions{-1, 50, 0});
    fill.push_back([reader, name](TopicStats& s) {
      if (s.topic != name) return;
      s.deadline_missed = reader->counters().deadline_missed.load();
      s.writers = reader->matched();
    });
    readers.push_back(reader);
  }

  template <typename Sample>
  void on_sample(const Sample&, int64_t) {}
  void on_sample(const msg::Heartbeat& h, int64_t now) {
    ServiceHealth& s = services[h.service()];
    s.service = h.service();
    s.host = h.host();
    s.pid = h.pid();
    s.status = to_string_status(h.status());
    s.detail = h.detail();
    ++s.beats;
    s.counters.clear();
    for (const auto& c : h.counters()) s.counters[c.name()] = c.value();
    s.loop_iterations = h.loop().iterations();
    s.loop_overruns = h.loop().overruns();
    s.loop_period_mean_s = h.loop().period_mean_s();
    s.loop_period_p99_s = h.loop().period_p99_s();
    s.loop_period_max_s = h.loop().period_max_s();
    last_beat_ns[h.service()] = now;
  }
};

Monitor::Monitor(Participant& participant) : impl_(std::make_unique<Impl>()) {
  impl_->watch<TrackerPoseTopic>(participant);
  impl_->watch<TrunkAngleTopic>(participant);
  impl_->watch<TrackerCommandTopic>(participant);
  impl_->watch<ElbowCommandTopic>(participant);
  impl_->watch<ElbowStateTopic>(participant);
  impl_->watch<ControllerStateTopic>(participant);
  impl_->watch<ControllerParametersTopic>(participant);
  impl_->watch<HeartbeatTopic>(participant);
  impl_->watch<MocapFrameTopic>(participant);
  impl_->watch<TaskStateTopic>(participant);
  impl_->watch<TaskCommandTopic>(participant);
  impl_->watch<SessionEventTopic>(participant);
  impl_->watch<TimeRequestTopic>(participant);
  impl_->watch<TimeResponseTopic>(participant);
  impl_->watch<ClockOffsetTopic>(participant);
}

Monitor::~Monitor() {
  // Readers go first: their callbacks use the records.
  impl_->fill.clear();
  impl_->readers.clear();
}

std::vector<TopicStats> Monitor::topics() const {
  std::vector<TopicStats> out;
  const int64_t now = util::wall_ns();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (const auto& [name, r] : impl_->records) {
    TopicStats s;
    s.topic = name;
    s.samples = r.samples;
    if (r.samples > 1 && r.last_ns > r.first_ns)
      s.rate_hz =
          static_cast<double>(r.samples - 1) / (static_cast<double>(r.last_ns - r.first_ns) * 1e-9);
    if (!r.inter_arrival_s.empty()) {
      double mean = 0;
      for (double x : r.inter_arrival_s) mean += x;
      mean /= static_cast<double>(r.inter_arrival_s.size());
      std::vector<double> dev;
      dev.reserve(r.inter_arrival_s.size());
      for (double x : r.inter_arrival_s) dev.push_back(std::fabs(x - mean) * 1e3);
      s.jitter_p50_ms = percentile(dev, 0.5);
      s.jitter_p99_ms = percentile(dev, 0.99);
    }
    if (!r.latency_us.empty()) {
      s.latency_p50_us = percentile(r.latency_us, 0.5);
      s.latency_p99_us = percentile(r.latency_us, 0.99);
      s.latency_max_us = *std::max_element(r.latency_us.begin(), r.latency_us.end());
    }
    s.last_age_s = r.samples ? static_cast<double>(now - r.last_ns) * 1e-9 : -1.0;
    for (const auto& f : impl_->fill) f(s);
    out.push_back(s);
  }
  return out;
}

std::vector<ServiceHealth> Monitor::services() const {
  std::vector<ServiceHealth> out;
  const int64_t now = util::wall_ns();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (auto [name, s] : impl_->services) {
    s.age_s = static_cast<double>(now - impl_->last_beat_ns[name]) * 1e-9;
    // Heartbeats come at 2 Hz: three missed ones mean the process is gone (Fast DDS 2.9 reports
    // liveliness loss across participants late, so this is the authority).
    if (s.age_s > 1.5 && s.status != "stopping") s.status = "missing";
    out.push_back(s);
  }
  return out;
}

nlohmann::json Monitor::to_json() const {
  nlohmann::json j;
  j["topics"] = nlohmann::json::array();
  for (const auto& t : topics()) {
    j["topics"].push_back(
        {{"topic", t.topic},
         {"samples", t.samples},
         {"rate_hz", t.rate_hz},
         {"writers", t.writers},
         {"jitter_ms", {{"p50", t.jitter_p50_ms}, {"p99", t.jitter_p99_ms}}},
         {"latency_us",
          {{"p50", t.latency_p50_us}, {"p99", t.latency_p99_us}, {"max", t.latency_max_us}}},
         {"deadline_missed", t.deadline_missed},
         {"last_age_s", t.last_age_s}});
  }
  j["services"] = nlohmann::json::array();
  for (const auto& s : services()) {
    j["services"].push_back({{"service", s.service},
                             {"host", s.host},
                             {"pid", s.pid},
                             {"status", s.status},
                             {"detail", s.detail},
                             {"beats", s.beats},
                             {"age_s", s.age_s},
                             {"counters", s.counters},
                             {"loop",
                              {{"iterations", s.loop_iterations},
                               {"overruns", s.loop_overruns},
                               {"period_mean_s", s.loop_period_mean_s},
                               {"period_p99_s", s.loop_period_p99_s},
                               {"period_max_s", s.loop_period_max_s}}}});
  }
  return j;
}

std::string Monitor::to_table() const {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "%-28s %8s %8s %4s %9s %9s %9s %9s %8s\n", "TOPIC", "SAMPLES",
                "RATE_HZ", "WR", "JIT50_MS", "JIT99_MS", "LAT50_US", "LAT99_US", "DL_MISS");
  out << line;
  for (const auto& t : topics()) {
    std::snprintf(line, sizeof(line), "%-28s %8llu %8.1f %4d %9.3f %9.3f %9.1f %9.1f %8llu\n",
                  t.topic.c_str(), static_cast<unsigned long long>(t.samples), t.rate_hz, t.writers,
                  t.jitter_p50_ms, t.jitter_p99_ms, t.latency_p50_us, t.latency_p99_us,
                  static_cast<unsigned long long>(t.deadline_missed));
    out << line;
  }
  out << "\n";
  std::snprintf(line, sizeof(line), "%-18s %-9s %6s %6s %10s %10s  %s\n", "SERVICE", "STATUS",
                "AGE_S", "BEATS", "LOOP_P99_MS", "OVERRUNS", "DETAIL / COUNTERS");
  out << line;
  for (const auto& s : services()) {
    std::string counters;
    for (const auto& [k, v] : s.counters)
      if (v) counters += " " + k + "=" + std::to_string(v);
    std::snprintf(line, sizeof(line), "%-18s %-9s %6.1f %6llu %10.3f %10llu  %s%s\n",
                  s.service.c_str(), s.status.c_str(), s.age_s,
                  static_cast<unsigned long long>(s.beats), s.loop_period_p99_s * 1e3,
                  static_cast<unsigned long long>(s.loop_overruns), s.detail.c_str(),
                  counters.c_str());
    out << line;
  }
  return out.str();
}

}  // namespace ceac::dds
