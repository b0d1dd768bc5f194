#pragma once
// A fake Motive on 127.0.0.1 that behaves as the NatNet SDK samples expect a server to: it
// answers NAT_CONNECT on its command port with NAT_SERVERINFO, "Bitstream" with the streamed
// version and NAT_REQUEST_MODELDEF with the model definitions, and streams frames of data (100 Hz)
// in unicast: to the address a NAT_CONNECT came from, and only while that client keeps talking
// (a NAT_KEEPALIVE or any request within drop_after). Nothing is sent to a client that never
// connected. Packets come from natnet_packets.hpp (the official layout).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "natnet_packets.hpp"
#include "util/errno_text.hpp"

namespace ceac::test {

class FakeMotive {
 public:
  struct Options {
    Bitstream version{4, 1};  ///< the server's NatNet version (streamed unless one is requested)
    std::vector<NatNetBodyDef> bodies = {{"Board", 4}, {"Pen", 2}};
    std::vector<NatNetBody> frame_bodies = {{4, 1.f, 1.f, 1.f}, {2, 0.1f, 0.2f, 0.3f}};
    std::chrono::milliseconds drop_after{300};  ///< silence after which streaming stops
    /// Answer NAT_REQUEST_MODELDEF in this layout instead of the streamed one (a broken server).
    std::optional<Bitstream> modeldef_layout;
  };
  explicit FakeMotive(Options o) : o_(std::move(o)) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
      throw std::runtime_error("fake Motive: cannot bind 127.0.0.1: " + util::errno_text(errno));
    socklen_t len = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~FakeMotive() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  int command_port() const { return port_; }
  /// As a restarted Motive: the client is forgotten until it connects again.
  void forget_client() { forget_ = true; }
  std::atomic<int> connects{0}, keepalives{0}, modeldef_requests{0}, bitstream_requests{0},
      frames_sent{0};
  std::atomic<int> requested_major{-1}, requested_minor{-1};

 private:
  using Clock = std::chrono::steady_clock;
  void reply(const std::vector<uint8_t>& p, const sockaddr_in& to) {
    ::sendto(fd_, p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }
  void run() {
    std::vector<uint8_t> buf(65536);
    auto next_frame = Clock::now();
    int32_t frame = 0;
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 2) > 0) {
        sockaddr_in from{};
        socklen_t len = sizeof from;
        const ssize_t n =
            ::recvfrom(fd_, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
        if (n >= 4) handle(buf.data(), static_cast<size_t>(n), from);
      }
      if (forget_.exchange(false)) has_client_ = false;
      const auto now = Clock::now();
      if (now < next_frame) continue;
      next_frame = now + std::chrono::milliseconds(10);
      if (!has_client_ || now - last_heard_ > o_.drop_after) continue;
      reply(natnet_frame(++frame, o_.frame_bodies, streamed_), client_);
      ++frames_sent;
    }
  }
  void handle(const uint8_t* d, size_t n, const sockaddr_in& from) {
    uint16_t id = 0;
    std::memcpy(&id, d, 2);
    const bool from_client = has_client_ && from.sin_port == client_.sin_port &&
                             from.sin_addr.s_addr == client_.sin_addr.s_addr;
    if (id == kNatConnect && n >= 4 + 269) {
      client_ = from;
      has_client_ = true;
      last_heard_ = Clock::now();
      ++connects;
      requested_major = d[4 + 265];
      requested_minor = d[4 + 266];
      // A unicast client may ask for a bitstream (SDK sConnectionOptions); 0.0 = current.
      streamed_ = d[4 + 265] == 0 ? o_.version : Bitstream{d[4 + 265], d[4 + 266]};
      reply(natnet_server_info(o_.version), from);
      return;
    }
    if (!from_client) return;
    last_heard_ = Clock::now();
    if (id == kNatKeepAlive) {
      ++keepalives;
    } else if (id == kNatRequestModelDef) {
      ++modeldef_requests;
      reply(natnet_modeldef(o_.modeldef_layout.value_or(streamed_), o_.bodies), from);
    } else if (id == 2 &&
               std::string(reinterpret_cast<const char*>(d + 4),
                           strnlen(reinterpret_cast<const char*>(d + 4), n - 4)) == "Bitstream") {
      ++bitstream_requests;
      reply(natnet_bitstream_response(streamed_), from);
    }
  }

  Options o_;
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false}, forget_{false};
  std::thread thread_;
  // Touched by the server thread only.
  sockaddr_in client_{};
  bool has_client_ = false;
  Clock::time_point last_heard_{};
  Bitstream streamed_{4, 1};
};

}  // namespace ceac::test
