#pragma once
// A NatNet client as OptiTrack's own (NatNet SDK PacketClient.cpp / NatNetClient.py): a command
// socket that sends NAT_CONNECT to Motive's command port (1510) and reads its replies, and a data
// socket (Motive's data port 1511, joined to the multicast group in multicast mode).
//
//   - NAT_CONNECT is repeated every retry_period_s until NAT_SERVERINFO answers; the reply
//     names the NatNet version (with `version: auto` a "Bitstream" request then asks for the
//     version actually streamed). A configured version is requested in NAT_CONNECT, which Motive
//     honours for unicast clients.
//   - Unicast: Motive streams frames to the address NAT_CONNECT came from (the command socket)
//     and only while the client sends NAT_KEEPALIVE; one goes out every keepalive_period_s.
//   - Model definitions (NAT_REQUEST_MODELDEF -> NAT_MODELDEF) are requested when wanted, again
//     whenever refresh_model_defs() is called (a frame says the tracked models changed).
//   - Unicast: when nothing has come from Motive for reconnect_after_s (Motive restarted and
//     forgot the client), NAT_CONNECT goes out again every retry_period_s until it answers.
//   - Without a server address nothing is sent: the client only listens on the data port.
// Replies are consumed here; every other datagram (frames, garbage) goes to the caller.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "mocap/natnet.hpp"
#include "mocap/udp_receiver.hpp"
#include "util/status.hpp"

namespace ceac::hw::mocap {

struct NatNetClientOptions {
  std::string server_address;             ///< Motive PC; empty = listen only (no handshake)
  int command_port = kNatNetCommandPort;  ///< Motive's command port
  std::string bind_address = "0.0.0.0";   ///< local address of the data socket
  int data_port = kNatNetDataPort;        ///< local data port; 0 = any free port (tests)
  std::string multicast_group;            ///< empty = unicast
  std::string multicast_interface = "0.0.0.0";
  std::optional<NatNetVersion> version;  ///< nullopt = auto (from the server)
  double keepalive_period_s = 1.0;       ///< unicast keep-alive period
  double retry_period_s = 1.0;           ///< NAT_CONNECT / request retry period
  double reconnect_after_s = 3.0;        ///< unicast: silence after which to connect again
  bool want_model_defs = false;          ///< request NAT_MODELDEF (rigid bodies by name)
};

class NatNetClient {
 public:
  /// Opens the sockets; throws std::runtime_error naming the address on failure.
  explicit NatNetClient(NatNetClientOptions options);
  ~NatNetClient();
  NatNetClient(const NatNetClient&) = delete;
  NatNetClient& operator=(const NatNetClient&) = delete;

  /// Sends what is due (connect, keep-alive, requests) and waits up to timeout_s for a datagram
  /// that is not a reply to the client: its size in buffer, or -1 on timeout.
  long receive(uint8_t* buffer, size_t capacity, double timeout_s);

  /// The version to read frames with: configured, else the server's; nullopt while unknown.
  std::optional<NatNetVersion> version() const;
  const std::optional<NatNetServerInfo>& server_info() const { return server_info_; }
  const std::optional<NatNetModelDefs>& model_defs() const { return model_defs_; }
  /// Incremented with every model definition received (to re-resolve names).
  uint64_t model_defs_generation() const { return model_defs_generation_; }
  /// Asks for the model definitions again (after a frame with "tracked models changed").
  void refresh_model_defs();
  bool handshake() const { return command_ != nullptr; }
  bool unicast() const { return options_.multicast_group.empty(); }
  int data_port() const;
  int command_local_port() const;
  /// Monotonic counters (connects_sent, keepalives_sent, server_infos, model_defs, ...).
  std::map<std::string, uint64_t> counters() const;
  /// The last failure the client got over by itself (a send to Motive, a model definition it
  /// could not read: both retried every retry_period_s and counted in counters()); ok while
  /// there was none. For the log: nothing to handle.
  const util::Status& last_problem() const { return last_problem_; }

 private:
  void send(const std::vector<uint8_t>& packet, uint64_t& counter);
  void service(int64_t now_ns);
  bool consume(const uint8_t* data, size_t size);  // true if it was a reply to the client

  NatNetClientOptions options_;
  std::unique_ptr<UdpReceiver> data_, command_;
  std::optional<NatNetServerInfo> server_info_;
  std::optional<NatNetVersion> streamed_;  // from the "Bitstream" reply
  std::optional<NatNetModelDefs> model_defs_;
  uint64_t model_defs_generation_ = 0;
  bool model_defs_wanted_ = false;
  int64_t next_connect_ns_ = 0, next_keepalive_ns_ = 0, next_modeldef_ns_ = 0,
          next_bitstream_ns_ = 0;
  int bitstream_requests_ = 0;
  int64_t last_heard_ns_ = 0;  // anything from the command socket (unicast frames included)
  uint64_t connects_sent_ = 0, keepalives_sent_ = 0, modeldef_requests_ = 0,
           bitstream_requests_sent_ = 0, server_infos_ = 0, model_defs_in_ = 0, bad_model_defs_ = 0,
           replies_ = 0, send_failures_ = 0, reconnects_ = 0;
  util::Status last_problem_;
};

}  // namespace ceac::hw::mocap
