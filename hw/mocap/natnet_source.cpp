#include "mocap/natnet_source.hpp"

#include <cstring>
#include <stdexcept>
#include <vector>

#include "util/clock.hpp"

namespace ceac::hw::mocap {

NatNetSource::NatNetSource(NatNetOptions options) : options_(std::move(options)) {
  if (auto s = check_natnet_version({options_.natnet_major, options_.natnet_minor}); !s.ok())
    throw std::runtime_error("NatNet: " + s.message());
  udp_ = std::make_unique<UdpReceiver>(options_.bind_address, options_.port,
                                       options_.multicast_group, options_.multicast_interface);
}

NatNetSource::~NatNetSource() = default;

int NatNetSource::bound_port() const { return udp_->bound_port(); }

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
    const long n = udp_->receive(buffer.data(), buffer.size(), static_cast<double>(left_ns) * 1e-9);
    if (n < 0) continue;  // timeout (the loop checks the deadline) or interrupted
    ++packets_;
    const NatNetParse parsed =
        parse_natnet_packet(buffer.data(), static_cast<size_t>(n),
                            NatNetVersion{options_.natnet_major, options_.natnet_minor});
    if (parsed.other_message) {
      ++other_messages_;
      continue;
    }
    if (!parsed.frame) {
      ++bad_packets_;
      last_bad_packet_ = util::error_status(parsed.error);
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
