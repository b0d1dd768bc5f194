#pragma once
// Clock offset between two hosts from request/response probes, as NTP does (RFC 5905 8):
//
//   t1 prober sends (prober clock)      t2 host receives (host clock)
//   t4 prober receives (prober clock)   t3 host answers  (host clock)
//   offset     = ((t2 - t1) + (t3 - t4)) / 2   host clock - prober clock
//   round trip = (t4 - t1) - (t3 - t2)         time on the network, both ways
//
// The offset is exact when both directions take as long; otherwise its error is at most half
// the round trip. The estimator keeps the last few probes and uses the one with the shortest
// round trip (the least queueing), NTP's clock filter. Pure: no DDS, no threads.
#include <cstdint>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "util/status.hpp"

namespace ceac::clock {

/// A wall clock in ns since the Unix epoch. The system one by default; a test shifts it.
class WallClock {
 public:
  /// offset_ns is added to every reading (tests only: a host whose clock is off).
  explicit WallClock(int64_t offset_ns = 0) : offset_ns_(offset_ns) {}
  int64_t now_ns() const;
  int64_t offset_ns() const { return offset_ns_; }

 private:
  int64_t offset_ns_;
};

struct ProbeTimes {
  int64_t t1_ns = 0, t2_ns = 0, t3_ns = 0, t4_ns = 0;
};

/// host clock - prober clock (ns).
int64_t offset_ns(const ProbeTimes& p);
/// Network time of the probe, both ways, without the host's turnaround (ns).
int64_t round_trip_ns(const ProbeTimes& p);
/// An error if the times cannot come from one probe (t4 before t1, t3 before t2, negative round
/// trip: a clock stepped during the probe).
util::Status check(const ProbeTimes& p);

struct OffsetEstimate {
  bool valid = false;
  int64_t offset_ns = 0;      ///< host clock - reference clock
  int64_t round_trip_ns = 0;  ///< of the probe behind the estimate; the offset is +- half of it
  int64_t measured_ns = 0;    ///< reference clock (t4) of that probe
  size_t samples = 0;         ///< probes in the window
};

class OffsetEstimator {
 public:
  /// window: probes kept (NTP keeps 8).
  explicit OffsetEstimator(size_t window = 8) : window_(window ? window : 1) {}
  /// Adds a probe; refuses (and does not keep) an impossible one.
  util::Status add(const ProbeTimes& p);
  OffsetEstimate estimate() const;
  /// The latest probe kept (its own offset and round trip), for display.
  OffsetEstimate last() const;
  uint64_t refused() const { return refused_; }

 private:
  size_t window_;
  std::deque<ProbeTimes> probes_;
  uint64_t refused_ = 0;
};

/// One host's estimates over a recording: maps the host's timestamps to the reference clock.
/// Between estimates the nearest earlier one holds (offsets drift by ppm, estimates come every
/// second); before the first, the first.
class OffsetTimeline {
 public:
  /// reference_ns: when the estimate was made (reference clock). Any order.
  void add(int64_t reference_ns, int64_t offset_ns);
  bool empty() const { return points_.empty(); }
  size_t size() const { return points_.size(); }
  /// The offset in effect at host time host_ns (host clock).
  int64_t offset_at_host_ns(int64_t host_ns) const;
  /// host_ns on the reference clock.
  int64_t to_reference_ns(int64_t host_ns) const { return host_ns - offset_at_host_ns(host_ns); }
  /// Smallest and largest offset seen (ns).
  std::pair<int64_t, int64_t> range_ns() const;

 private:
  void sort() const;
  mutable std::vector<std::pair<int64_t, int64_t>> points_;  // (host_ns, offset_ns)
  mutable bool sorted_ = true;
};

/// "+40.0 ms ahead", "1 h 0 min 0.0 s behind", "+0.120 ms ahead": an offset in words an
/// operator reads at once (positive = the host's clock is ahead of the reference).
std::string describe_offset(int64_t offset_ns);

}  // namespace ceac::clock
