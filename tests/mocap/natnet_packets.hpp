#pragma once
// NatNet datagrams built byte by byte from OptiTrack's published depacketisers, NOT from
// hw/mocap/natnet.hpp (nothing of it is used here, so a mistake shared with the parser cannot
// pass): the NatNet SDK 4.x samples PacketClient.cpp (UnpackFrameData, UnpackDataSize,
// UnpackFrameSuffixData, UnpackDescription, the NAT_SERVERINFO sSender) and NatNetClient.py
// (__unpack_mocap_data, __unpack_data_descriptions). Frame layout per version:
//   3.0 / 3.1 / 4.0: each section "i32 count, entries"
//   4.1+           : each section "i32 count, i32 byte count of the entries, entries", an asset
//                    section after the skeletons, a precision timestamp (2 x u32) after the
//                    transmit timestamp
//   suffix         : u32 timecode, u32 sub-frame, f64 timestamp, 3 x u64, [precision], i16
//                    params, i32 end-of-data tag
// 4.2+ model definitions add a rotation offset (4 f32) to every rigid-body description.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace ceac::test {

// Message ids of the SDK's PacketClient.cpp.
constexpr uint16_t kNatConnect = 0, kNatServerInfo = 1, kNatResponse = 3, kNatModelDef = 5,
                   kNatFrameOfData = 7, kNatKeepAlive = 10, kNatRequestModelDef = 4;

struct NatNetBody {
  int32_t id;
  float x, y, z;
  float qx = 0, qy = 0, qz = 0, qw = 1;
  bool tracked = true;
};

class NatNetBytes {
 public:
  template <typename T>
  NatNetBytes& put(T v) {
    uint8_t raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    b.insert(b.end(), raw, raw + sizeof(T));
    return *this;
  }
  /// A NUL-terminated string, as NatNet sends names.
  NatNetBytes& str(const char* s) {
    b.insert(b.end(), s, s + std::strlen(s) + 1);
    return *this;
  }
  NatNetBytes& bytes(const std::vector<uint8_t>& v) {
    b.insert(b.end(), v.begin(), v.end());
    return *this;
  }
  std::vector<uint8_t> b;
};

/// Bitstream version a datagram is built for.
struct Bitstream {
  int major = 3, minor = 0;
  bool sized() const { return major > 4 || (major == 4 && minor > 0); }  // UnpackDataSize
  bool rotation_offsets() const { return major > 4 || (major == 4 && minor >= 2); }
};

/// "i32 count, [i32 bytes,] entries" (PacketClient UnpackDataSize after each count).
inline void natnet_section(NatNetBytes& p, const Bitstream& v, int32_t count,
                           const NatNetBytes& entries) {
  p.put<int32_t>(count);
  if (v.sized()) p.put<int32_t>(static_cast<int32_t>(entries.b.size()));
  p.bytes(entries.b);
}

inline void natnet_rigid_body(NatNetBytes& p, const NatNetBody& r, float error = 0.0002f) {
  p.put(r.id).put(r.x).put(r.y).put(r.z).put(r.qx).put(r.qy).put(r.qz).put(r.qw);
  p.put<float>(error).put<int16_t>(r.tracked ? 1 : 0);
}

inline std::vector<uint8_t> natnet_message(uint16_t id, const NatNetBytes& payload) {
  NatNetBytes packet;
  packet.put<uint16_t>(id).put<uint16_t>(static_cast<uint16_t>(payload.b.size()));
  packet.bytes(payload.b);
  return packet.b;
}

/// What the frame of data carries besides the rigid bodies.
struct NatNetFrameExtras {
  bool full = false;  ///< every section populated (marker sets, skeleton, asset, plates, ...)
  double timestamp_s = 0.0;
  uint64_t mid_exposure = 1, data_received = 2, transmit = 3;
  uint32_t precision_s = 0, precision_fraction = 0;  ///< 4.1+
  int16_t params = 0;
};

