#include "mocap/natnet.hpp"

#include <cstring>

namespace ceac::hw::mocap {

namespace {
// Bounds-checked little-endian reader; after the first failure every read fails.
class Cursor {
 public:
  Cursor(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  template <typename T>
  bool read(T& out) {
    if (!ok_ || size_ - offset_ < sizeof(T)) return fail("truncated");
    std::memcpy(&out, data_ + offset_, sizeof(T));  // x86 / ARM hosts are little-endian too
    offset_ += sizeof(T);
    return true;
  }
  bool skip(size_t bytes) {
    if (!ok_ || size_ - offset_ < bytes) return fail("truncated");
    offset_ += bytes;
    return true;
  }
  bool skip_string() {
    if (!ok_) return false;
    const void* nul = std::memchr(data_ + offset_, 0, size_ - offset_);
    if (nul == nullptr) return fail("unterminated name");
    offset_ = static_cast<const uint8_t*>(nul) - data_ + 1;
    return true;
  }
  /// A count that must be >= 0 and whose elements (each at least min_bytes) fit in what is left.
  bool count(int32_t& n, size_t min_bytes, const char* what) {
    if (!read(n)) return false;
    if (n < 0 || static_cast<size_t>(n) * min_bytes > size_ - offset_)
      return fail(std::string("bad ") + what + " count " + std::to_string(n));
    return true;
  }
  bool fail(std::string why) {
    if (ok_) error_ = why + " at byte " + std::to_string(offset_);
    ok_ = false;
    return false;
  }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t offset_ = 0;
  bool ok_ = true;
  std::string error_;
};

constexpr size_t kRigidBodyBytes = 4 + 12 + 16 + 4 + 2;

bool read_rigid_body(Cursor& c, NatNetRigidBody* out) {
  int32_t id = 0;
  float v[8] = {};
  int16_t params = 0;
  if (!c.read(id)) return false;
  for (float& f : v)
    if (!c.read(f)) return false;
  if (!c.read(params)) return false;
  if (out != nullptr) {
    out->id = id;
    out->position = {v[0], v[1], v[2]};
    out->orientation = Eigen::Quaternionf(v[6], v[3], v[4], v[5]);  // stored qx qy qz qw
    out->mean_error_m = v[7];
    out->tracked = (params & 0x01) != 0;
  }
  return true;
}

bool skip_channels(Cursor& c, const char* what) {
  int32_t n;
  if (!c.count(n, 8, what)) return false;
  for (int32_t i = 0; i < n; ++i) {
    int32_t id, channels;
    if (!c.read(id) || !c.count(channels, 4, "channel")) return false;
    for (int32_t k = 0; k < channels; ++k) {
      int32_t frames;
      if (!c.count(frames, 4, "channel frame") || !c.skip(static_cast<size_t>(frames) * 4))
        return false;
    }
  }
  return true;
}
}  // namespace

const NatNetRigidBody* NatNetFrame::find(int32_t id) const {
  for (const auto& rb : rigid_bodies)
    if (rb.id == id) return &rb;
  return nullptr;
}

NatNetParse parse_natnet_packet(const uint8_t* data, size_t size, int natnet_major) {
  NatNetParse result;
  if (natnet_major != 3) {
    result.error = "unsupported NatNet version " + std::to_string(natnet_major) + " (3 only)";
    return result;
  }
  Cursor head(data, size);
  uint16_t message = 0, payload = 0;
  if (!head.read(message) || !head.read(payload)) {
    result.error = "packet shorter than its 4-byte header";
    return result;
  }
  if (static_cast<size_t>(payload) + 4 > size) {
    result.error = "header announces " + std::to_string(payload) + " payload bytes, datagram has " +
                   std::to_string(size - 4);
    return result;
  }
  if (message != kNatNetFrameOfData) {
    result.other_message = true;
    return result;
  }
  Cursor c(data + 4, payload);
  NatNetFrame frame;
  int32_t n = 0;
  c.read(frame.frame_number);
  if (c.count(n, 5, "marker set"))
    for (int32_t i = 0; i < n && c.ok(); ++i) {
      int32_t markers;
      if (c.skip_string() && c.count(markers, 12, "marker"))
        c.skip(static_cast<size_t>(markers) * 12);
    }
  if (c.count(n, 12, "unlabeled marker")) c.skip(static_cast<size_t>(n) * 12);
  if (c.count(n, kRigidBodyBytes, "rigid body"))
    for (int32_t i = 0; i < n && c.ok(); ++i) {
      NatNetRigidBody rb;
      if (read_rigid_body(c, &rb)) frame.rigid_bodies.push_back(rb);
    }
  if (c.count(n, 8, "skeleton"))
    for (int32_t i = 0; i < n && c.ok(); ++i) {
      int32_t id, bones;
      if (c.read(id) && c.count(bones, kRigidBodyBytes, "skeleton bone"))
        for (int32_t k = 0; k < bones && c.ok(); ++k) read_rigid_body(c, nullptr);
    }
  if (c.count(n, 26, "labeled marker")) c.skip(static_cast<size_t>(n) * 26);
  skip_channels(c, "force plate");
  skip_channels(c, "device");
  c.read(frame.timecode);
  c.read(frame.timecode_subframe);
  c.read(frame.timestamp_s);
  c.read(frame.mid_exposure_ticks);
  c.read(frame.data_received_ticks);
  c.read(frame.transmit_ticks);
  int16_t params = 0;
  int32_t eod = 0;
  c.read(params);
  c.read(eod);
  if (!c.ok()) {
    result.error = "frame of data: " + c.error();
    return result;
  }
  frame.recording = (params & 0x01) != 0;
  result.frame = std::move(frame);
  return result;
}

}  // namespace ceac::hw::mocap
