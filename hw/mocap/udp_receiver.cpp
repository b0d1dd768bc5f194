#include "mocap/udp_receiver.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "util/errno_text.hpp"

namespace ceac::hw::mocap {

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
  if (socket_ < 0)
    throw std::runtime_error(std::string("NatNet socket: ") + util::errno_text(errno));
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
    const std::string why = util::errno_text(errno);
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
      const std::string why = util::errno_text(errno);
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

bool UdpReceiver::send_to(const std::string& address, int port, const uint8_t* data, size_t size) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(port));
  to.sin_addr = parse_address(address, "server address");
  return ::sendto(socket_, data, size, 0, reinterpret_cast<sockaddr*>(&to), sizeof to) ==
         static_cast<ssize_t>(size);
}

}  // namespace ceac::hw::mocap
