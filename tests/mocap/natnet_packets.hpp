#pragma once
// NatNet 3.x frame-of-data datagrams built byte by byte from the published layout (see
// hw/mocap/natnet.hpp), with any set of rigid bodies.
#include <cstdint>
#include <cstring>
#include <vector>

#include "mocap/natnet.hpp"

namespace ceac::test {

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
  std::vector<uint8_t> b;
};

/// NAT_FRAMEOFDATA with one marker set, the given rigid bodies, empty other sections.
inline std::vector<uint8_t> natnet_frame(int32_t frame, const std::vector<NatNetBody>& bodies) {
  NatNetBytes p;
  p.put<int32_t>(frame);
  p.put<int32_t>(1);
  for (char c : std::string("pen")) p.put<char>(c);
  p.put<char>('\0').put<int32_t>(1).put(0.f).put(0.f).put(0.f);  // marker set "pen", 1 marker
  p.put<int32_t>(0);                                             // unlabeled markers
  p.put<int32_t>(static_cast<int32_t>(bodies.size()));
  for (const auto& r : bodies) {
    p.put(r.id).put(r.x).put(r.y).put(r.z).put(r.qx).put(r.qy).put(r.qz).put(r.qw);
    p.put<float>(0.0002f).put<int16_t>(r.tracked ? 1 : 0);
  }
  p.put<int32_t>(0).put<int32_t>(0).put<int32_t>(0).put<int32_t>(0);  // skeletons..devices
  p.put<uint32_t>(0).put<uint32_t>(0).put<double>(frame / 60.0);
  p.put<uint64_t>(1).put<uint64_t>(2).put<uint64_t>(3).put<int16_t>(0).put<int32_t>(0);
  NatNetBytes packet;
  packet.put<uint16_t>(hw::mocap::kNatNetFrameOfData)
      .put<uint16_t>(static_cast<uint16_t>(p.b.size()));
  packet.b.insert(packet.b.end(), p.b.begin(), p.b.end());
  return packet.b;
}

}  // namespace ceac::test
