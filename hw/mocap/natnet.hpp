#pragma once
// OptiTrack NatNet as Motive streams it, decoded from the datagram bytes (little-endian). Layouts
// after OptiTrack's own depacketisers (NatNet SDK 4.x PacketClient.cpp and NatNetClient.py):
//
//   u16 message id, u16 payload bytes, then the payload. NAT_FRAMEOFDATA (7):
//   i32 frame number
//   sections, each "i32 count[, i32 section bytes (4.1+)], entries":
//     marker sets: name (NUL-terminated), i32 marker count, count x 3 f32
//     unlabeled ("other") markers: 3 f32
//     rigid bodies: i32 id, 3 f32 position, 4 f32 quaternion (qx qy qz qw), f32 mean marker
//         error, i16 params (bit 0: tracked in this frame)
//     skeletons: i32 id, i32 body count, bodies as above
//     assets (4.1+ only): i32 id, i32 body count, bodies, i32 marker count,
//         markers (i32 id, 3 f32, f32 size, i16 params, f32 residual)
//     labeled markers: i32 id, 3 f32, f32 size, i16 params, f32 residual
//     force plates, devices: i32 id, i32 channels; per channel: i32 n, n x f32
//   u32 timecode, u32 timecode sub-frame, f64 timestamp (s),
//   u64 camera mid-exposure, u64 camera data received, u64 transmit timestamps (ticks)
//   u32 precision timestamp s, u32 its fraction (4.1+ only)
//   i16 frame params (bit 0 recording, bit 1 tracked models changed, bit 2 bitstream changed),
//   i32 end-of-data tag
//
// 3.0, 3.1 and 4.0 frames share one layout; 4.1, 4.2 and 4.3 another (section byte counts,
// assets, precision timestamp). 4.2 changed the model definitions (rigid-body rotation offsets).
// The parser never reads outside the datagram: a truncated or inconsistent packet is an error
// that names the version it was read as.
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "util/status.hpp"

namespace ceac::hw::mocap {

// Message ids (NatNet SDK).
constexpr uint16_t kNatNetConnect = 0;          ///< NAT_CONNECT (client -> server)
constexpr uint16_t kNatNetServerInfo = 1;       ///< NAT_SERVERINFO (reply to NAT_CONNECT)
constexpr uint16_t kNatNetRequest = 2;          ///< NAT_REQUEST (a command string)
constexpr uint16_t kNatNetResponse = 3;         ///< NAT_RESPONSE
constexpr uint16_t kNatNetRequestModelDef = 4;  ///< NAT_REQUEST_MODELDEF
constexpr uint16_t kNatNetModelDef = 5;         ///< NAT_MODELDEF
constexpr uint16_t kNatNetFrameOfData = 7;      ///< NAT_FRAMEOFDATA
constexpr uint16_t kNatNetKeepAlive = 10;       ///< NAT_KEEPALIVE (unicast clients)
constexpr uint16_t kNatNetCommandPort = 1510;   ///< Motive's default command port
constexpr uint16_t kNatNetDataPort = 1511;      ///< Motive's default data port
constexpr const char* kNatNetMulticastGroup = "239.255.42.99";  ///< Motive's default group

/// A NatNet bitstream version (major.minor; build and revision do not change the layout).
struct NatNetVersion {
  int major = 3;
  int minor = 0;
  /// 4.1+: every data section carries its byte count, assets and precision timestamps exist.
  bool has_section_sizes() const { return major > 4 || (major == 4 && minor >= 1); }
  /// 4.2+: rigid-body descriptions carry a rotation offset.
  bool has_rotation_offsets() const { return major > 4 || (major == 4 && minor >= 2); }
  std::string str() const { return std::to_string(major) + "." + std::to_string(minor); }
  bool operator==(const NatNetVersion& o) const { return major == o.major && minor == o.minor; }
  bool operator!=(const NatNetVersion& o) const { return !(*this == o); }
};

/// Ok if this parser decodes the version (3.0, 3.1, 4.0 .. 4.3), else why not.
util::Status check_natnet_version(const NatNetVersion& v);
/// "3", "3.1", "4.2.0.0" -> version; nullopt if malformed (support is checked separately).
std::optional<NatNetVersion> parse_natnet_version(const std::string& text);

struct NatNetRigidBody {
  int32_t id = 0;
  Eigen::Vector3f position{0, 0, 0};  ///< m, Motive's frame
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  float mean_error_m = 0.0f;
  bool tracked = false;  ///< params bit 0
};

struct NatNetFrame {
  NatNetVersion version;  ///< layout the frame was read with
  uint32_t frame_number = 0;
  std::vector<NatNetRigidBody> rigid_bodies;  ///< top-level rigid bodies (skeleton bones skipped)
  uint32_t asset_count = 0;                   ///< 4.1+ (assets are skipped)
  uint32_t timecode = 0, timecode_subframe = 0;
  double timestamp_s = 0.0;  ///< Motive's frame timestamp (s since its start)
  uint64_t mid_exposure_ticks = 0, data_received_ticks = 0, transmit_ticks = 0;
  uint32_t precision_timestamp_s = 0, precision_timestamp_fraction = 0;  ///< 4.1+, 0 if absent
  int16_t params = 0;
  bool recording = false;          ///< params bit 0
  bool models_changed = false;     ///< params bit 1: re-read the model definitions
  bool bitstream_changed = false;  ///< params bit 2