/// NAT_FRAMEOFDATA in the order of PacketClient.cpp's UnpackFrameData.
inline std::vector<uint8_t> natnet_frame(int32_t frame, const std::vector<NatNetBody>& bodies,
                                         const Bitstream& v, const NatNetFrameExtras& x) {
  NatNetBytes p;
  p.put<int32_t>(frame);  // UnpackFramePrefixData
  {                       // UnpackMarkersetData
    NatNetBytes e;
    e.str("pen").put<int32_t>(1).put(0.f).put(0.f).put(0.f);
    if (x.full) e.str("all").put<int32_t>(2).put(1.f).put(2.f).put(3.f).put(4.f).put(5.f).put(6.f);
    natnet_section(p, v, x.full ? 2 : 1, e);
  }
  {  // UnpackLegacyOtherMarkers
    NatNetBytes e;
    if (x.full) e.put(1.f).put(2.f).put(3.f);
    natnet_section(p, v, x.full ? 1 : 0, e);
  }
  {  // UnpackRigidBodyData
    NatNetBytes e;
    for (const auto& r : bodies) natnet_rigid_body(e, r);
    natnet_section(p, v, static_cast<int32_t>(bodies.size()), e);
  }
  {  // UnpackSkeletonData: skeleton 3 with one bone that reuses id 1 (must not be taken)
    NatNetBytes e;
    if (x.full) {
      e.put<int32_t>(3).put<int32_t>(1);
      natnet_rigid_body(e, {1, 5.f, 5.f, 5.f});
    }
    natnet_section(p, v, x.full ? 1 : 0, e);
  }
  if (v.sized()) {  // UnpackAssetData (4.1+): id, bodies, markers
    NatNetBytes e;
    if (x.full) {
      e.put<int32_t>(40).put<int32_t>(1);
      natnet_rigid_body(e, {1, 6.f, 6.f, 6.f});  // same id again: an asset's body is not the pen
      e.put<int32_t>(1);                         // UnpackAssetMarkerData
      e.put<int32_t>(7).put(1.f).put(2.f).put(3.f).put(0.01f).put<int16_t>(0).put(0.0001f);
    }
    natnet_section(p, v, x.full ? 1 : 0, e);
  }
  {  // UnpackLabeledMarkerData: id, xyz, size, params, residual
    NatNetBytes e;
    if (x.full)
      e.put<int32_t>(0x00010002).put(1.f).put(1.f).put(1.f).put(0.01f).put<int16_t>(0).put(1e-4f);
    natnet_section(p, v, x.full ? 1 : 0, e);
  }
  {  // UnpackForcePlateData: id, channels; per channel: frames, values
    NatNetBytes e;
    if (x.full) e.put<int32_t>(1).put<int32_t>(1).put<int32_t>(2).put(1.f).put(2.f);
    natnet_section(p, v, x.full ? 1 : 0, e);
  }
  {  // UnpackDeviceData
    NatNetBytes e;
    if (x.full) e.put<int32_t>(2).put<int32_t>(2).put<int32_t>(1).put(3.f).put<int32_t>(0);
    natnet_section(p, v, x.full ? 1 : 0, e);
  }
  // UnpackFrameSuffixData
  p.put<uint32_t>(x.full ? 0x01020304u : 0u).put<uint32_t>(0).put<double>(x.timestamp_s);
  p.put<uint64_t>(x.mid_exposure).put<uint64_t>(x.data_received).put<uint64_t>(x.transmit);
  if (v.sized()) p.put<uint32_t>(x.precision_s).put<uint32_t>(x.precision_fraction);
  p.put<int16_t>(x.params).put<int32_t>(0);
  return natnet_message(kNatFrameOfData, p);
}

/// NAT_FRAMEOFDATA (3.x) with one marker set, the given rigid bodies, empty other sections.
inline std::vector<uint8_t> natnet_frame(int32_t frame, const std::vector<NatNetBody>& bodies) {
  NatNetFrameExtras x;
  x.timestamp_s = frame / 60.0;
  return natnet_frame(frame, bodies, Bitstream{3, 0}, x);
}
inline std::vector<uint8_t> natnet_frame(int32_t frame, const std::vector<NatNetBody>& bodies,
                                         const Bitstream& v) {
  NatNetFrameExtras x;
  x.timestamp_s = frame / 60.0;
  return natnet_frame(frame, bodies, v, x);
}

