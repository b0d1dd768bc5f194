#pragma once
// Loop-period statistics over a sliding window, for the health heartbeat. Not thread-safe: one
// owner ticks it, snapshots are copied out under the owner's lock.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace ceac::util {

struct LoopSnapshot {
  uint64_t iterations = 0;
  double period_target_s = 0.0;
  double period_mean_s = 0.0;
  double period_p99_s = 0.0;
  double period_max_s = 0.0;
  uint64_t overruns = 0;  ///< periods longer than 1.5x the target
};

class LoopStats {
 public:
  explicit LoopStats(double period_target_s = 0.0, size_t window = 1000)
      : target_s_(period_target_s), window_(window) {
    periods_.reserve(window);
  }

  /// Records one iteration starting at `now_ns` (monotonic).
  void tick(int64_t now_ns) {
    ++iterations_;
    if (last_ns_ != 0) {
      const double period = static_cast<double>(now_ns - last_ns_) * 1e-9;
      if (periods_.size() < window_) {
        periods_.push_back(period);
      } else {
        periods_[next_] = period;
      }
      next_ = (next_ + 1) % window_;
      if (target_s_ > 0 && period > 1.5 * target_s_) ++overruns_;
    }
    last_ns_ = now_ns;
  }

  LoopSnapshot snapshot() const {
    LoopSnapshot s;
    s.iterations = iterations_;
    s.period_target_s = target_s_;
    s.overruns = overruns_;
    if (periods_.empty()) return s;
    std::vector<double> sorted = periods_;
    std::sort(sorted.begin(), sorted.end());
    double sum = 0;
    for (double p : sorted) sum += p;
    s.period_mean_s = sum / static_cast<double>(sorted.size());
    s.period_p99_s = sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.99 * sorted.size()))];
    s.period_max_s = sorted.back();
    return s;
  }

 private:
  double target_s_;
  size_t window_;
  std::vector<double> periods_;
  size_t next_ = 0;
  int64_t last_ns_ = 0;
  uint64_t iterations_ = 0;
  uint64_t overruns_ = 0;
};

}  // namespace ceac::util
