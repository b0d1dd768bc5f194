#include "tracker/sources.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>
#include <thread>

#include "util/clock.hpp"
#include "util/csv.hpp"
#include "util/errno_text.hpp"
#include "util/receive_stamp.hpp"
#include "util/source_lock.hpp"

namespace ceac::hw {

namespace {

class UdpSource : public PoseSource {
 public:
  explicit UdpSource(const UdpOptions& o)
      : options_(o), where_(o.bind_address + ":" + std::to_string(o.port)) {
    auto filter = SenderFilter::parse(o.allowed_senders);
    if (!filter) throw std::invalid_argument("udp.allowed_senders: " + filter.status().message());
    filter_ = std::move(*filter);
    if (o.max_rows_per_poll < 1 || o.max_rows_per_datagram < 1)
      throw std::invalid_argument("UDP row limits must be at least 1");
    if (!(o.sender_release_s > 0.0) || o.sender_release_s > 3600.0)
      throw std::invalid_argument("udp.sender_release_s must be in (0, 3600] s");
    lock_ = util::SourceLock({}, util::s_to_ns(o.sender_release_s));
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("cannot create UDP socket: " + util::errno_text(errno));
    // No SO_REUSEADDR: a second tracker on the same port must fail to start, not silently take
    // the datagrams.
    int rcvbuf = 1 << 20;  // bursts must not overflow the kernel buffer
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
    int on = 1;  // the kernel's arrival stamp: what a stall of this process cannot change
    ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(o.port));
    if (::inet_pton(AF_INET, o.bind_address.c_str(), &addr.sin_addr) != 1) {
      ::close(fd_);
      throw std::runtime_error("UDP bind address '" + o.bind_address + "' is not an IPv4 address");
    }
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      const std::string why = util::errno_text(errno);
      ::close(fd_);
      throw std::runtime_error("cannot bind UDP " + where_ + ": " + why);
    }
  }
  ~UdpSource() override { ::close(fd_); }

