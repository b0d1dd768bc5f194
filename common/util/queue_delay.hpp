#pragma once
// How long a sample waited on its way: its delay (local arrival - the sender's stamp, two clocks
// that need not be synchronised) above the smallest delay of the stream's recent samples. The
// clocks' offset is in every delay and cancels in the difference; what is left is queueing. A
// stalled receiving process (stopped, starved, swapped out) reads its socket's backlog in a
// burst when it runs again: every sample then *arrives* fresh, but its extra delay says how old
// it is. Not thread-safe: one thread calls it.
//
// The minimum is taken over two windows of `window_ns` (the current and the previous one), so
// a step of either clock that makes delays longer is forgiven within 2 windows; a step that
// makes them shorter lowers the minimum at once.
#include <algorithm>
#include <cstdint>
#include <limits>

namespace ceac::util {

class QueueDelay {
 public:
  explicit QueueDelay(int64_t window_ns) : window_ns_(std::max<int64_t>(window_ns, 1)) {}

  /// The sample's delay above the recent minimum (ns, >= 0; 0 for the first sample, and where
  /// `sent_ns` is 0 = unknown). `arrival_ns`: a monotonic local time; `sent_ns`: the sender's
  /// stamp of the sample (any clock of its own, ns).
  int64_t extra_ns(int64_t arrival_ns, int64_t sent_ns) {
    if (sent_ns == 0) return 0;
    // Saturating: garbage stamps (INT64 extremes) must not overflow.
    const int64_t delay = saturating_sub(arrival_ns, sent_ns);
    if (!started_ || arrival_ns - window_start_ns_ >= window_ns_ || arrival_ns < window_start_ns_) {
      previous_min_ = started_ ? current_min_ : delay;
      current_min_ = delay;
      window_start_ns_ = arrival_ns;
      started_ = true;
    } else {
      current_min_ = std::min(current_min_, delay);
    }
    const int64_t floor = std::min(previous_min_, current_min_);
    return saturating_sub(delay, floor);
  }

  /// Forget the stream (another source, another clock).
  void reset() { started_ = false; }

 private:
  static int64_t saturating_sub(int64_t a, int64_t b) {
    int64_t r = 0;
    if (__builtin_sub_overflow(a, b, &r))
      return b < 0 ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int64_t>::min();
    return r;
  }

  int64_t window_ns_;
  bool started_ = false;
  int64_t window_start_ns_ = 0;
  int64_t current_min_ = 0;
  int64_t previous_min_ = 0;
};

}  // namespace ceac::util
