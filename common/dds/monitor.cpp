#include "dds/monitor.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include "clock/clock_offset.hpp"
#include "contracts/contracts.hpp"
#include "dds/clock_probe.hpp"
#include "dds/endpoint.hpp"
#include "dds/participant_prefix.hpp"
#include "util/clock.hpp"
#include "util/percentile.hpp"

namespace ceac::dds {

namespace {

using Prefix = ParticipantPrefix;

/// A latency as received: raw (the writer's clock -> this clock) and which participant wrote it,
/// so that the writer's host's offset is applied when the figures are made (an offset measured
/// after the sample arrived still corrects it).
struct LatencySample {
  double raw_us = 0.0;
  uint32_t writer = 0;  // index into Impl::prefixes
};

/// Rolling record of one topic (bounded memory: the last kWindow samples).
struct TopicRecord {
  static constexpr size_t kWindow = 20000;
  std::string name;
  uint64_t samples = 0;
  int64_t first_ns = 0, last_ns = 0;
  std::vector<double> inter_arrival_s;
  std::vector<LatencySample> latency;

  void add(int64_t now_ns, const LatencySample* l) {
    if (samples > 0) push(inter_arrival_s, static_cast<double>(now_ns - last_ns) * 1e-9);
    if (l) push(latency, *l);
    if (samples == 0) first_ns = now_ns;
    last_ns = now_ns;
    ++samples;
  }
  template <typename T>
  static void push(std::vector<T>& v, const T& x) {
    if (v.size() < kWindow) {
      v.push_back(x);
    } else {
      // Reservoir-ish: keep a sample of all. A generator of its own: std::rand has hidden
      // global state that is not thread-safe (clang-tidy concurrency-mt-unsafe).
      thread_local std::minstd_rand pick(0x5eed);
      v[static_cast<size_t>(pick()) % kWindow] = x;
    }
  }
};

struct ServiceRecord {
  ServiceHealth health;
  Prefix writer{};            ///< the DDS participant whose heartbeats these are
  int64_t first_beat_ns = 0;  ///< of this instance: overlap with another = duplicate
  int64_t last_beat_ns = 0;
  uint64_t last_sequence = 0;
};

std::string fmt_ms(int64_t ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%+.3f", static_cast<double>(ns) * 1e-6);
  return b;
}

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
  MonitorOptions options;
  Prefix self_prefix{};
  mutable std::mutex mutex;
  std::map<std::string, TopicRecord> records;
  /// Per instance: Heartbeat is keyed by service name alone, so two processes of one service
  /// share a DDS instance; the monitor tells them apart by (service, host, pid, writer
  /// participant). The participant is there because host and pid can repeat: two Pis flashed
  /// from one image share a host name and boot-started services can share a pid, as two
  /// containers' pid 1 do.
  using InstanceKey = std::tuple<std::string, std::string, uint32_t, Prefix>;
  std::map<InstanceKey, ServiceRecord> services;
  std::vector<Prefix> prefixes;                 // writer participants seen
  std::map<Prefix, uint32_t> prefix_index;      // -> index into prefixes
  std::map<Prefix, std::string> prefix_host;    // from heartbeats and probe answers
  std::map<std::string, int64_t> host_last_ns;  // last heartbeat or probe answer of the host
  /// The host's last silence (nothing heard for missing_after_s): from, to (wall ns).
  std::map<std::string, std::pair<int64_t, int64_t>> host_gap;
  std::deque<LinkEvent> events;
  std::vector<std::function<void(TopicStats&)>> fill;  // matched / deadline counters per reader
  std::vector<std::shared_ptr<void>> readers;
  std::unique_ptr<ClockProber> prober;

  uint32_t writer_index(const Prefix& p) {
    auto [it, inserted] = prefix_index.try_emplace(p, static_cast<uint32_t>(prefixes.size()));
    if (inserted) prefixes.push_back(p);
    return it->second;
  }

  /// The host of a writer participant: what its heartbeat or probe answer said, else this
  /// host if Fast DDS's GUID says so (same host id), else "" (unknown).
  std::string host_of(const Prefix& p) const {
    if (auto it = prefix_host.find(p); it != prefix_host.end()) return it->second;
    if (std::memcmp(p.data(), self_prefix.data(), 4) == 0) return options.self_host;
    return "";
  }

