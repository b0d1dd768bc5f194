#pragma once
// Clocks in integer nanoseconds. Monotonic for intervals and deadlines, wall for timestamps that
// cross processes and machines (DDS sample times, recordings).
#include <chrono>
#include <cstdint>

namespace ceac::util {

inline int64_t monotonic_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

inline int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr double ns_to_s(int64_t ns) { return static_cast<double>(ns) * 1e-9; }
constexpr int64_t s_to_ns(double s) { return static_cast<int64_t>(s * 1e9); }

}  // namespace ceac::util