  bool poll(int timeout_ms, std::vector<SourceEvent>& out) override {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return true;
    // Drain what is queued, so a burst does not build latency, but at most max_rows_per_poll
    // rows (not datagrams: one 64 KiB datagram holds thousands) per call, so that under a
    // flood the caller still publishes and reports its health.
    int rows_left = options_.max_rows_per_poll;
    while (rows_left > 0) {
      sockaddr_in from{};
      iovec iov{buffer_.data(), buffer_.size()};
      alignas(cmsghdr) char control[util::kReceiveStampControlBytes];
      msghdr msg{};
      msg.msg_name = &from;
      msg.msg_namelen = sizeof(from);
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof(control);
      const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_TRUNC);
      if (n < 0) break;
      const int64_t now_wall = util::wall_ns(), now_mono = util::monotonic_ns();
      const int64_t arrival = util::kernel_receive_ns(msg, now_wall);
      // Both clocks read together: the monotonic instant of the kernel's stamp.
      const int64_t arrival_mono = now_mono - std::max<int64_t>(0, now_wall - arrival);
      --rows_left;
      if (!filter_.allows(from.sin_addr.s_addr)) {
        out.push_back(
            {util::error_status("datagram from " + ip_text(from) + ", not in udp.allowed_senders"),
             Rejection::kSender});
        continue;
      }
      if (static_cast<size_t>(n) > buffer_.size() || (msg.msg_flags & MSG_TRUNC)) {
        // cut by the kernel: refuse it whole
        out.push_back({util::error_status("datagram of " + std::to_string(n) +
                                          " bytes, longer than the buffer")});
        continue;
      }
      const std::string datagram(buffer_.data(), static_cast<size_t>(n));
      const size_t rows_in = count_rows(datagram);
      if (rows_in > static_cast<size_t>(options_.max_rows_per_datagram)) {
        out.push_back(
            {util::error_status("datagram of " + std::to_string(rows_in) + " rows (at most " +
                                std::to_string(options_.max_rows_per_datagram) + ")"),
             Rejection::kTooManyRows});
        continue;
      }
      const auto rows = split_rows(datagram);
      if (rows.empty()) out.push_back({util::error_status("datagram without a row")});
      rows_left -= std::max<int>(0, static_cast<int>(rows.size()) - 1);
      parsed_.clear();
      bool any_pose = false;
      for (const auto& row : rows) {
        Rejection kind = Rejection::kUnparsable;
        SourceEvent e{parse_pose_row(row, &kind), kind};
        if (e.pose) {
          e.pose->arrival_ns = arrival;
          e.pose->arrival_mono_ns = arrival_mono;
          any_pose = true;
        }
        parsed_.push_back(std::move(e));
      }
      // Only a datagram with a row takes or keeps the lock: garbage cannot lock the port. Another
      // sender's garbage is that sender's (rejected_other_sender), not the followed link's noise.
      std::string sender;
      if (!any_pose && lock_.locked()) {
        sender = address_text(from);
        if (sender != lock_.source()) {
          out.push_back({util::error_status("datagram from " + sender + " refused: following " +
                                            lock_.source()),
                         Rejection::kOtherSender});
          continue;
        }
      }
      if (any_pose) {
        sender = address_text(from);
        const auto verdict = lock_.check(sender, {}, arrival_mono);
        if (!util::SourceLock::accepted(verdict)) {
          out.push_back({util::error_status("datagram from " + sender + " refused: following " +
                                            lock_.source() + " (until it is silent for " +
                                            seconds_text(options_.sender_release_s) + ")"),
                         Rejection::kOtherSender});
          continue;
        }
        if (verdict == util::SourceLock::Verdict::kSwitched)
          for (auto& e : parsed_)
            if (e.pose) {
              e.new_sender = sender;
              break;
            }
      }
      for (auto& e : parsed_) out.push_back(std::move(e));
    }
    return true;
  }
  std::string describe() const override { return "udp://" + where_; }

 private:
  static size_t count_rows(const std::string& d) {
    size_t rows = 0, len = 0;
    for (char c : d) {
      if (c == '\n') {
        rows += len > 0;
        len = 0;
      } else if (c != '\r') {
        ++len;
      }
    }
    return rows + (len > 0);
  }

  static std::string seconds_text(double s) {
    char text[32];
    std::snprintf(text, sizeof(text), "%g s", s);
    return text;
  }
  static std::string ip_text(const sockaddr_in& from) {
    char text[INET_ADDRSTRLEN] = "?";
    ::inet_ntop(AF_INET, &from.sin_addr, text, sizeof(text));
    return text;
  }
  static std::string address_text(const sockaddr_in& from) {
    return ip_text(from) + ":" + std::to_string(ntohs(from.sin_port));
  }

  UdpOptions options_;
  SenderFilter filter_;
  util::SourceLock lock_;
  std::vector<SourceEvent> parsed_;  // one datagram's rows, before its sender is checked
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
    // A loop that takes no time would replay laps as fast as the CPU goes, forever.
    if (loop_ && !(speed_ > 0))
      throw util::CsvError(path + ": a looped replay needs a speed > 0 (got " +
                           std::to_string(speed_) + ")");
    if (loop_ && !(samples_.back().device_time_s > samples_.front().device_time_s))
      throw util::CsvError(path + ": a looped replay needs rows that span some time (every row's " +
                           "time is " + std::to_string(samples_.front().device_time_s) + " s)");
  }

  bool poll(int timeout_ms, std::vector<SourceEvent>& out) override {
    if (next_ >= samples_.size()) {
      if (!loop_) return false;
      next_ = 0;
      start_ns_ += util::s_to_ns(lap_s() / speed_);  // the next lap starts when this one ends
      ++laps_;
    }
    const int64_t now = util::monotonic_ns();
    if (start_ns_ == 0) start_ns_ = now;
    const double t0 = samples_.front().device_time_s;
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
      s.device_time_s += static_cast<double>(laps_) * lap_s();  // time goes on across laps
      s.arrival_ns = util::wall_ns();
      s.arrival_mono_ns = util::monotonic_ns();
      out.push_back({s});
      if (speed_ <= 0 && out.size() >= 64) break;
    }
    return true;
  }
  std::string describe() const override { return "csv://" + path_; }

 private:
  static constexpr double kLapGap_s = 0.01;  // between a lap's last row and the next one's first
  /// One lap's duration in the recording's time: its span and the gap to the next lap.
  double lap_s() const {
    return samples_.back().device_time_s - samples_.front().device_time_s + kLapGap_s;
  }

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
    s.arrival_mono_ns = util::monotonic_ns();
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

util::Expected<SenderFilter> SenderFilter::parse(const std::vector<std::string>& entries) {
  if (entries.empty())
    return util::error_status("empty (list the tracker PC's address, or 0.0.0.0/0 for any)");
  SenderFilter f;
  for (const auto& e : entries) {
    const size_t slash = e.find('/');
    const std::string ip = e.substr(0, slash);
    int bits = 32;
    if (slash != std::string::npos) {
      const std::string b = e.substr(slash + 1);
      char* end = nullptr;
      const long v = b.empty() ? -1 : std::strtol(b.c_str(), &end, 10);
      if (v < 0 || v > 32 || end != b.c_str() + b.size())
        return util::error_status("'" + e + "': prefix length must be 0..32");
      bits = static_cast<int>(v);
    }
    in_addr a{};
    if (::inet_pton(AF_INET, ip.c_str(), &a) != 1)
      return util::error_status("'" + e + "' is not an IPv4 address or network");
    const uint32_t mask = bits == 0 ? 0u : ~uint32_t{0} << (32 - bits);
    f.nets_.push_back({ntohl(a.s_addr) & mask, mask});
  }
  return f;
}

bool SenderFilter::allows(uint32_t address_be) const {
  const uint32_t a = ntohl(address_be);
  for (const auto& n : nets_)
    if ((a & n.mask) == n.address) return true;
  return false;
}

bool SenderFilter::loopback_only() const {
  for (const auto& n : nets_)
    if (n.mask < 0xff000000u || (n.address >> 24) != 127u) return false;
  return true;
}

std::unique_ptr<PoseSource> make_udp_source(const UdpOptions& options) {
  return std::make_unique<UdpSource>(options);
}
std::unique_ptr<PoseSource> make_udp_source(const std::string& bind_address, int port) {
  UdpOptions o;
  o.bind_address = bind_address;
  o.port = port;
  return make_udp_source(o);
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
