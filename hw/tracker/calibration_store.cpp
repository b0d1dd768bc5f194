#include "tracker/calibration_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "util/config.hpp"
#include "util/errno_text.hpp"

namespace ceac::hw {

namespace fs = std::filesystem;

std::string state_directory() {
  auto env = [](const char* name) -> std::string {
    const char* v = std::getenv(name);
    return v && *v ? v : "";
  };
  if (auto d = env("CEAC_STATE_DIR"); !d.empty()) return d;
  if (auto d = env("STATE_DIRECTORY"); !d.empty()) return d.substr(0, d.find(':'));
  if (auto d = env("XDG_STATE_HOME"); !d.empty()) return d + "/ceac";
  if (auto d = env("HOME"); !d.empty()) return d + "/.local/state/ceac";
  return "";
}

std::string default_calibration_file(const std::string& source_id) {
  const std::string dir = state_directory();
  if (dir.empty()) return "";
  std::string name = source_id;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  return dir + "/tracker-" + name + ".calibration";
}

namespace {

template <size_t N>
std::array<double, N> array_key(const util::ConfigReader& r, const std::string& key) {
  const auto v = r.require<std::vector<double>>(key);
  if (v.size() != N)
    throw util::ConfigError(r.source() + ": key '" + key + "' must have " + std::to_string(N) +
                            " numbers");
  std::array<double, N> a{};
  for (size_t i = 0; i < N; ++i) a[i] = v[i];
  return a;
}

template <size_t N>
std::string list(const std::array<double, N>& a) {
  char b[40];
  std::string s = "[";
  for (size_t i = 0; i < N; ++i) {
    std::snprintf(b, sizeof b, "%s%.17g", i ? ", " : "", a[i]);
    s += b;
  }
  return s + "]";
}

}  // namespace

util::Expected<std::optional<StoredCalibration>> load_calibration(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec) && !ec) return std::optional<StoredCalibration>{};
  try {
    auto r = util::ConfigReader::from_file(path);
    StoredCalibration c;
    const auto id = r.require<uint64_t>("calibration_id");
    if (id == 0 || id > 0xffffffffu)
      return util::error_status(path + ": calibration_id must be in 1..2^32-1");
    c.calibration_id = static_cast<uint32_t>(id);
    c.source_id = r.require<std::string>("source_id");
    c.q_wxyz = array_key<4>(r, "q_wxyz");
    c.position_m = array_key<3>(r, "position_m");
    c.device_time_s = r.get<double>("device_time_s", 0.0);
    c.taken_wall_ns = r.get<int64_t>("taken_wall_ns", 0);
    c.up = array_key<3>(r, "axes_up");
    c.forward = array_key<3>(r, "axes_forward");
    c.request_id = r.get<uint64_t>("request_id", 0);
    double norm = 0;
    for (double x : c.q_wxyz) norm += x * x;
    if (!(std::fabs(std::sqrt(norm) - 1.0) < 1e-6))
      return util::error_status(path + ": q_wxyz is not a unit quaternion");
    return std::optional<StoredCalibration>{c};
  } catch (const std::exception& e) {
    return util::error_status(e.what());
  }
}

util::Status save_calibration(const std::string& path, const StoredCalibration& c) {
  std::ostringstream s;
  s << "# ceac-tracker calibration: the pose it was taken on. Written by ceac-tracker on each\n"
       "# calibration (ceac calibrate); a restarted tracker rebuilds its zero from it.\n"
    << "calibration_id: " << c.calibration_id << "\n"
    << "source_id: \"" << c.source_id << "\"\n"
    << "q_wxyz: " << list(c.q_wxyz) << "\n"
    << "position_m: " << list(c.position_m) << "\n";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", c.device_time_s);
  s << "device_time_s: " << b << "\n"
    << "taken_wall_ns: " << c.taken_wall_ns << "\n"
    << "axes_up: " << list(c.up) << "\n"
    << "axes_forward: " << list(c.forward) << "\n"
    << "request_id: " << c.request_id << "\n";
  const std::string text = s.str();
  std::error_code ec;
  const fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  if (ec)
    return util::error_status("cannot create " + p.parent_path().string() + ": " + ec.message());
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return util::error_status("cannot write " + tmp + ": " + util::errno_text(errno));
  const bool written = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  const bool synced = written && ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!synced || std::rename(tmp.c_str(), path.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return util::error_status("cannot write " + path + ": " +
                              util::errno_text(synced ? errno : err));
  }
  return util::ok_status();
}

uint32_t next_calibration_id(uint32_t previous, int64_t wall_ns) {
  const int64_t s = wall_ns / 1'000'000'000;
  const uint32_t by_time = s > 0 && s < 0xffffffffLL ? static_cast<uint32_t>(s) : 0u;
  if (previous == 0xffffffffu) return 1;  // wrapped (after 2106): any change is a new id
  return std::max(by_time, previous + 1);
}

}  // namespace ceac::hw
