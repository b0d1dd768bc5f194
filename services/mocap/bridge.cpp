#include "bridge.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace ceac::mocap {

const char* to_string(BadPacket kind) {
  switch (kind) {
    case BadPacket::kShortHeader:
      return "short_header";
    case BadPacket::kLengthMismatch:
      return "length_mismatch";
    case BadPacket::kTruncated:
      return "truncated";
    case BadPacket::kBadCount:
      return "bad_count";
    case BadPacket::kOther:
      return "other";
  }
  return "other";
}

BadPacket classify_natnet_error(const std::string& error) {
  // The parser's messages (hw/mocap/natnet.cpp) are the contract; an unknown one is "other".
  if (error.find("shorter than its 4-byte header") != std::string::npos)
    return BadPacket::kShortHeader;
  if (error.find("header announces") != std::string::npos) return BadPacket::kLengthMismatch;
  if (error.find(": bad ") != std::string::npos) return BadPacket::kBadCount;
  if (error.find("truncated") != std::string::npos ||
      error.find("unterminated") != std::string::npos)
    return BadPacket::kTruncated;
  return BadPacket::kOther;
}

std::map<std::string, uint64_t> BridgeCounters::as_map() const {
  std::map<std::string, uint64_t> m{
      {"datagrams", datagrams},           {"frames_in", frames_in},
      {"other_messages", other_messages}, {"bad_packets", bad_packets},
      {"pen_missing", pen_missing},       {"pen_untracked", pen_untracked}};
  for (size_t k = 0; k < kBadPacketKinds; ++k)
    m[std::string("bad_packets_") + to_string(static_cast<BadPacket>(k))] = bad_by_kind[k];
  return m;
}

Bridge::Bridge(BridgeOptions options) : options_(std::move(options)) {}

std::optional<hw::mocap::MocapSample> Bridge::ingest_datagram(const uint8_t* data, size_t size,
                                                              int64_t arrival_wall_ns) {
  ++counters_.datagrams;
  const hw::mocap::NatNetParse parsed =
      hw::mocap::parse_natnet_packet(data, size, options_.natnet_major);
  if (parsed.other_message) {
    ++counters_.other_messages;
    return std::nullopt;
  }
  if (!parsed.frame) {
    ++counters_.bad_packets;
    ++counters_.bad_by_kind[static_cast<size_t>(classify_natnet_error(parsed.error))];
    counters_.last_error = parsed.error;
    return std::nullopt;
  }
  ++counters_.frames_in;
  hw::mocap::MocapSample s;
  s.frame = parsed.frame->frame_number;
  s.sample_time_ns = arrival_wall_ns;  // Motive's clock is not ours: time of arrival
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const hw::mocap::NatNetRigidBody* pen = parsed.frame->find(options_.pen_rigid_body_id);
  s.pen_valid = pen != nullptr && pen->tracked && pen->position.allFinite() &&
                pen->orientation.coeffs().allFinite() && pen->orientation.norm() > 0.5f;
  if (s.pen_valid) {
    const Eigen::Quaterniond q = pen->orientation.cast<double>().normalized();
    const Eigen::Vector3d tip = pen->position.cast<double>() + q * options_.pen_tip_offset_m;
    s.pen_m = options_.mocap_to_task * tip;
  } else {
    // Never a stale or zero position that a consumer could mistake for a real one.
    s.pen_m = {nan, nan, nan};
    ++counters_.pen_missing;
    if (pen != nullptr) ++counters_.pen_untracked;
  }
  return s;
}

hw::mocap::MocapSample Bridge::ingest_sample(hw::mocap::MocapSample s) {
  ++counters_.frames_in;
  if (s.pen_valid && s.pen_m.allFinite()) {
    s.pen_m = options_.mocap_to_task * s.pen_m;
  } else {
    s.pen_valid = false;
    s.pen_m.setConstant(std::numeric_limits<double>::quiet_NaN());
    ++counters_.pen_missing;
  }
  return s;
}

int64_t ReplayPacer::schedule(hw::mocap::MocapSample& sample, int64_t now_mono_ns,
                              int64_t now_wall_ns) {
  if (!started_) {
    started_ = true;
    first_sample_ns_ = sample.sample_time_ns;
    start_mono_ns_ = now_mono_ns;
    start_wall_ns_ = now_wall_ns;
  }
  if (speed_ <= 0.0) {
    sample.sample_time_ns = now_wall_ns;
    return now_mono_ns;
  }
  const auto offset_ns =
      static_cast<int64_t>(static_cast<double>(sample.sample_time_ns - first_sample_ns_) / speed_);
  sample.sample_time_ns = start_wall_ns_ + offset_ns;
  return start_mono_ns_ + offset_ns;
}

namespace {
in_addr parse_address(const std::string& text, const char* what) {
  in_addr addr{};
  if (inet_pton(AF_INET, text.c_str(), &addr) != 1)
    throw std::runtime_error(std::string("NatNet ") + what + " '" + text +
                             "' is not an IPv4 address");
  return addr;
}
}  // namespace

UdpReceiver::UdpReceiver(const std::string& bind_address, int port,
                         const std::string& multicast_group,
                         const std::string& multicast_interface) {
  if (port < 0 || port > 65535)
    throw std::runtime_error("NatNet port " + std::to_string(port) + " is not in 0..65535");
  const in_addr bind_addr = parse_address(bind_address, "bind address");
  socket_ = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (socket_ < 0) throw std::runtime_error(std::string("NatNet socket: ") + std::strerror(errno));
  const int on = 1;
  // Motive's data port is shared with other listeners (a recorder, Motive's own tools).
  setsockopt(socket_, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  const int buffer = 4 << 20;  // bursts of 60 Hz frames while the service is descheduled
  setsockopt(socket_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr = bind_addr;
  if (::bind(socket_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string why = std::strerror(errno);
    ::close(socket_);
    throw std::runtime_error("NatNet: cannot bind " + bind_address + ":" + std::to_string(port) +
                             ": " + why);
  }
  socklen_t len = sizeof addr;
  getsockname(socket_, reinterpret_cast<sockaddr*>(&addr), &len);
  bound_port_ = ntohs(addr.sin_port);
  if (!multicast_group.empty()) {
    ip_mreq mreq{};
    mreq.imr_multiaddr = parse_address(multicast_group, "multicast group");
    mreq.imr_interface = parse_address(multicast_interface, "multicast interface");
    if (setsockopt(socket_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
      const std::string why = std::strerror(errno);
      ::close(socket_);
      throw std::runtime_error("NatNet: cannot join " + multicast_group + " on " +
                               multicast_interface + ": " + why);
    }
  }
}

UdpReceiver::~UdpReceiver() {
  if (socket_ >= 0) ::close(socket_);
}

long UdpReceiver::receive(uint8_t* buffer, size_t capacity, double timeout_s) {
  pollfd pfd{socket_, POLLIN, 0};
  const int ready = ::poll(&pfd, 1, static_cast<int>(std::ceil(timeout_s * 1000.0)));
  if (ready <= 0) return -1;
  const ssize_t n = ::recv(socket_, buffer, capacity, 0);
  return n < 0 ? -1 : static_cast<long>(n);
}

}  // namespace ceac::mocap
