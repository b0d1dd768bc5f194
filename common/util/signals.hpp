#pragma once
// SIGINT / SIGTERM request a clean stop: services poll stop_requested() in their loop and put the
// hardware in its safe state before exiting.
#include <atomic>
#include <csignal>

namespace ceac::util {

inline std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}

inline void install_stop_handlers() {
  auto handler = [](int) { stop_flag().store(true); };
  std::signal(SIGINT, handler);
  std::signal(SIGTERM, handler);
  std::signal(SIGPIPE, SIG_IGN);
}

inline bool stop_requested() { return stop_flag().load(); }

}  // namespace ceac::util
