#include "pwm/sysfs_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>

#include "util/errno_text.hpp"

namespace ceac::hw::pwm {

util::Status write_attr(const std::string& path, const std::string& value) {
  // O_TRUNC so that writing a shorter value into a regular file (tests) leaves no stale digits;
  // sysfs ignores it.
  const int fd = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) return util::error_status(path + ": " + util::errno_text(errno));
  const ssize_t n = ::write(fd, value.data(), value.size());
  const int err = errno;
  ::close(fd);
  if (n != static_cast<ssize_t>(value.size()))
    return util::error_status(path + ": cannot write '" + value +
                              "': " + util::errno_text(n < 0 ? err : EIO));
  return util::ok_status();
}

util::Expected<std::string> read_attr(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return util::error_status(path + ": " + util::errno_text(errno));
  std::string out;
  char buf[128];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(n));
  const int err = errno;
  ::close(fd);
  if (n < 0) return util::error_status(path + ": cannot read: " + util::errno_text(err));
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ' || out.back() == '\r'))
    out.pop_back();
  return out;
}

bool wait_for(const std::string& path, int timeout_ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::error_code ec;
  while (!std::filesystem::exists(path, ec)) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace ceac::hw::pwm
