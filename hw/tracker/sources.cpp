#include "tracker/sources.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <thread>

#include "util/clock.hpp"
#include "util/csv.hpp"

namespace ceac::hw {

namespace {

class UdpSource : public PoseSource {
 public:
  UdpSource(const std::string& address, int port) : where_(address + ":" + std::to_string(port)) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0)
      throw std::runtime_error("cannot create UDP socket: " + std::string(strerror(errno)));
    // No SO_REUSEADDR: a second tracker on the same port must fail to start, not silently take
    // the datagrams.
    int rcvbuf = 1 << 20;  // bursts must not overflow the kernel buffer
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    if (::inet_pton(AF_INET, address.c_str(), &addr.sin_addr) != 1) {
      ::close(fd_);
      throw std::runtime_error("UDP bind address '" + address + "' is not an IPv4 address");
    }
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      const std::string why = strerror(errno);
      ::close(fd_);
      throw std::runtime_error("cannot bind UDP " + where_ + ": " + why);
    }
  }
  ~UdpSource() override { ::close(fd_); }

  bool poll(int timeout_ms, std::vector<SourceEvent>& out) override {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return true;
    // Drain what is queued, so a burst does not build latency, but at most kMaxDrain datagrams
    // per call: under a flood the caller still publishes and reports its health.
    constexpr int kMaxDrain = 256;
    for (int k = 0; k < kMaxDrain; ++k) {
      const ssize_t n = ::recv(fd_, buffer_.data(), buffer_.size(), MSG_DONTWAIT | MSG_TRUNC);
      if (n < 0) break;
      const int64_t arrival = util::wall_ns();
      if (static_cast<size_t>(n) > buffer_.size()) {  // cut by the kernel: refuse it whole
        out.push_back({util::error_status("datagram of " + std::to_string(n) +
                                          " bytes, longer than the buffer")});
        continue;
      }
      const auto rows = split_rows(std::string(buffer_.data(), static_cast<size_t>(n)));
      if (rows.empty()) out.push_back({util::error_status("datagram without a row")});
      for (const auto& row : rows) {
        SourceEvent e{parse_pose_row(row)};
        if (e.pose) e.pose->arrival_ns = arrival;
        out.push_back(std::move(e));
      }
    }
    return true;
  }
  std::string describe() const override { return "udp://" + where_; }

 private:
  int fd_ = -1;
  std::string where_;
  std::vector<char> buffer_ = std::vector<char>(65536);  // the largest UDP payload
};

class CsvSource : public PoseSource {
 public:
  CsvSource(const std::string& path, double speed, bool loop)
      : path_(path), speed_(speed), loop_(loop) {
    const util::CsvTable table = util::read_csv(path);
    const auto t_col = table.find("time") ? table.find("time") : table.find("t");
    if (!t_col) throw util::CsvError(path + ":1: missing column 'time' (or 't')");
    const size_t qw = table.require("qw"), qx = table.require("qx"), qy = table.require("qy"),
                 qz = table.require("qz");
    const auto x = table.find("x"), y = table.find("y"), z = table.find("z");
    const auto index = table.find("index");
    for (size_t r = 0; r < table.rows.size(); ++r) {
      PoseSample s;
      s.index = index ? static_cast<uint64_t>(table.number(r, *index)) : r;
      s.device_time_s = table.number(r, *t_col);
      if (x && y && z)
        s.position_m = {table.number(r, *x), table.number(r, *y), table.number(r, *z)};
      s.q_wxyz = {table.number(r, qw), table.number(r, qx), table.number(r, qy),
                  table.number(r, qz)};
      samples_.push_back(s);
    }
    if (samples_.empty()) throw util::CsvError(path + ": no data rows");
  }

