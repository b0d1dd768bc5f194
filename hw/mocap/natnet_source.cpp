#include "mocap/natnet_source.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "util/clock.hpp"

namespace ceac::hw::mocap {

namespace {
in_addr parse_address(const std::string& text, const char* what) {
  in_addr addr{};
  if (inet_pton(AF_INET, text.c_str(), &addr) != 1)
    throw std::runtime_error(std::string("NatNet: ") + what + " '" + text +
                             "' is not an IPv4 address");
  return addr;
}
}  // namespace

NatNetSource::NatNetSource(NatNetOptions options) : options_(std::move(options)) {
  if (options_.natnet_major != 3)
    throw std::runtime_error("NatNet: bitstream version " + std::to_string(options_.natnet_major) +
                             " is not supported (3)");
  socket_ = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (socket_ < 0) throw std::runtime_error(std::string("NatNet: socket: ") + std::strerror(errno));
  const int on = 1;
  // Several readers (the bridge, a recorder) may share the multicast port.
  setsockopt(socket_, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  const int buffer = 4 << 20;
  setsockopt(socket_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(options_.port));
  addr.sin_addr = parse_address(options_.bind_address, "bind address");
  if (::bind(socket_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string why = std::strerror(errno);
    ::close(socket_);
    throw std::runtime_error("NatNet: cannot bind " + options_.bind_address + ":" +
                             std::to_string(options_.port) + ": " + why);
  }
  socklen_t len = sizeof addr;
  getsockname(socket_, reinterpret_cast<sockaddr*>(&addr), &len);
  bound_port_ = ntohs(addr.sin_port);
  if (!options_.multicast_group.empty()) {
    ip_mreq mreq{};
    mreq.imr_multiaddr = parse_address(options_.multicast_group, "multicast group");
    mreq.imr_interface = parse_address(options_.multicast_interface, "multicast interface");
    if (setsockopt(socket_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
      const std::string why = std::strerror(errno);
      ::close(socket_);
      throw std::runtime_error("NatNet: cannot join " + options_.multicast_group + ": " + why);
    }
  }
}

NatNetSource::~NatNetSource() {
  if (socket_ >= 0) ::close(socket_);
}

std::map<std::string, uint64_t> NatNetSource::counters() const {
  return {{"natnet_packets", packets_},
          {"natnet_frames", frames_},
          {"natnet_bad_packets", bad_packets_},
          {"natnet_other_messages", other_messages_},
          {"natnet_pen_missing", pen_missing_}};
}

std::optional<MocapSample> NatNetSource::next(double timeout_s) {
  std::vector<uint8_t> buffer(65536);
  const int64_t deadline_ns = util::monotonic_ns() + util::s_to_ns(timeout_s);
  while (true) {
    const int64_t left_ns = deadline_ns - util::monotonic_ns();
    if (left_ns <= 0) return std::nullopt;
    pollfd pfd{socket_, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(left_ns / 1000000 + 1));
    if (ready <= 0) {
      if (ready < 0 && errno != EINTR) last_error_ = std::strerror(errno);
      continue;
    }
    const ssize_t n = ::recv(socket_, buffer.data(), buffer.size(), 0);
    if (n < 0) continue;
    ++packets_;
    const NatNetParse parsed =
        parse_natnet_packet(buffer.data(), static_cast<size_t>(n), options_.natnet_major);
    if (parsed.other_message) {
      ++other_messages_;
      continue;
    }
    if (!parsed.frame) {
      ++bad_packets_;
      last_error_ = parsed.error;
      continue;
    }
    ++frames_;
    MocapSample s;
    s.frame = parsed.frame->frame_number;
    s.sample_time_ns = util::wall_ns();  // Motive's clock is not ours: time of arrival
    const NatNetRigidBody* pen = parsed.frame->find(options_.pen_rigid_body_id);
    if (pen == nullptr) ++pen_missing_;
    s.pen_valid = pen != nullptr && pen->tracked;
    if (pen != nullptr) {
      const Eigen::Quaterniond q = pen->orientation.cast<double>().normalized();
      s.pen_m = pen->position.cast<double>() + q * options_.pen_tip_offset_m;
    }
    return s;
  }
}

}  // namespace ceac::hw::mocap
