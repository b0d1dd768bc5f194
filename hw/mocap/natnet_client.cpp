#include "mocap/natnet_client.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "util/clock.hpp"
#include "util/errno_text.hpp"

namespace ceac::hw::mocap {

NatNetClient::NatNetClient(NatNetClientOptions options) : options_(std::move(options)) {
  if (options_.version)
    if (auto s = check_natnet_version(*options_.version); !s.ok())
      throw std::runtime_error("NatNet: " + s.message());
  data_ = std::make_unique<UdpReceiver>(options_.bind_address, options_.data_port,
                                        options_.multicast_group, options_.multicast_interface);
  if (!options_.server_address.empty()) {
    // The official clients bind the command socket to the local address, any port; in
    // multicast the data address may be the group itself, so use the interface then.
    const std::string local = unicast() ? options_.bind_address : options_.multicast_interface;
    command_ = std::make_unique<UdpReceiver>(local, 0);
  }
  model_defs_wanted_ = options_.want_model_defs;
}

NatNetClient::~NatNetClient() = default;

int NatNetClient::data_port() const { return data_->bound_port(); }
int NatNetClient::command_local_port() const { return command_ ? command_->bound_port() : 0; }

std::optional<NatNetVersion> NatNetClient::version() const {
  if (options_.version) return options_.version;
  if (streamed_) return streamed_;
  if (server_info_) return server_info_->version();
  return std::nullopt;
}

void NatNetClient::refresh_model_defs() {
  if (!options_.want_model_defs) return;
  model_defs_wanted_ = true;
  next_modeldef_ns_ = 0;
}

std::map<std::string, uint64_t> NatNetClient::counters() const {
  return {{"natnet_connects_sent", connects_sent_},
          {"natnet_keepalives_sent", keepalives_sent_},
          {"natnet_modeldef_requests", modeldef_requests_},
          {"natnet_bitstream_requests", bitstream_requests_sent_},
          {"natnet_server_infos", server_infos_},
          {"natnet_model_defs", model_defs_in_},
          {"natnet_bad_model_defs", bad_model_defs_},
          {"natnet_replies", replies_},
          {"natnet_send_failures", send_failures_},
          {"natnet_reconnects", reconnects_}};
}

void NatNetClient::send(const std::vector<uint8_t>& packet, uint64_t& counter) {
  if (command_->send_to(options_.server_address, options_.command_port, packet.data(),
                        packet.size())) {
    ++counter;
  } else {
    ++send_failures_;
    last_problem_ = util::error_status(std::string("send to ") + options_.server_address + ": " +
                                       util::errno_text(errno));
  }
}

void NatNetClient::service(int64_t now) {
  if (!command_) return;
  const int64_t retry = util::s_to_ns(options_.retry_period_s);
  if (unicast() && server_info_ &&
      now - last_heard_ns_ > util::s_to_ns(options_.reconnect_after_s)) {
    // A restarted Motive streams to nobody until a client connects again.
    server_info_.reset();
    ++reconnects_;
    next_connect_ns_ = 0;
  }
  if (!server_info_ && now >= next_connect_ns_) {
    send(natnet_connect_request(options_.version), connects_sent_);
    next_connect_ns_ = now + retry;
  }
  // Unicast: Motive keeps streaming to a client only while it hears from it.
  if (unicast() && connects_sent_ > 0 && now >= next_keepalive_ns_) {
    send(natnet_keepalive_request(), keepalives_sent_);
    next_keepalive_ns_ = now + util::s_to_ns(options_.keepalive_period_s);
  }
  if (!server_info_) return;
  // Server info gives the server's NatNet version; "Bitstream" the one it streams now (Motive
  // can be set to stream an older one). A few tries: old servers do not answer it.
  if (!options_.version && !streamed_ && bitstream_requests_ < 3 && now >= next_bitstream_ns_) {
    send(natnet_command_request("Bitstream"), bitstream_requests_sent_);
    ++bitstream_requests_;
    next_bitstream_ns_ = now + retry;
  }
  if (model_defs_wanted_ && now >= next_modeldef_ns_) {
    // Alternate the sample's empty request with the type-mask form some Motive builds want.
    send(natnet_modeldef_request(modeldef_requests_ % 2 == 1), modeldef_requests_);
    next_modeldef_ns_ = now + retry;
  }
}

bool NatNetClient::consume(const uint8_t* data, size_t size) {
  if (size < 4) return false;
  uint16_t id = 0;
  std::memcpy(&id, data, 2);
  switch (id) {
    case kNatNetServerInfo:
      if (auto info = parse_natnet_server_info(data, size)) {
        server_info_ = info;
        last_heard_ns_ = util::monotonic_ns();
        ++server_infos_;
        ++replies_;
        return true;
      }
      return false;
    case kNatNetResponse:
      if (auto v = parse_natnet_bitstream_response(data, size)) streamed_ = v;
      ++replies_;
      return true;
    case kNatNetModelDef: {
      ++replies_;
      const auto v = version();
      if (!v) return true;  // not readable before the version is known; asked again later
      auto parsed = parse_natnet_modeldef(data, size, *v);
      if (parsed) {
        model_defs_ = std::move(parsed).value();
        ++model_defs_generation_;
        ++model_defs_in_;
        model_defs_wanted_ = false;
      } else {
        ++bad_model_defs_;
        last_problem_ = parsed.status();
      }
      return true;
    }
    case 8:    // NAT_MESSAGESTRING
    case 100:  // NAT_UNRECOGNIZED_REQUEST
      ++replies_;
      return true;
    default:
      return false;
  }
}

long NatNetClient::receive(uint8_t* buffer, size_t capacity, double timeout_s) {
  const int64_t deadline = util::monotonic_ns() + util::s_to_ns(timeout_s);
  while (true) {
    const int64_t now = util::monotonic_ns();
    service(now);
    int64_t wait = deadline - now;
    if (command_) {
      // Wake for the next thing due, so keep-alives go out while no frame arrives.
      for (int64_t due : {next_connect_ns_, next_keepalive_ns_, next_modeldef_ns_})
        if (due > now) wait = std::min(wait, due - now);
    }
    pollfd fds[2] = {{data_->fd(), POLLIN, 0}, {command_ ? command_->fd() : -1, POLLIN, 0}};
    const int ready = ::poll(fds, command_ ? 2 : 1,
                             static_cast<int>(std::ceil(std::max<int64_t>(wait, 0) * 1e-6)));
    if (ready > 0) {
      for (int i = 0; i < 2; ++i) {
        if ((fds[i].revents & POLLIN) == 0) continue;
        const ssize_t n = ::recv(fds[i].fd, buffer, capacity, 0);
        if (n < 0) continue;
        if (i == 1) last_heard_ns_ = util::monotonic_ns();
        // Unicast frames arrive on the command socket too; replies only matter from there but
        // are recognised wherever they arrive.
        if (consume(buffer, static_cast<size_t>(n))) continue;
        return static_cast<long>(n);
      }
    }
    if (util::monotonic_ns() >= deadline) return -1;
  }
}

}  // namespace ceac::hw::mocap