  template <typename TopicT>
  void watch(Participant& participant) {
    const std::string name = TopicT::name;
    records[name].name = name;
    typename Reader<TopicT>::Callbacks callbacks;
    callbacks.on_sample = [this, name](const typename TopicT::type& sample,
                                       const fdds::SampleInfo& info) {
      const int64_t now = util::wall_ns();
      const int64_t source = info.source_timestamp.to_ns();
      const Prefix writer = writer_participant(info);
      std::lock_guard<std::mutex> lock(mutex);
      LatencySample l{source > 0 ? static_cast<double>(now - source) * 1e-3 : 0.0,
                      writer_index(writer)};
      records[name].add(now, source > 0 ? &l : nullptr);
      on_sample(sample, writer, now);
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
  void on_sample(const Sample&, const Prefix&, int64_t) {}
  void on_sample(const msg::TimeResponse& r, const Prefix& writer, int64_t now) {
    prefix_host[writer] = r.host();
    heard_from(r.host(), now);
  }
  /// Anything from the host (a heartbeat, a probe answer to any prober): ends its silence.
  void heard_from(const std::string& host, int64_t now) {
    int64_t& last = host_last_ns[host];
    if (last != 0 && now - last > util::s_to_ns(options.missing_after_s))
      host_gap[host] = {last, now};
    last = now;
  }
  void on_sample(const msg::Heartbeat& h, const Prefix& writer, int64_t now) {
    prefix_host[writer] = h.host();
    heard_from(h.host(), now);
    const InstanceKey key{h.service(), h.host(), h.pid(), writer};
    auto it = services.find(key);
    const bool first = it == services.end();
    // Earlier instances of this service on this host that went silent or stopped were this one
    // before a restart: their record carries on under the new one (one row, "restarted" on
    // return); one still beating is a second process, kept as its own row.
    for (auto old = services.begin(); old != services.end();) {
      const std::string& service = std::get<0>(old->first);
      const std::string& host = std::get<1>(old->first);
      const ServiceRecord& o = old->second;
      const bool gone = now - o.last_beat_ns > util::s_to_ns(options.missing_after_s) ||
                        o.health.status == "stopping";
      if (service == h.service() && host == h.host() && old->first != key && gone) {
        if (it == services.end()) it = services.emplace(key, o).first;
        old = services.erase(old);
      } else {
        ++old;
      }
    }
    const bool replaced = first && it != services.end();
    if (it == services.end()) it = services.emplace(key, ServiceRecord{}).first;
    ServiceRecord& r = it->second;
    if (first) r.first_beat_ns = now;
    ServiceHealth& s = r.health;
    std::map<std::string, uint64_t> counters;
    for (const auto& c : h.counters()) counters[c.name()] = c.value();
    const std::string status = to_string_status(h.status());
    if ((!first || replaced) && now - r.last_beat_ns > util::s_to_ns(options.missing_after_s))
      note_return(r, h, writer, counters, status, now);
    r.writer = writer;
    s.service = h.service();
    s.host = h.host();
    s.pid = h.pid();
    s.status = status;
    s.detail = h.detail();
    ++s.beats;
    s.counters = std::move(counters);
    s.loop_iterations = h.loop().iterations();
    s.loop_overruns = h.loop().overruns();
    s.loop_period_mean_s = h.loop().period_mean_s();
    s.loop_period_p99_s = h.loop().period_p99_s();
    s.loop_period_max_s = h.loop().period_max_s();
    r.last_beat_ns = now;
    r.last_sequence = h.sequence_number();
  }

  /// A silent service beats again: outage (its whole host was silent), stall or restart.
  void note_return(const ServiceRecord& r, const msg::Heartbeat& h, const Prefix& writer,
                   const std::map<std::string, uint64_t>& counters, const std::string& status,
                   int64_t now) {
    const ServiceHealth& before = r.health;
    LinkEvent e;
    e.service = h.service();
    e.host = h.host();
    e.silent_s = util::ns_to_s(now - r.last_beat_ns);
    e.returned_wall_ns = now;
    e.status_before = before.status;
    e.detail_before = before.detail;
    e.status_after = status;
    e.detail_after = h.detail();
    if (h.pid() != before.pid || writer != r.writer) {  // a container's pid 1 restarts as pid 1
      e.kind = "restarted";
    } else {
      e.beats_lost =
          h.sequence_number() > r.last_sequence + 1 ? h.sequence_number() - r.last_sequence - 1 : 0;
      for (const auto& [name, value] : counters) {
        auto old = before.counters.find(name);
        const uint64_t was = old == before.counters.end() ? 0 : old->second;
        if (value > was) e.counter_deltas[name] = value - was;
      }
      // An outage if the whole host was silent over this service's silence (nothing from its
      // other services, nor from its ceac-clock); else only this process stalled.
      const auto gap = host_gap.find(h.host());
      const bool host_silent = gap != host_gap.end() &&
                               gap->second.first <= r.last_beat_ns + util::s_to_ns(1.0) &&
                               gap->second.second >= now - util::s_to_ns(2.0);
      e.kind = host_silent ? "outage" : "stall";
    }
    // Still stopped: its detail says why; running again: the controller keeps the last reason.
    e.last_stop_reason =
        status != "ok"
            ? h.detail()
            : contracts::last_stop_of(h.detail()).value_or("unknown (running again on return)");
    events.push_back(std::move(e));
    while (events.size() > 50) events.pop_front();
  }
};

Monitor::Monitor(Participant& participant, MonitorOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  if (impl_->options.self_host.empty()) impl_->options.self_host = local_hostname();
  impl_->self_prefix = participant_prefix(participant);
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
  if (impl_->options.probe_clocks) {
    ClockProber::Options o;
    o.period_s = impl_->options.probe_period_s;
    o.reference_host = impl_->options.self_host;
    impl_->prober = std::make_unique<ClockProber>(
        participant,
        "ceac-monitor@" + impl_->options.self_host + "/" + std::to_string(getpid()) + "/" +
            std::to_string(reinterpret_cast<uintptr_t>(this)),
        clock::WallClock(), o);
  }
}

Monitor::~Monitor() {
  impl_->prober.reset();
  // Readers go first: their callbacks use the records.
  impl_->fill.clear();
  impl_->readers.clear();
}

std::vector<HostView> Monitor::hosts() const {
  const std::vector<HostClock> clocks =
      impl_->prober ? impl_->prober->hosts() : std::vector<HostClock>{};
  const MonitorOptions& o = impl_->options;
  const int64_t now = util::wall_ns();
  std::map<std::string, HostView> views;
  auto view = [&](const std::string& host) -> HostView& {
    HostView& v = views[host];
    v.host = host;
    v.self = host == o.self_host;
    return v;
  };
  view(o.self_host);
  std::map<std::string, std::vector<int64_t>> silent_since;  // per host, missing services
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (const auto& [name, r] : impl_->services) {
      HostView& v = view(r.health.host);
      ++v.services;
      const bool alive = util::ns_to_s(now - r.last_beat_ns) <= o.missing_after_s;
      if (alive || r.health.status == "stopping")
        ++v.services_alive;
      else
        silent_since[r.health.host].push_back(r.last_beat_ns);
    }
  }
  for (const HostClock& c : clocks) {
    HostView& v = view(c.host);
    v.probed = c.responses > 0 && c.estimate.valid;
    v.probe_age_s = c.last_response_age_s;
    v.probe_silent = c.responses > 0 && c.last_response_age_s > o.probe_silent_after_s;
    if (c.estimate.valid) {
      v.offset_ns = c.estimate.offset_ns;
      v.round_trip_ns = c.estimate.round_trip_ns;
    }
  }
  std::vector<HostView> out;
  for (auto& [host, v] : views) {
    v.clock_known = v.probed || v.self;
    if (v.self && !v.probed) v.offset_ns = 0;
    const bool all_silent = v.services > 0 && v.services_alive == 0;
    // Never probed: the services alone decide, if they all went silent at once (within 2 s).
    bool at_once = false;
    if (auto s = silent_since.find(host); s != silent_since.end()) {
      const auto [lo, hi] = std::minmax_element(s->second.begin(), s->second.end());
      at_once = *hi - *lo < 2'000'000'000;
    }
    const bool probe_ok = v.probed && !v.probe_silent;
    if (!v.self && ((all_silent && !probe_ok && (v.probe_silent || at_once)) ||
                    (v.services == 0 && v.probe_silent)))
      v.state = "unreachable";
    else if (v.services_alive < v.services)
      v.state = "degraded";
    else
      v.state = "ok";
    if (!v.clock_known) {
      v.clock_warning = !v.self;
      v.clock_note = "clock not measured (no ceac-clock answers): its latencies are not corrected";
    } else if (!v.self || v.probed) {
      const double abs_ms = std::fabs(static_cast<double>(v.offset_ns)) * 1e-6;
      v.clock_warning = !v.self && abs_ms > o.clock_warn_ms;
      v.clock_note = v.self ? "reference clock"
                            : "clock " + clock::describe_offset(v.offset_ns) + " relative to " +
                                  o.self_host +
                                  (v.clock_warning ? " (over the warning threshold)" : "");
      if (v.probe_silent) v.clock_note += "; probe silent, last estimate shown";
    } else {
      v.clock_note = "reference clock";
    }
    out.push_back(v);
  }
  return out;
}

std::vector<TopicStats> Monitor::topics() const {
  // Offsets per host, then per writer participant (prefix -> host -> offset).
  std::map<std::string, std::pair<bool, int64_t>> host_offset;  // known, offset_ns
  for (const HostView& h : hosts()) host_offset[h.host] = {h.clock_known, h.offset_ns};
  std::vector<TopicStats> out;
  const int64_t now = util::wall_ns();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<int> writer_clock(impl_->prefixes.size());  // 0 unknown, 1 same host, 2 corrected
  std::vector<double> writer_offset_us(impl_->prefixes.size(), 0.0);
  for (size_t i = 0; i < impl_->prefixes.size(); ++i) {
    const std::string host = impl_->host_of(impl_->prefixes[i]);
    auto it = host_offset.find(host);
    if (host.empty() || it == host_offset.end() || !it->second.first) continue;
    // This host: one clock, nothing to correct (its own probe measures only noise).
    const bool self = host == impl_->options.self_host;
    writer_clock[i] = self ? 1 : 2;
    writer_offset_us[i] = self ? 0.0 : static_cast<double>(it->second.second) * 1e-3;
  }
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
      s.jitter_p50_ms = util::percentile(dev, 0.5);
      s.jitter_p99_ms = util::percentile(dev, 0.99);
    }
    std::vector<double> latency, unknown;
    latency.reserve(r.latency.size());
    for (const LatencySample& l : r.latency) {
      if (writer_clock[l.writer] == 0) {
        unknown.push_back(l.raw_us);
        continue;
      }
      // raw = receipt (this clock) - source (writer's clock); the writer's clock is offset
      // ahead, so the true latency is raw + offset.
      const double corrected = l.raw_us + writer_offset_us[l.writer];
      if (writer_clock[l.writer] == 2) ++s.latency_corrected;
      if (corrected < 0) ++s.latency_negative;
      latency.push_back(corrected);
    }
    s.latency_samples = latency.size();
    s.latency_unknown_clock = unknown.size();
    s.latency_unknown_clock_p50_us = util::percentile(unknown, 0.5);
    if (!latency.empty()) {
      s.latency_p50_us = util::percentile(latency, 0.5);
      s.latency_p99_us = util::percentile(latency, 0.99);
      s.latency_max_us = *std::max_element(latency.begin(), latency.end());
    }
    s.last_age_s = r.samples ? static_cast<double>(now - r.last_ns) * 1e-9 : -1.0;
    // Silent for five of its periods (and at least 1 s): no rate now. The mean over the watch
    // kept a dead topic's rate in the table (90 Hz six seconds after the tracker was killed,
    // an independent probe, 19 Dec).
    if (s.rate_hz > 0.0 && s.last_age_s > std::max(1.0, 5.0 / s.rate_hz)) s.rate_hz = 0.0;
    for (const auto& f : impl_->fill) f(s);
    out.push_back(s);
  }
  return out;
}

