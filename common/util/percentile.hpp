#pragma once
// Percentiles of measured samples (latencies, jitters), the one convention of the monitor and
// the latency benchmarks: the nearest rank at or above q, element floor(q * n) of the sorted
// values, clamped to the last (q = 0.5: the upper median; q = 1: the maximum).
#include <algorithm>
#include <cstddef>
#include <vector>

namespace ceac::util {

/// The q-th (0..1) percentile of `v`; 0 when `v` is empty.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace ceac::util
