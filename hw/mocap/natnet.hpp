#pragma once
// OptiTrack NatNet: Motive's frame-of-data packets (message id 7, NAT_FRAMEOFDATA) over UDP, as
// Motive 2.x / 3.x stream them in the NatNet 3.x bitstream (little-endian):
//
//   u16 message id, u16 payload bytes, then the payload:
//   i32 frame number
//   i32 marker-set count; per set: name (NUL-terminated), i32 marker count, count x 3 f32
//   i32 unlabeled ("other") marker count, count x 3 f32
//   i32 rigid-body count; per body: i32 id, 3 f32 position, 4 f32 quaternion (qx qy qz qw),
//       f32 mean marker error, i16 params (bit 0: tracked in this frame)
//   i32 skeleton count; per skeleton: i32 id, i32 body count, bodies as above
//   i32 labeled-marker count; per marker: i32 id, 3 f32, f32 size, i16 params, f32 residual
//   i32 force-plate count; per plate: i32 id, i32 channels; per channel: i32 n, n x f32
//   i32 device count; same layout as force plates
//   u32 timecode, u32 timecode sub-frame, f64 timestamp (s),
//   u64 camera mid-exposure, u64 camera data received, u64 transmit timestamps (ticks)
//   i16 frame params (bit 0 recording, bit 1 tracked models changed), i32 end-of-data tag
//
// The parser never reads outside the datagram: a truncated or inconsistent packet is an error.
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ceac::hw::mocap {

constexpr uint16_t kNatNetFrameOfData = 7;                      ///< NAT_FRAMEOFDATA
constexpr uint16_t kNatNetDataPort = 1511;                      ///< Motive's default data port
constexpr const char* kNatNetMulticastGroup = "239.255.42.99";  ///< Motive's default group

struct NatNetRigidBody {
  int32_t id = 0;
  Eigen::Vector3f position{0, 0, 0};  ///< m, Motive's frame
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  float mean_error_m = 0.0f;
  bool tracked = false;  ///< params bit 0
};

struct NatNetFrame {
  uint32_t frame_number = 0;
  std::vector<NatNetRigidBody> rigid_bodies;  ///< top-level rigid bodies (skeleton bones skipped)
  uint32_t timecode = 0, timecode_subframe = 0;
  double timestamp_s = 0.0;  ///< Motive's frame timestamp (s since its start)
  uint64_t mid_exposure_ticks = 0, data_received_ticks = 0, transmit_ticks = 0;
  bool recording = false;

  const NatNetRigidBody* find(int32_t id) const;
};

struct NatNetParse {
  std::optional<NatNetFrame> frame;  ///< set when the packet is a valid frame of data
  bool other_message = false;        ///< well-formed header of another message id (ignored)
  std::string error;                 ///< why the packet was refused
};

/// Parses one datagram, NatNet bitstream major version 3 (Motive 2.x / 3.x default).
NatNetParse parse_natnet_packet(const uint8_t* data, size_t size, int natnet_major = 3);

}  // namespace ceac::hw::mocap
