#pragma once
// SIGINT / SIGTERM request a clean stop: services poll stop_requested() in their loop and put the
// hardware in its safe state before exiting. A service that drives a motor also turns every other
// signal that would end it by default, and that someone may plausibly send, into the same
// request (install_hardware_stop_handlers): a closed SSH terminal (SIGHUP) must not leave a PWM
// output at its last duty.
#include <atomic>
#include <csignal>
#include <cstring>
#include <initializer_list>
#include <string>

namespace ceac::util {

inline std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}

/// The first signal that requested the stop (0: none yet).
inline std::atomic<int>& stop_signal_number() {
  static std::atomic<int> number{0};
  return number;
}

namespace detail {
inline void on_stop_signal(int sig) {
  int none = 0;
  stop_signal_number().compare_exchange_strong(none, sig);
  stop_flag().store(true);
}

inline void catch_signals(std::initializer_list<int> signals) {
  // The statics exist before any handler can run (their first use must not be in a handler).
  (void)stop_flag();
  (void)stop_signal_number();
  struct sigaction action;
  std::memset(&action, 0, sizeof action);
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // as std::signal on glibc: interrupted calls resume
  for (const int sig : signals) sigaction(sig, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe or socket is an error return, not a death
}
}  // namespace detail

inline void install_stop_handlers() { detail::catch_signals({SIGINT, SIGTERM}); }

/// For a service that drives hardware: SIGINT, SIGTERM, SIGHUP (a closed terminal), SIGQUIT,
/// SIGUSR1, SIGUSR2, SIGALRM and SIGXCPU / SIGXFSZ (a resource limit, RLIMIT_RTTIME under
/// SCHED_FIFO included) all request the clean stop; SIGPIPE is ignored. Install it before any
/// hardware is touched. Faults (SIGSEGV, SIGABRT ...) and SIGKILL cannot stop cleanly: systemd's
/// ExecStopPost (ceac-controller --stop-motor) covers them.
inline void install_hardware_stop_handlers() {
  detail::catch_signals(
      {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM, SIGXCPU, SIGXFSZ});
}

inline bool stop_requested() { return stop_flag().load(); }

/// "SIGHUP" for the signals above (for the log), "signal N" otherwise; "" for 0.
inline std::string signal_name(int sig) {
  switch (sig) {
    case 0:
      return "";
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    case SIGQUIT:
      return "SIGQUIT";
    case SIGUSR1:
      return "SIGUSR1";
    case SIGUSR2:
      return "SIGUSR2";
    case SIGALRM:
      return "SIGALRM";
    case SIGXCPU:
      return "SIGXCPU";
    case SIGXFSZ:
      return "SIGXFSZ";
    default:
      return "signal " + std::to_string(sig);
  }
}

}  // namespace ceac::util