std::vector<ServiceHealth> Monitor::services() const {
  std::map<std::string, std::string> host_state;
  for (const HostView& h : hosts()) host_state[h.host] = h.state;
  std::vector<ServiceHealth> out;
  const int64_t now = util::wall_ns();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<const ServiceRecord*> records;
  for (const auto& [key, r] : impl_->services) {
    ServiceHealth s = r.health;
    s.age_s = util::ns_to_s(now - r.last_beat_ns);
    // Heartbeats come at 2 Hz: three missed ones mean the process is gone, or its host (Fast
    // DDS 2.9 reports liveliness loss across participants late, so this is the authority).
    if (s.age_s > impl_->options.missing_after_s && s.status != "stopping") {
      s.status = host_state[s.host] == "unreachable" ? "unreachable" : "missing";
      s.stale = true;
    }
    out.push_back(s);
    records.push_back(&r);
  }
  // Two live instances of one service whose heartbeats overlap in time (each beat after the
  // other's first): two processes at once, not one restarted (a crash and a restart within
  // missing_after_s do not overlap: the old one's last beat precedes the new one's first).
  auto live = [](const ServiceHealth& s) {
    return s.status != "missing" && s.status != "unreachable" && s.status != "stopping";
  };
  for (size_t a = 0; a < out.size(); ++a)
    for (size_t b = a + 1; b < out.size(); ++b)
      if (out[a].service == out[b].service && live(out[a]) && live(out[b]) &&
          std::max(records[a]->first_beat_ns, records[b]->first_beat_ns) <
              std::min(records[a]->last_beat_ns, records[b]->last_beat_ns))
        out[a].duplicate = out[b].duplicate = true;
  return out;
}

