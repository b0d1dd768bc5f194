#pragma once
// Small helpers for sysfs attribute files: one value per file, written whole, errors with errno.
#include <string>

#include "util/status.hpp"

namespace ceac::hw::pwm {

/// Writes `value` to `path` (open, write, close). The error says "<path>: <strerror>".
util::Status write_attr(const std::string& path, const std::string& value);
/// Reads the whole file, trailing whitespace removed, or the error ("<path>: <strerror>").
util::Expected<std::string> read_attr(const std::string& path);
/// Waits until `path` exists, up to `timeout_ms` (the kernel/udev creates exported nodes
/// asynchronously). True if it exists.
bool wait_for(const std::string& path, int timeout_ms);

}  // namespace ceac::hw::pwm
