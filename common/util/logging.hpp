#pragma once
// One named spdlog logger per service: console, plus an optional size-rotating file.
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace ceac::util {

struct LogOptions {
  std::string level = "info";                ///< trace, debug, info, warn, error, critical, off
  std::string file;                          ///< rotating log file; empty = console only
  size_t max_file_bytes = 10 * 1024 * 1024;  ///< rotate after this size (bytes)
  size_t max_files = 3;                      ///< rotated files kept
};

/// Creates (or replaces) the logger `name`, makes it the default, and returns it.
/// Throws std::runtime_error for an unknown level or an unwritable log file.
std::shared_ptr<spdlog::logger> setup_logging(const std::string& name, const LogOptions& options);

}  // namespace ceac::util
