#include "realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "util/errno_text.hpp"

namespace ceac::controller {

util::Status lock_memory(const RealtimeConfig& config) {
  if (!config.lock_memory) return {};
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    return util::error_status(
        std::string("realtime.lock_memory: mlockall failed: ") + util::errno_text(errno) +
        " (needs CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK: LimitMEMLOCK=infinity in the "
        "systemd unit, or `ulimit -l unlimited`)");
  return {};
}

util::Status make_thread_realtime(const RealtimeConfig& config) {
  if (config.priority <= 0) return {};
  sched_param param{};
  param.sched_priority = config.priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (err != 0)
    return util::error_status("realtime.priority " + std::to_string(config.priority) +
                              ": SCHED_FIFO refused: " + util::errno_text(err) +
                              " (needs CAP_SYS_NICE or RLIMIT_RTPRIO >= the priority: "
                              "LimitRTPRIO= in the systemd unit, or run as root)");
  return {};
}

}  // namespace ceac::controller
