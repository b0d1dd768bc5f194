#include "recording/gaps.hpp"

#include <algorithm>

namespace ceac::recording {

namespace {
constexpr size_t kIntervalsKept = 16;  // enough for a median that ignores bursts
}

std::string participant_prefix(const std::string& writer_guid) { return writer_guid.substr(0, 24); }

GapDetector::GapDetector(GapConfig config) : config_(config) {}

double GapDetector::period_s(const Stream& s) const {
  std::vector<int64_t> v(s.intervals_ns.begin(), s.intervals_ns.end());
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return static_cast<double>(v[v.size() / 2]) * 1e-9;
}

double GapDetector::threshold_s(const Stream& s) const {
  return std::max(config_.periods * period_s(s), config_.min_s);
}

GapRecord GapDetector::record(const std::string& kind, const std::string& topic,
                              const std::string& guid, const Stream& s) const {
  GapRecord g;
  g.kind = kind;
  g.topic = topic;
  g.writer_guid = guid;
  if (auto it = participants_.find(participant_prefix(guid)); it != participants_.end()) {
    g.service = it->second.first;
    g.host = it->second.second;
  }
  g.start_ns = s.last_ns;
  g.period_s = period_s(s);
  g.threshold_s = threshold_s(s);
  g.seq_before = s.last_seq;
  return g;
}

std::optional<GapRecord> GapDetector::on_sample(const std::string& topic,
                                                const std::string& writer_guid, int64_t seq,
                                                int64_t receipt_ns) {
  auto [it, added] = streams_.try_emplace({topic, writer_guid});
  Stream& s = it->second;
  if (added) {
    s.first_ns = s.last_ns = receipt_ns;
    s.last_seq = seq;
    // The first sample of a restarted service's topic ends its previous instance's silence.
    if (auto p = successors_.find({topic, participant_prefix(writer_guid)});
        p != successors_.end()) {
      const Key old = p->second;
      successors_.erase(p);
      return succeed(old, receipt_ns);
    }
    return std::nullopt;
  }
  // A re-sent or reordered sample says nothing about the stream's rhythm.
  if (seq <= s.last_seq || receipt_ns < s.last_ns) return std::nullopt;
  const int64_t interval_ns = receipt_ns - s.last_ns;
  std::optional<GapRecord> gap;
  // The threshold is never below min_s: only a long interval needs the median.
  if (!s.ended && !s.succeeded && watched(s) &&
      static_cast<double>(interval_ns) * 1e-9 > config_.min_s &&
      static_cast<double>(interval_ns) * 1e-9 > threshold_s(s)) {
    gap = record("silence", topic, writer_guid, s);
    gap->end_ns = receipt_ns;
    gap->seq_after = seq;
    gap->samples_lost = seq - s.last_seq - 1;
  } else {
    // A gap's silence is not the stream's period: it stays out of the median.
    s.intervals_ns.push_back(interval_ns);
    if (s.intervals_ns.size() > kIntervalsKept) s.intervals_ns.pop_front();
  }
  s.last_ns = receipt_ns;
  s.last_seq = seq;
  return gap;
}

std::optional<GapRecord> GapDetector::succeed(const Key& old, int64_t successor_first_ns) {
  Stream& s = streams_.at(old);
  s.succeeded = true;
  if (!watched(s) || static_cast<double>(successor_first_ns - s.last_ns) * 1e-9 <= threshold_s(s))
    return std::nullopt;
  GapRecord g = record("restart", old.first, old.second, s);
  g.end_ns = successor_first_ns;
  return g;
}

void GapDetector::describe_participant(const std::string& prefix, const std::string& service,
                                       const std::string& host) {
  auto [it, added] = participants_.try_emplace(prefix, service, host);
  if (!added) {
    it->second = {service, host};
    return;
  }
  // A new instance of a known service (same name and host, new participant): a restart.
  for (const auto& [other, name] : participants_) {
    if (other == prefix || name != it->second) continue;
    for (auto& [key, s] : streams_) {
      if (s.succeeded || participant_prefix(key.second) != other) continue;
      // The new instance may have published the topic already (its first heartbeat came later).
      const Stream* next = nullptr;
      for (const auto& [k, n] : streams_)
        if (k.first == key.first && participant_prefix(k.second) == prefix) next = &n;
      if (!next) {
        successors_[{key.first, prefix}] = key;
      } else if (auto g = succeed(key, next->first_ns)) {
        ready_.push_back(std::move(*g));
      }
    }
  }
}

std::vector<GapRecord> GapDetector::take_ready() {
  std::vector<GapRecord> out;
  out.swap(ready_);
  return out;
}

void GapDetector::participant_stopped(const std::string& prefix) {
  for (auto& [key, s] : streams_)
    if (participant_prefix(key.second) == prefix) s.ended = true;
}

size_t GapDetector::silent(int64_t now_ns) const {
  size_t n = 0;
  for (const auto& [key, s] : streams_)
    if (!s.ended && !s.succeeded && watched(s) &&
        static_cast<double>(now_ns - s.last_ns) * 1e-9 > threshold_s(s))
      ++n;
  return n;
}

std::vector<GapRecord> GapDetector::close(int64_t now_ns) {
  std::vector<GapRecord> open;
  for (const auto& [key, s] : streams_) {
    if (s.ended || s.succeeded || !watched(s)) continue;
    if (static_cast<double>(now_ns - s.last_ns) * 1e-9 <= threshold_s(s)) continue;
    GapRecord g = record("open", key.first, key.second, s);
    g.end_ns = now_ns;
    open.push_back(std::move(g));
  }
  streams_.clear();
  successors_.clear();
  return open;
}

}  // namespace ceac::recording
