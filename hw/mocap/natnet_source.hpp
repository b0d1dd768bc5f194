#pragma once
// NatNet frames over UDP (unicast or multicast) as a MocapSource: the pen is one rigid body; its
// tip is the body position plus a fixed offset in the body frame. Bad packets are counted and
// dropped.
#include <Eigen/Core>
#include <memory>
#include <string>

#include "mocap/mocap_source.hpp"
#include "mocap/natnet.hpp"
#include "mocap/udp_receiver.hpp"
#include "util/status.hpp"

namespace ceac::hw::mocap {

struct NatNetOptions {
  std::string bind_address = "0.0.0.0";  ///< local address to bind (127.0.0.1 in tests)
  int port = kNatNetDataPort;            ///< data port (1511); 0 = any free port (tests)
  /// Multicast group to join (Motive default 239.255.42.99); empty = unicast.
  std::string multicast_group;
  std::string multicast_interface = "0.0.0.0";  ///< local interface for the group
  int natnet_major = 3;                         ///< bitstream version Motive streams
  int natnet_minor = 0;                         ///< (3.0 .. 4.3; 4.1+ changed the layout)
  int pen_rigid_body_id = 1;                    ///< Motive's streaming id of the pen body
  Eigen::Vector3d pen_tip_offset_m{0, 0, 0};    ///< tip in the pen body frame (m)
};

class NatNetSource : public MocapSource {
 public:
  /// Opens and binds the socket; throws std::runtime_error naming the address on failure.
  explicit NatNetSource(NatNetOptions options);
  ~NatNetSource() override;
  NatNetSource(const NatNetSource&) = delete;
  NatNetSource& operator=(const NatNetSource&) = delete;

  std::optional<MocapSample> next(double timeout_s) override;
  std::string id() const override { return "optitrack"; }
  std::map<std::string, uint64_t> counters() const override;
  int bound_port() const;
  /// Why the last bad packet was dropped (ok while none was).
  const util::Status& last_bad_packet() const { return last_bad_packet_; }

 private:
  NatNetOptions options_;
  std::unique_ptr<UdpReceiver> udp_;
  uint64_t packets_ = 0, frames_ = 0, bad_packets_ = 0, other_messages_ = 0, pen_missing_ = 0;
  util::Status last_bad_packet_;
};

}  // namespace ceac::hw::mocap
