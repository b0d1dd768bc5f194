#pragma once
// One named spdlog logger per service: console, plus an optional size-rotating file.
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace ceac::util {

struct LogOptions {
  std::string level = "info";  ///< trace, debug, info, warn, error, critical, off
  std::string file;            ///< rotating log file; empty = console only
  size_t max_file_bytes = size_t{10} * 1024 * 1024;  ///< rotate after this size (bytes)
  size_t max_files = 3;                              ///< rotated files kept
  /// Log from a background thread. If the sinks cannot keep up (a pipe nobody reads, a stalled
  /// disk) the oldest queued messages are dropped: the caller never blocks. For control loops.
  bool non_blocking = false;
};

/// Creates (or replaces) the logger `name`, makes it the default, and returns it.
/// Throws std::runtime_error for an unknown level or an unwritable log file.
/// Call flush_logging() before the process exits so that queued messages are written.
std::shared_ptr<spdlog::logger> setup_logging(const std::string& name, const LogOptions& options);

/// Writes what non-blocking loggers still hold and stops their thread (at exit).
void flush_logging();

}  // namespace ceac::util
