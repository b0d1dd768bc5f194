#include "clock/clock_offset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "util/clock.hpp"

namespace ceac::clock {

int64_t WallClock::now_ns() const { return util::wall_ns() + offset_ns_; }

// Differences first: epoch times are ~1.8e18 ns, their sums would overflow int64.
int64_t offset_ns(const ProbeTimes& p) { return ((p.t2_ns - p.t1_ns) + (p.t3_ns - p.t4_ns)) / 2; }

int64_t round_trip_ns(const ProbeTimes& p) { return (p.t4_ns - p.t1_ns) - (p.t3_ns - p.t2_ns); }

util::Status check(const ProbeTimes& p) {
  if (p.t1_ns <= 0 || p.t2_ns <= 0 || p.t3_ns <= 0 || p.t4_ns <= 0)
    return util::Status::error("probe time missing");
  if (p.t4_ns < p.t1_ns) return util::Status::error("probe answered before it was sent");
  if (p.t3_ns < p.t2_ns) return util::Status::error("host answered before the request arrived");
  if (round_trip_ns(p) < 0) return util::Status::error("negative round trip (a clock stepped)");
  return util::ok_status();
}

util::Status OffsetEstimator::add(const ProbeTimes& p) {
  if (auto s = check(p); !s.ok()) {
    ++refused_;
    return s;
  }
  probes_.push_back(p);
  while (probes_.size() > window_) probes_.pop_front();
  return util::ok_status();
}

namespace {
OffsetEstimate of(const ProbeTimes& p, size_t samples) {
  return {true, offset_ns(p), round_trip_ns(p), p.t4_ns, samples};
}
}  // namespace

OffsetEstimate OffsetEstimator::estimate() const {
  if (probes_.empty()) return {};
  const auto best = std::min_element(
      probes_.begin(), probes_.end(),
      [](const ProbeTimes& a, const ProbeTimes& b) { return round_trip_ns(a) < round_trip_ns(b); });
  return of(*best, probes_.size());
}

OffsetEstimate OffsetEstimator::last() const {
  if (probes_.empty()) return {};
  return of(probes_.back(), probes_.size());
}

void OffsetTimeline::add(int64_t reference_ns, int64_t offset) {
  // Kept on the host's axis (reference + offset): the look-up gets host timestamps.
  const int64_t host_ns = reference_ns + offset;
  if (!points_.empty() && host_ns < points_.back().first) sorted_ = false;
  points_.emplace_back(host_ns, offset);
}

void OffsetTimeline::sort() const {
  if (sorted_) return;
  std::stable_sort(points_.begin(), points_.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  sorted_ = true;
}

int64_t OffsetTimeline::offset_at_host_ns(int64_t host_ns) const {
  if (points_.empty()) return 0;
  sort();
  auto it = std::upper_bound(points_.begin(), points_.end(), host_ns,
                             [](int64_t t, const auto& p) { return t < p.first; });
  if (it == points_.begin()) return it->second;
  return std::prev(it)->second;
}

std::pair<int64_t, int64_t> OffsetTimeline::range_ns() const {
  if (points_.empty()) return {0, 0};
  int64_t lo = points_.front().second, hi = lo;
  for (const auto& p : points_) lo = std::min(lo, p.second), hi = std::max(hi, p.second);
  return {lo, hi};
}

std::string describe_offset(int64_t offset) {
  const char* way = offset >= 0 ? "ahead" : "behind";
  const double abs_s = std::fabs(static_cast<double>(offset)) * 1e-9;
  char b[96];
  if (abs_s < 1.0) {
    std::snprintf(b, sizeof b, "%.3f ms %s", abs_s * 1e3, way);
  } else if (abs_s < 60.0) {
    std::snprintf(b, sizeof b, "%.3f s %s", abs_s, way);
  } else {
    const long long tenths = std::llround(abs_s * 10.0);  // rounded once: no "59 min 60.0 s"
    const long long h = tenths / 36000, min = (tenths % 36000) / 600;
    const double s = static_cast<double>(tenths % 600) / 10.0;
    if (h > 0)
      std::snprintf(b, sizeof b, "%lld h %lld min %.1f s %s", h, min, s, way);
    else
      std::snprintf(b, sizeof b, "%lld min %.1f s %s", min, s, way);
  }
  return b;
}

}  // namespace ceac::clock
