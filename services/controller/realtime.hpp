#pragma once
// Real-time scheduling for the control thread (Linux): SCHED_FIFO at a configured priority and
// locked memory. Refused with the reason when the system does not permit it, so a controller
// that was configured real-time never runs without it unnoticed.
#include "controller_config.hpp"
#include "util/status.hpp"

namespace ceac::controller {

/// Locks the process's memory (if configured): call once, early.
util::Status lock_memory(const RealtimeConfig& config);
/// SCHED_FIFO for the calling thread (if configured). Threads it creates afterwards inherit it.
util::Status make_thread_realtime(const RealtimeConfig& config);

}  // namespace ceac::controller