/// NAT_SERVERINFO: sSender {char szName[256]; u8 Version[4]; u8 NatNetVersion[4]}, followed in
/// 4.x by further connection info (here: 8 bytes of clock frequency and a data port).
inline std::vector<uint8_t> natnet_server_info(const Bitstream& v, const char* app = "Motive") {
  NatNetBytes p;
  std::vector<uint8_t> name(256, 0);
  std::memcpy(name.data(), app, std::strlen(app));
  p.bytes(name).put<uint8_t>(3).put<uint8_t>(1).put<uint8_t>(0).put<uint8_t>(0);
  p.put<uint8_t>(static_cast<uint8_t>(v.major)).put<uint8_t>(static_cast<uint8_t>(v.minor));
  p.put<uint8_t>(0).put<uint8_t>(0);
  p.put<uint64_t>(10000000).put<uint16_t>(1511);
  return natnet_message(kNatServerInfo, p);
}

/// NAT_RESPONSE to the "Bitstream" request: "Bitstream,4.1.0".
inline std::vector<uint8_t> natnet_bitstream_response(const Bitstream& v) {
  NatNetBytes p;
  p.str(("Bitstream," + std::to_string(v.major) + "." + std::to_string(v.minor) + ".0").c_str());
  return natnet_message(kNatResponse, p);
}

struct NatNetBodyDef {
  std::string name;
  int32_t id;
  std::vector<std::string> markers = {"m1", "m2", "m3"};
};

/// UnpackRigidBodyDescription: name, id, parent id, offset xyz, [4.2+ rotation offset], marker
/// count, positions, active labels, [4.0+ marker names].
inline void natnet_body_def(NatNetBytes& p, const Bitstream& v, const NatNetBodyDef& d) {
  p.str(d.name.c_str()).put<int32_t>(d.id).put<int32_t>(-1).put(0.f).put(0.f).put(0.f);
  if (v.rotation_offsets()) p.put(0.f).put(0.f).put(0.f).put(1.f);
  p.put<int32_t>(static_cast<int32_t>(d.markers.size()));
  for (size_t i = 0; i < d.markers.size(); ++i) p.put(0.01f * i).put(0.f).put(0.f);
  for (size_t i = 0; i < d.markers.size(); ++i) p.put<int32_t>(0);
  if (v.major >= 4)
    for (const auto& m : d.markers) p.str(m.c_str());
}

/// NAT_MODELDEF (UnpackDescription): a marker set, the rigid bodies, a skeleton whose bone is
/// named like a body, a camera; 4.1+ also an asset, each dataset "i32 type, i32 bytes, body".
inline std::vector<uint8_t> natnet_modeldef(const Bitstream& v,
                                            const std::vector<NatNetBodyDef>& bodies) {
  std::vector<std::pair<int32_t, NatNetBytes>> sets;
  {
    NatNetBytes e;  // type 0 marker set: name, count, names
    e.str("pen").put<int32_t>(2).str("pen_1").str("pen_2");
    sets.emplace_back(0, e);
  }
  for (const auto& d : bodies) {
    NatNetBytes e;  // type 1 rigid body
    natnet_body_def(e, v, d);
    sets.emplace_back(1, e);
  }
  {
    NatNetBytes e;  // type 2 skeleton: name, id, bones
    e.str("skel").put<int32_t>(3).put<int32_t>(1);
    natnet_body_def(e, v, {"Pen", 99});  // a bone named like the pen: not a top-level body
    sets.emplace_back(2, e);
  }
  {
    NatNetBytes e;  // type 5 camera: name, position, orientation
    e.str("cam").put(1.f).put(2.f).put(3.f).put(0.f).put(0.f).put(0.f).put(1.f);
    sets.emplace_back(5, e);
  }
  if (v.sized()) {
    NatNetBytes e;  // type 6 asset: name, type, id, bodies, markers (name id xyz size params)
    e.str("asset").put<int32_t>(0).put<int32_t>(40).put<int32_t>(1);
    natnet_body_def(e, v, {"Pen", 98});
    e.put<int32_t>(1).str("am").put<int32_t>(1).put(0.f).put(0.f).put(0.f).put(0.01f);
    e.put<int16_t>(0);
    sets.emplace_back(6, e);
  }
  NatNetBytes p;
  p.put<int32_t>(static_cast<int32_t>(sets.size()));
  for (const auto& [type, e] : sets) {
    p.put<int32_t>(type);
    if (v.sized()) p.put<int32_t>(static_cast<int32_t>(e.b.size()));
    p.bytes(e.b);
  }
  return natnet_message(kNatModelDef, p);
}

}  // namespace ceac::test
