#include "util/systemd_notify.hpp"

#ifdef CEAC_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

namespace ceac::util {

SystemdNotifier::SystemdNotifier() {
#ifdef CEAC_HAVE_SYSTEMD
  uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_ns_ = static_cast<int64_t>(usec) * 1000;
#endif
}

void SystemdNotifier::send(const std::string& text) {
#ifdef CEAC_HAVE_SYSTEMD
  sd_notify(0, text.c_str());  // best effort: a lost notification is systemd's to time out
#else
  (void)text;
#endif
}

void SystemdNotifier::ready(const std::string& status) { send("READY=1\nSTATUS=" + status); }

void SystemdNotifier::status(const std::string& status) { send("STATUS=" + status); }

void SystemdNotifier::stopping() { send("STOPPING=1"); }

void SystemdNotifier::keep_alive(int64_t now_mono_ns) {
  if (!watchdog_enabled() || now_mono_ns - last_keep_alive_ns_ < watchdog_ns_ / 2) return;
  last_keep_alive_ns_ = now_mono_ns;
  send("WATCHDOG=1");
}

}  // namespace ceac::util
