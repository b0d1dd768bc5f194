#pragma once
// The UDP socket NatNet data arrives on (unicast, or joined to Motive's multicast group), shared by
// NatNetSource and the ceac-mocap bridge (which parses and counts bad packets by kind itself).
#include <cstddef>
#include <cstdint>
#include <string>

namespace ceac::hw::mocap {

/// A UDP socket for NatNet data (unicast, or joined to a multicast group). Start-up errors throw
/// std::runtime_error naming the address.
class UdpReceiver {
 public:
  UdpReceiver(const std::string& bind_address, int port, const std::string& multicast_group = {},
              const std::string& multicast_interface = "0.0.0.0");
  ~UdpReceiver();
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  /// Waits up to timeout_s for one datagram; its size, or -1 on timeout / interruption.
  long receive(uint8_t* buffer, size_t capacity, double timeout_s);
  int bound_port() const { return bound_port_; }
  /// Sends one datagram to address:port from this socket; false (errno set) on failure.
  bool send_to(const std::string& address, int port, const uint8_t* data, size_t size);
  int fd() const { return socket_; }  ///< for poll() over several sockets

 private:
  int socket_ = -1;
  int bound_port_ = 0;
};

}  // namespace ceac::hw::mocap