std::vector<LinkEvent> Monitor::events() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return {impl_->events.begin(), impl_->events.end()};
}

std::vector<std::string> Monitor::failures() const {
  struct Instances {
    std::string list;            // "host pid N, host pid M"
    std::set<std::string> seen;  // "host pid N" once each
    bool alike = false;          // two of them give one host and pid
  };
  std::map<std::string, Instances> by_service;
  const std::vector<ServiceHealth> all = services();
  std::vector<std::string> f;
  // A service gone (its rows all missing or unreachable) is a failure, not a warning: `--json`
  // said "ok": true with the controller dead for 5.7 s (an independent probe, 19 Dec). A row
  // of a process that was replaced (a restart: another row of the service is alive) is not.
  std::set<std::string> alive_services;
  for (const ServiceHealth& s : all)
    if (!s.stale && s.status != "stopping") alive_services.insert(s.service);
  std::set<std::string> gone_reported;
  for (const ServiceHealth& s : all) {
    if (s.stale && (s.status == "missing" || s.status == "unreachable") &&
        !alive_services.count(s.service) && gone_reported.insert(s.service + '\n' + s.host).second)
      f.push_back("service " + s.service + " on " + s.host + " " + s.status + " for " +
                  std::to_string(static_cast<int>(s.age_s)) + " s" +
                  (s.status == "missing" ? " while its host answers: it died or hangs"
                                         : ": its whole host is silent"));
    if (!s.stale && s.status == "fault")
      f.push_back("service " + s.service + " on " + s.host + " pid " + std::to_string(s.pid) +
                  " reports fault: " + s.detail);
  }
  for (const ServiceHealth& s : all)
    if (s.duplicate) {
      Instances& i = by_service[s.service];
      const std::string who = s.host + " pid " + std::to_string(s.pid);
      i.alike = !i.seen.insert(who).second || i.alike;
      i.list += (i.list.empty() ? "" : ", ") + who;
    }
  for (const auto& [service, i] : by_service)
    f.push_back("service " + service + " runs more than once on this domain (" + i.list +
                "): one must be stopped" +
                // Two Pis from one image (or two containers): the operator cannot tell which
                // one to stop by these names.
                (i.alike ? "; two of them have the same host name and pid: give each host a "
                           "host name of its own"
                         : ""));
  return f;
}