  bool poll(int timeout_ms, std::vector<SourceEvent>& out) override {
    if (next_ >= samples_.size()) {
      if (!loop_) return false;
      next_ = 0;
      start_ns_ = 0;
      ++laps_;
    }
    const int64_t now = util::monotonic_ns();
    if (start_ns_ == 0) start_ns_ = now;
    const double t0 = samples_.front().device_time_s;
    const double lap = samples_.back().device_time_s - t0 + 0.01;
    auto due_ns = [&](size_t i) {
      if (speed_ <= 0) return start_ns_;
      return start_ns_ + util::s_to_ns((samples_[i].device_time_s - t0) / speed_);
    };
    const int64_t wait = due_ns(next_) - now;
    if (wait > 0) {
      const int64_t cap = static_cast<int64_t>(timeout_ms) * 1'000'000;
      std::this_thread::sleep_for(std::chrono::nanoseconds(std::min(wait, cap)));
      if (wait > cap) return true;
    }
    const int64_t now2 = util::monotonic_ns();
    while (next_ < samples_.size() && due_ns(next_) <= now2) {
      PoseSample s = samples_[next_++];
      s.device_time_s += laps_ * lap;  // time keeps increasing across laps
      s.arrival_ns = util::wall_ns();
      out.push_back({s});
      if (speed_ <= 0 && out.size() >= 64) break;
    }
    return true;
  }
  std::string describe() const override { return "csv://" + path_; }

 private:
  std::string path_;
  double speed_;
  bool loop_;
  std::vector<PoseSample> samples_;
  size_t next_ = 0;
  int64_t start_ns_ = 0;
  int laps_ = 0;
};

class SimSource : public PoseSource {
 public:
  explicit SimSource(const SimProfile& p)
      : p_(p), rng_(p.seed), noise_(0.0, std::max(p.noise_deg, 0.0)) {}

  bool poll(int timeout_ms, std::vector<SourceEvent>& out) override {
    const int64_t now = util::monotonic_ns();
    if (start_ns_ == 0) start_ns_ = now;
    const int64_t period = util::s_to_ns(1.0 / p_.rate_hz);
    const int64_t due = start_ns_ + static_cast<int64_t>(count_) * period;
    if (due > now) {
      const int64_t cap = static_cast<int64_t>(timeout_ms) * 1'000'000;
      std::this_thread::sleep_for(std::chrono::nanoseconds(std::min(due - now, cap)));
      if (due - now > cap) return true;
    }
    const double t = static_cast<double>(count_) / p_.rate_hz;
    PoseSample s =
        pose_for_flexion(sim_profile_deg(p_, t) + (p_.noise_deg > 0 ? noise_(rng_) : 0.0));
    s.index = count_++;
    s.device_time_s = t;
    s.arrival_ns = util::wall_ns();
    out.push_back({s});
    return true;
  }
  std::string describe() const override { return "sim://" + p_.kind; }

 private:
  SimProfile p_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
  int64_t start_ns_ = 0;
  uint64_t count_ = 0;
};

}  // namespace

double sim_profile_deg(const SimProfile& p, double t) {
  double phi = p.sway_deg * std::sin(2 * M_PI * p.sway_hz * t);
  const double u = t - p.start_s;
  if (u >= 0) {
    if (p.kind == "step") {
      if (p.period_s <= 0 || u < p.period_s) phi += p.amplitude_deg;
    } else if (p.kind == "ramp") {
      phi += std::copysign(std::fmin(std::fabs(p.ramp_deg_s) * u, std::fabs(p.amplitude_deg)),
                           p.amplitude_deg);
    } else if (p.kind == "sine") {
      phi += p.amplitude_deg * std::sin(2 * M_PI * u / p.period_s);
    }
  }
  return phi;
}

PoseSample pose_for_flexion(double phi_deg) {
  PoseSample s;
  const double half = phi_deg * M_PI / 360.0;
  s.q_wxyz = {std::cos(half), -std::sin(half), 0.0, 0.0};
  // The tracker sits between the shoulder blades, ~0.5 m above the hips (pivot).
  s.position_m = {0.0, 0.9 + 0.5 * std::cos(2 * half), -0.5 * std::sin(2 * half)};
  return s;
}

std::unique_ptr<PoseSource> make_udp_source(const std::string& bind_address, int port) {
  return std::make_unique<UdpSource>(bind_address, port);
}
std::unique_ptr<PoseSource> make_csv_source(const std::string& path, double speed, bool loop) {
  return std::make_unique<CsvSource>(path, speed, loop);
}
std::unique_ptr<PoseSource> make_sim_source(const SimProfile& profile) {
  if (profile.kind != "still" && profile.kind != "step" && profile.kind != "ramp" &&
      profile.kind != "sine")
    throw std::invalid_argument("sim profile '" + profile.kind +
                                "' is unknown (still, step, ramp, sine)");
  if (!(profile.rate_hz > 0 && profile.rate_hz <= 10000))
    throw std::invalid_argument("sim rate_hz must be in (0, 10000]");
  return std::make_unique<SimSource>(profile);
}

}  // namespace ceac::hw
