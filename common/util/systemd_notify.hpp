#pragma once
// systemd's service notification protocol (sd_notify, from libsystemd): READY=1 once a service
// works, STATUS= lines for `systemctl status`, STOPPING=1, and the watchdog keep-alive of a unit
// with WatchdogSec=. Everything is a no-op when the process was not started by systemd with
// Type=notify (no NOTIFY_SOCKET), or when the build has no libsystemd.
#include <cstdint>
#include <string>

namespace ceac::util {

class SystemdNotifier {
 public:
  SystemdNotifier();  ///< reads the unit's watchdog period (WATCHDOG_USEC)

  /// The unit has WatchdogSec= set: keep_alive() must be called while the service is healthy.
  bool watchdog_enabled() const { return watchdog_ns_ > 0; }
  int64_t watchdog_period_ns() const { return watchdog_ns_; }

  void ready(const std::string& status);
  void status(const std::string& status);
  void stopping();
  /// Sends WATCHDOG=1 if half the watchdog period has passed since the last one. Call it only
  /// while healthy: a service that stops calling it is killed and restarted by systemd.
  void keep_alive(int64_t now_mono_ns);

 private:
  void send(const std::string& text);
  int64_t watchdog_ns_ = 0;
  int64_t last_keep_alive_ns_ = 0;
};

}  // namespace ceac::util