std::vector<std::string> Monitor::warnings() const {
  std::vector<std::string> w = failures();
  for (const HostView& h : hosts()) {
    if (h.state == "unreachable")
      w.push_back("host " + h.host + " unreachable: all its services and its clock probe silent");
    if (h.clock_warning && (h.services > 0 || h.probed))
      w.push_back("host " + h.host + ": " + h.clock_note);
  }
  for (const ServiceHealth& s : services()) {
    // The logger's own count of streams silent beyond their gap threshold: the recording has a
    // gap in progress (docs/recording.md "Gap records").
    if (auto silent = s.counters.find("silent_streams");
        s.service == "ceac-logger" && !s.stale && silent != s.counters.end() && silent->second > 0)
      w.push_back("recording on " + s.host + ": " + std::to_string(silent->second) +
                  " stream(s) silent beyond their gap threshold (a gap in progress)");
  }
  for (const TopicStats& t : topics())
    if (t.latency_unknown_clock > 0)
      w.push_back("topic " + t.topic + ": " + std::to_string(t.latency_unknown_clock) +
                  " samples from a host whose clock is not measured: not in its latency");
  return w;
}

nlohmann::json Monitor::to_json() const {
  nlohmann::json j;
  j["self_host"] = impl_->options.self_host;
  j["clock_warn_ms"] = impl_->options.clock_warn_ms;
  j["topics"] = nlohmann::json::array();
  for (const auto& t : topics()) {
    j["topics"].push_back({{"topic", t.topic},
                           {"samples", t.samples},
                           {"rate_hz", t.rate_hz},
                           {"writers", t.writers},
                           {"jitter_ms", {{"p50", t.jitter_p50_ms}, {"p99", t.jitter_p99_ms}}},
                           {"latency_us",
                            {{"p50", t.latency_p50_us},
                             {"p99", t.latency_p99_us},
                             {"max", t.latency_max_us},
                             {"samples", t.latency_samples},
                             {"corrected", t.latency_corrected},
                             {"negative", t.latency_negative},
                             {"unknown_clock", t.latency_unknown_clock},
                             {"unknown_clock_raw_p50", t.latency_unknown_clock_p50_us}}},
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
                             {"stale", s.stale},
                             {"duplicate", s.duplicate},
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
  j["hosts"] = nlohmann::json::array();
  for (const auto& h : hosts()) {
    j["hosts"].push_back({{"host", h.host},
                          {"self", h.self},
                          {"state", h.state},
                          {"services", h.services},
                          {"services_alive", h.services_alive},
                          {"probed", h.probed},
                          {"probe_silent", h.probe_silent},
                          {"probe_age_s", h.probe_age_s},
                          {"clock_known", h.clock_known},
                          {"offset_ms", static_cast<double>(h.offset_ns) * 1e-6},
                          {"round_trip_ms", static_cast<double>(h.round_trip_ns) * 1e-6},
                          {"clock_warning", h.clock_warning},
                          {"clock_note", h.clock_note}});
  }
  j["events"] = nlohmann::json::array();
  for (const auto& e : events()) {
    j["events"].push_back({{"service", e.service},
                           {"host", e.host},
                           {"kind", e.kind},
                           {"silent_s", e.silent_s},
                           {"beats_lost", e.beats_lost},
                           {"counter_deltas", e.counter_deltas},
                           {"status_before", e.status_before},
                           {"detail_before", e.detail_before},
                           {"status_after", e.status_after},
                           {"detail_after", e.detail_after},
                           {"last_stop_reason", e.last_stop_reason},
                           {"returned_wall_ns", e.returned_wall_ns}});
  }
  j["warnings"] = warnings();
  j["failures"] = failures();
  j["ok"] = j["failures"].empty();
  return j;
}

std::string Monitor::to_table() const {
  std::ostringstream out;
  char line[512];
  for (const auto& w : warnings()) out << "WARNING: " << w << "\n";
  out << "\n";
  std::snprintf(line, sizeof(line), "%-22s %-12s %9s %11s %9s %8s  %s\n", "HOST", "STATE",
                "SERVICES", "OFFSET_MS", "RTT_MS", "PROBE_S", "CLOCK");
  out << line;
  for (const auto& h : hosts()) {
    const std::string services =
        std::to_string(h.services_alive) + "/" + std::to_string(h.services);
    std::snprintf(line, sizeof(line), "%-22s %-12s %9s %11s %9.3f %8.1f  %s\n", h.host.c_str(),
                  (h.state + (h.self ? "*" : "")).c_str(), services.c_str(),
                  h.clock_known ? fmt_ms(h.offset_ns).c_str() : "?",
                  static_cast<double>(h.round_trip_ns) * 1e-6, h.probe_age_s, h.clock_note.c_str());
    out << line;
  }
  out << "\n";
  std::snprintf(line, sizeof(line), "%-28s %8s %8s %4s %9s %9s %9s %9s %8s  %s\n", "TOPIC",
                "SAMPLES", "RATE_HZ", "WR", "JIT50_MS", "JIT99_MS", "LAT50_US", "LAT99_US",
                "DL_MISS", "LAT_CLOCK");
  out << line;
  for (const auto& t : topics()) {
    std::string clock = t.latency_corrected ? "corrected" : (t.latency_samples ? "same host" : "");
    if (t.latency_unknown_clock)
      clock += (clock.empty() ? "" : ", ") + std::to_string(t.latency_unknown_clock) +
               " NOT IN FIGURES (clock not measured)";
    std::snprintf(line, sizeof(line), "%-28s %8llu %8.1f %4d %9.3f %9.3f %9.1f %9.1f %8llu  %s\n",
                  t.topic.c_str(), static_cast<unsigned long long>(t.samples), t.rate_hz, t.writers,
                  t.jitter_p50_ms, t.jitter_p99_ms, t.latency_p50_us, t.latency_p99_us,
                  static_cast<unsigned long long>(t.deadline_missed), clock.c_str());
    out << line;
  }
  out << "\n";
  std::snprintf(line, sizeof(line), "%-22s %-12s %7s %-11s %6s %6s %10s %10s  %s\n", "SERVICE",
                "HOST", "PID", "STATUS", "AGE_S", "BEATS", "LOOP_P99_MS", "OVERRUNS",
                "DETAIL / COUNTERS");
  out << line;
  for (const auto& s : services()) {
    std::string counters;
    for (const auto& [k, v] : s.counters)
      if (v) counters += " " + k + "=" + std::to_string(v);
    const std::string detail =
        std::string(s.duplicate ? "[DUPLICATE: another instance is alive] " : "") +
        (s.stale ? "[stale] " : "") + s.detail;
    std::snprintf(line, sizeof(line), "%-22s %-12s %7u %-11s %6.1f %6llu %10.3f %10llu  %s%s\n",
                  s.service.c_str(), s.host.c_str(), s.pid, s.status.c_str(), s.age_s,
                  static_cast<unsigned long long>(s.beats), s.loop_period_p99_s * 1e3,
                  static_cast<unsigned long long>(s.loop_overruns), detail.c_str(),
                  counters.c_str());
    out << line;
  }
  const auto evs = events();
  if (!evs.empty()) {
    out << "\nRETURNS (last " << std::min<size_t>(evs.size(), 5) << ")\n";
    for (size_t i = evs.size() > 5 ? evs.size() - 5 : 0; i < evs.size(); ++i) {
      const LinkEvent& e = evs[i];
      std::string deltas;
      for (const auto& [k, v] : e.counter_deltas) deltas += " " + k + "+" + std::to_string(v);
      std::snprintf(line, sizeof(line),
                    "%s on %s: %s, silent %.1f s, %llu beats lost;%s; last stop reason: %s\n",
                    e.service.c_str(), e.host.c_str(), e.kind.c_str(), e.silent_s,
                    static_cast<unsigned long long>(e.beats_lost),
                    deltas.empty() ? " no counter rose" : deltas.c_str(),
                    e.last_stop_reason.c_str());
      out << line;
    }
  }
  return out.str();
}

}  // namespace ceac::dds