  const NatNetRigidBody* find(int32_t id) const;
};

struct NatNetParse {
  std::optional<NatNetFrame> frame;  ///< set when the packet is a valid frame of data
  bool other_message = false;        ///< well-formed header of another message id (ignored)
  uint16_t message_id = 0;           ///< the header's id when the header was readable
  std::string error;                 ///< why the packet was refused (names the version)
};

/// Parses one datagram as the given bitstream version.
NatNetParse parse_natnet_packet(const uint8_t* data, size_t size, NatNetVersion version);
/// Same, as major.0 (3 -> 3.0, the 3.x layout; 4 -> 4.0). Kept for callers of the 3.x parser.
NatNetParse parse_natnet_packet(const uint8_t* data, size_t size, int natnet_major = 3);

/// NAT_SERVERINFO: the sender block (name[256], app version[4], NatNet version[4]).
struct NatNetServerInfo {
  std::string application;                  ///< e.g. "Motive"
  std::array<uint8_t, 4> app_version{};     ///< Motive's version
  std::array<uint8_t, 4> natnet_version{};  ///< the NatNet version it streams
  NatNetVersion version() const { return {natnet_version[0], natnet_version[1]}; }
};
/// nullopt unless the datagram is a well-formed NAT_SERVERINFO.
std::optional<NatNetServerInfo> parse_natnet_server_info(const uint8_t* data, size_t size);
/// A NAT_RESPONSE "Bitstream,4.1.0" (the reply to the "Bitstream" request): the streamed version.
std::optional<NatNetVersion> parse_natnet_bitstream_response(const uint8_t* data, size_t size);

/// One rigid body of the model definitions (NAT_MODELDEF), top level or an asset's.
struct NatNetRigidBodyDef {
  std::string name;
  int32_t id = 0;
  int32_t parent_id = -1;
};
struct NatNetModelDefs {
  int32_t datasets = 0;
  std::vector<NatNetRigidBodyDef> rigid_bodies;  ///< top-level rigid bodies only
  /// The streaming id of the rigid body with this exact name.
  std::optional<int32_t> find_id(const std::string& name) const;
};
/// Parses a NAT_MODELDEF datagram as the given version (bounds-checked like the frames); the
/// error names the version and what was wrong.
util::Expected<NatNetModelDefs> parse_natnet_modeldef(const uint8_t* data, size_t size,
                                                      NatNetVersion version);

// Requests, as the official clients send them (PacketClient.cpp).
/// NAT_CONNECT: a 264-byte sender block, connection options (subscribed-data-only flag, the
/// requested bitstream version; 0.0 = Motive's current one) and 4 spare bytes.
std::vector<uint8_t> natnet_connect_request(const std::optional<NatNetVersion>& requested);
std::vector<uint8_t> natnet_keepalive_request();  ///< NAT_KEEPALIVE, no payload
/// NAT_REQUEST_MODELDEF. with_type_mask appends a u32 mask (marker sets | rigid bodies), which
/// some Motive 3.1 builds are reported to require; the official sample sends no payload.
std::vector<uint8_t> natnet_modeldef_request(bool with_type_mask = false);
/// NAT_REQUEST with a NUL-terminated command string (e.g. "Bitstream").
std::vector<uint8_t> natnet_command_request(const std::string& command);

}  // namespace ceac::hw::mocap
