#include "mocap/natnet.hpp"

#include <cstring>
#include <sstream>

namespace ceac::hw::mocap {

namespace {
// Bounds-checked little-endian reader over [offset, end) of one payload; after the first failure
// every read fails. Offsets in errors are from the start of the payload.
class Cursor {
 public:
  Cursor(const uint8_t* data, size_t size) : data_(data), end_(size) {}

  template <typename T>
  bool read(T& out) {
    if (!ok_ || end_ - offset_ < sizeof(T)) return fail("truncated");
    std::memcpy(&out, data_ + offset_, sizeof(T));  // x86 / ARM hosts are little-endian too
    offset_ += sizeof(T);
    return true;
  }
  bool skip(size_t bytes) {
    if (!ok_ || end_ - offset_ < bytes) return fail("truncated");
    offset_ += bytes;
    return true;
  }
  bool skip_string() { return read_string(nullptr); }
  bool read_string(std::string* out) {
    if (!ok_) return false;
    const void* nul = std::memchr(data_ + offset_, 0, end_ - offset_);
    if (nul == nullptr) return fail("unterminated name");
    const size_t end = static_cast<size_t>(static_cast<const uint8_t*>(nul) - data_);
    if (out != nullptr) out->assign(reinterpret_cast<const char*>(data_ + offset_), end - offset_);
    offset_ = end + 1;
    return true;
  }
  /// A count that must be >= 0 and whose elements (each at least min_bytes) fit in what is left.
  bool count(int32_t& n, size_t min_bytes, const char* what) {
    if (!read(n)) return false;
    if (n < 0 || static_cast<size_t>(n) * min_bytes > end_ - offset_)
      return fail(std::string("bad ") + what + " count " + std::to_string(n));
    return true;
  }
  /// The next `bytes` as a cursor of their own (this one moves past them).
  bool section(int32_t bytes, const char* what, Cursor& out) {
    if (!ok_) return false;
    if (bytes < 0 || static_cast<size_t>(bytes) > end_ - offset_)
      return fail(std::string("bad ") + what + " section size " + std::to_string(bytes) + " (" +
                  std::to_string(end_ - offset_) + " bytes left)");
    out = Cursor(data_, offset_ + static_cast<size_t>(bytes));
    out.offset_ = offset_;
    offset_ += static_cast<size_t>(bytes);
    return true;
  }
  /// Takes over the failure of a section cursor.
  bool adopt(const Cursor& inner) {
    if (inner.ok_ || !ok_) return ok_ && inner.ok_;
    error_ = inner.error_;
    ok_ = false;
    return false;
  }
  bool fail(const std::string& why) {
    if (ok_) error_ = why + " at byte " + std::to_string(offset_);
    ok_ = false;
    return false;
  }
  bool ok() const { return ok_; }
  size_t left() const { return end_ - offset_; }
  size_t offset() const { return offset_; }
  const std::string& error() const { return error_; }

 private:
  const uint8_t* data_;
  size_t end_;
  size_t offset_ = 0;
  bool ok_ = true;
  std::string error_;
};

constexpr size_t kRigidBodyBytes = 4 + 12 + 16 + 4 + 2;
constexpr size_t kLabeledMarkerBytes = 4 + 12 + 4 + 2 + 4;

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

// The entries of each frame section (the count has been read).
void marker_sets(Cursor& c, int32_t n) {
  for (int32_t i = 0; i < n && c.ok(); ++i) {
    int32_t markers;
    if (c.skip_string() && c.count(markers, 12, "marker"))
      c.skip(static_cast<size_t>(markers) * 12);
  }
}
void skeletons(Cursor& c, int32_t n) {
  for (int32_t i = 0; i < n && c.ok(); ++i) {
    int32_t id, bones;
    if (c.read(id) && c.count(bones, kRigidBodyBytes, "skeleton bone"))
      for (int32_t k = 0; k < bones && c.ok(); ++k) read_rigid_body(c, nullptr);
  }
}
void assets(Cursor& c, int32_t n) {
  for (int32_t i = 0; i < n && c.ok(); ++i) {
    int32_t id, bodies, markers;
    if (c.read(id) && c.count(bodies, kRigidBodyBytes, "asset rigid body") &&
        c.skip(static_cast<size_t>(bodies) * kRigidBodyBytes) &&
        c.count(markers, kLabeledMarkerBytes, "asset marker"))
      c.skip(static_cast<size_t>(markers) * kLabeledMarkerBytes);
  }
}
void channels(Cursor& c, int32_t n) {
  for (int32_t i = 0; i < n && c.ok(); ++i) {
    int32_t id, count;
    if (!c.read(id) || !c.count(count, 4, "channel")) return;
    for (int32_t k = 0; k < count && c.ok(); ++k) {
      int32_t frames;
      if (c.count(frames, 4, "channel frame")) c.skip(static_cast<size_t>(frames) * 4);
    }
  }
}

// One frame section: "i32 count[, i32 bytes], entries". With byte counts (4.1+) the entries are
// read inside their declared bytes and must fill them exactly, so a misread layout cannot slide.
template <typename Entries>
int32_t section(Cursor& c, const NatNetVersion& v, size_t min_entry, const char* what,
                Entries entries) {
  int32_t n = 0;
  if (!v.has_section_sizes()) {
    if (c.count(n, min_entry, what)) entries(c, n);
    return n;
  }
  int32_t bytes = 0;
  Cursor body(nullptr, 0);
  if (!c.read(n) || !c.read(bytes) || !c.section(bytes, what, body)) return 0;
  if (n < 0 || static_cast<size_t>(n) * min_entry > body.left()) {
    c.fail(std::string("bad ") + what + " count " + std::to_string(n) + " (section of " +
           std::to_string(bytes) + " bytes)");
    return 0;
  }
  entries(body, n);
  if (body.ok() && body.left() != 0)
    body.fail(std::string("bad ") + what + " section size " + std::to_string(bytes) + " (" +
              std::to_string(body.left()) + " bytes not accounted for by " + std::to_string(n) +
              " entries)");
  c.adopt(body);
  return n;
}

std::string header_error(const uint8_t* data, size_t size, uint16_t& message, uint16_t& payload) {
  Cursor head(data, size);
  if (!head.read(message) || !head.read(payload)) return "packet shorter than its 4-byte header";
  if (static_cast<size_t>(payload) + 4 > size)
    return "header announces " + std::to_string(payload) + " payload bytes, datagram has " +
           std::to_string(size - 4);
  return {};
}

// The frame of data, or the reason it does not parse as version v.
std::optional<NatNetFrame> read_frame(const uint8_t* payload, size_t size, const NatNetVersion& v,
                                      std::string& error) {
  Cursor c(payload, size);
  NatNetFrame frame;
  frame.version = v;
  c.read(frame.frame_number);
  section(c, v, 5, "marker set", marker_sets);
  section(c, v, 12, "unlabeled marker",
          [](Cursor& s, int32_t n) { s.skip(static_cast<size_t>(n) * 12); });
  section(c, v, kRigidBodyBytes, "rigid body", [&frame](Cursor& s, int32_t n) {
    for (int32_t i = 0; i < n && s.ok(); ++i) {
      NatNetRigidBody rb;
      if (read_rigid_body(s, &rb)) frame.rigid_bodies.push_back(rb);
    }
  });
  section(c, v, 8, "skeleton", skeletons);
  if (v.has_section_sizes())
    frame.asset_count = static_cast<uint32_t>(section(c, v, 12, "asset", assets));
  section(c, v, kLabeledMarkerBytes, "labeled marker",
          [](Cursor& s, int32_t n) { s.skip(static_cast<size_t>(n) * kLabeledMarkerBytes); });
  section(c, v, 8, "force plate", channels);
  section(c, v, 8, "device", channels);
  c.read(frame.timecode);
  c.read(frame.timecode_subframe);
  c.read(frame.timestamp_s);
  c.read(frame.mid_exposure_ticks);
  c.read(frame.data_received_ticks);
  c.read(frame.transmit_ticks);
  if (v.has_section_sizes()) {
    c.read(frame.precision_timestamp_s);
    c.read(frame.precision_timestamp_fraction);
  }
  int32_t eod = 0;
  c.read(frame.params);
  c.read(eod);
  if (!c.ok()) {
    error = c.error();
    return std::nullopt;
  }
  frame.recording = (frame.params & 0x01) != 0;
  frame.models_changed = (frame.params & 0x02) != 0;
  frame.bitstream_changed = (frame.params & 0x04) != 0;
  return frame;
}

// The model definitions (NAT_MODELDEF datasets), rigid bodies kept.
void rigid_body_def(Cursor& c, const NatNetVersion& v, NatNetRigidBodyDef* out) {
  NatNetRigidBodyDef d;
  float offset[3];
  c.read_string(&d.name);
  c.read(d.id);
  c.read(d.parent_id);
  for (float& f : offset) c.read(f);
  if (v.has_rotation_offsets()) c.skip(16);
  int32_t markers = 0;
  // Marker positions, active labels, then (4.0+) names.
  if (c.count(markers, 16, "rigid body marker") && c.skip(static_cast<size_t>(markers) * 16) &&
      v.major >= 4)
    for (int32_t i = 0; i < markers && c.ok(); ++i) c.skip_string();
  if (out != nullptr && c.ok()) *out = d;
}

void dataset(Cursor& c, const NatNetVersion& v, int32_t type, NatNetModelDefs& defs) {
  int32_t n = 0;
  switch (type) {
    case 0:  // marker set: name, names of its markers
      if (c.skip_string() && c.count(n, 1, "marker name"))
        for (int32_t i = 0; i < n && c.ok(); ++i) c.skip_string();
      return;
    case 1: {  // rigid body
      NatNetRigidBodyDef d;
      rigid_body_def(c, v, &d);
      if (c.ok()) defs.rigid_bodies.push_back(d);
      return;
    }
    case 2: {  // skeleton: name, id, bones
      int32_t id;
      if (c.skip_string() && c.read(id) && c.count(n, 25, "skeleton bone"))
        for (int32_t i = 0; i < n && c.ok(); ++i) rigid_body_def(c, v, nullptr);
      return;
    }
    case 3: {  // force plate: id, serial, size, origin, 12x12 calibration, 4 corners, types
      int32_t id;
      if (c.read(id) && c.skip_string() && c.skip(4 * (2 + 3 + 144 + 12) + 8) &&
          c.count(n, 1, "force plate channel"))
        for (int32_t i = 0; i < n && c.ok(); ++i) c.skip_string();
      return;
    }
    case 4: {  // device: id, name, serial, device type, channel data type, channel names
      int32_t id;
      if (c.read(id) && c.skip_string() && c.skip_string() && c.skip(8) &&
          c.count(n, 1, "device channel"))
        for (int32_t i = 0; i < n && c.ok(); ++i) c.skip_string();
      return;
    }
    case 5:  // camera: name, position, orientation
      if (c.skip_string()) c.skip(28);
      return;
    case 6: {  // asset (4.1+): name, type, id, rigid bodies, markers
      int32_t asset_type, id;
      if (c.skip_string() && c.read(asset_type) && c.read(id) && c.count(n, 25, "asset body"))
        for (int32_t i = 0; i < n && c.ok(); ++i) rigid_body_def(c, v, nullptr);
      if (c.count(n, 23, "asset marker"))
        for (int32_t i = 0; i < n && c.ok(); ++i)
          if (c.skip_string()) c.skip(4 + 12 + 4 + 2);
      return;
    }
    default:
      c.fail("unknown dataset type " + std::to_string(type));
  }
}
}  // namespace

util::Status check_natnet_version(const NatNetVersion& v) {
  if ((v.major == 3 && (v.minor == 0 || v.minor == 1)) ||
      (v.major == 4 && v.minor <= 3 && v.minor >= 0))
    return util::ok_status();
  return util::error_status("NatNet " + v.str() +
                            " is not supported (3.0, 3.1, 4.0, 4.1, 4.2, 4.3)");
}

std::optional<NatNetVersion> parse_natnet_version(const std::string& text) {
  std::istringstream in(text);
  NatNetVersion v;
  v.minor = 0;
  if (!(in >> v.major) || v.major < 0 || v.major > 255) return std::nullopt;
  for (int part = 0; part < 3 && in.peek() == '.'; ++part) {
    in.get();
    int x;
    if (!(in >> x) || x < 0 || x > 255) return std::nullopt;
    if (part == 0) v.minor = x;
  }
  in >> std::ws;
  if (!in.eof()) return std::nullopt;
  return v;
}

const NatNetRigidBody* NatNetFrame::find(int32_t id) const {
  for (const auto& rb : rigid_bodies)
    if (rb.id == id) return &rb;
  return nullptr;
}

std::optional<int32_t> NatNetModelDefs::find_id(const std::string& name) const {
  for (const auto& rb : rigid_bodies)
    if (rb.name == name) return rb.id;
  return std::nullopt;
}

NatNetParse parse_natnet_packet(const uint8_t* data, size_t size, NatNetVersion version) {
  NatNetParse result;
  if (auto s = check_natnet_version(version); !s.ok()) {
    result.error = s.message();
    return result;
  }
  uint16_t message = 0, payload = 0;
  result.error = header_error(data, size, message, payload);
  if (!result.error.empty()) return result;
  result.message_id = message;
  if (message != kNatNetFrameOfData) {
    result.other_message = true;
    return result;
  }
  std::string why;
  result.frame = read_frame(data + 4, payload, version, why);
  if (result.frame) return result;
  result.error = "NatNet " + version.str() + " frame of data: " + why;
  // Name the layout that does read the datagram: the usual cause is a Motive streaming another
  // bitstream than the one configured.
  const NatNetVersion other =
      version.has_section_sizes() ? NatNetVersion{3, 1} : NatNetVersion{4, 1};
  std::string ignored;
  if (read_frame(data + 4, payload, other, ignored))
    result.error += " (the datagram reads as a NatNet " +
                    std::string(other.has_section_sizes() ? "4.1+" : "3.x/4.0") +
                    " frame: set natnet.version to Motive's bitstream, or auto)";
  return result;
}

NatNetParse parse_natnet_packet(const uint8_t* data, size_t size, int natnet_major) {
  return parse_natnet_packet(data, size, NatNetVersion{natnet_major, 0});
}

std::optional<NatNetServerInfo> parse_natnet_server_info(const uint8_t* data, size_t size) {
  uint16_t message = 0, payload = 0;
  if (!header_error(data, size, message, payload).empty() || message != kNatNetServerInfo ||
      payload < 264)
    return std::nullopt;
  NatNetServerInfo info;
  const char* name = reinterpret_cast<const char*>(data + 4);
  info.application.assign(name, strnlen(name, 256));
  std::memcpy(info.app_version.data(), data + 4 + 256, 4);
  std::memcpy(info.natnet_version.data(), data + 4 + 260, 4);
  return info;
}

std::optional<NatNetVersion> parse_natnet_bitstream_response(const uint8_t* data, size_t size) {
  uint16_t message = 0, payload = 0;
  if (!header_error(data, size, message, payload).empty() || message != kNatNetResponse)
    return std::nullopt;
  const char* text = reinterpret_cast<const char*>(data + 4);
  const std::string reply(text, strnlen(text, payload));
  const std::string prefix = "Bitstream,";
  if (reply.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  return parse_natnet_version(reply.substr(prefix.size()));
}

util::Expected<NatNetModelDefs> parse_natnet_modeldef(const uint8_t* data, size_t size,
                                                      NatNetVersion version) {
  if (auto s = check_natnet_version(version); !s.ok()) return s;
  uint16_t message = 0, payload = 0;
  if (auto why = header_error(data, size, message, payload); !why.empty())
    return util::error_status(std::move(why));
  if (message != kNatNetModelDef)
    return util::error_status("message " + std::to_string(message) + " is not NAT_MODELDEF");
  Cursor c(data + 4, payload);
  NatNetModelDefs defs;
  c.count(defs.datasets, 4, "dataset");
  for (int32_t i = 0; i < defs.datasets && c.ok(); ++i) {
    int32_t type = 0;
    if (!c.read(type)) break;
    if (!version.has_section_sizes()) {
      dataset(c, version, type, defs);
      continue;
    }
    // 4.1+: each description carries its size, so unknown types are skipped.
    int32_t bytes = 0;
    Cursor body(nullptr, 0);
    if (!c.read(bytes) || !c.section(bytes, "dataset", body)) break;
    if (type >= 0 && type <= 6) dataset(body, version, type, defs);
    // A rigid body must fill its declared size: a description read with another minor version's
    // layout (4.2 added rotation offsets) is refused, not turned into a wrong name or id.
    if (type == 1 && body.ok() && body.left() != 0)
      body.fail("bad rigid body description size " + std::to_string(bytes));
    c.adopt(body);
  }
  if (!c.ok())
    return util::error_status("NatNet " + version.str() + " model definitions: " + c.error());
  return defs;
}

namespace {
std::vector<uint8_t> header(uint16_t message, size_t payload) {
  std::vector<uint8_t> p(4 + payload, 0);
  const auto n = static_cast<uint16_t>(payload);
  std::memcpy(p.data(), &message, 2);
  std::memcpy(p.data() + 2, &n, 2);
  return p;
}
}  // namespace

std::vector<uint8_t> natnet_connect_request(const std::optional<NatNetVersion>& requested) {
  // sSender (264) + sConnectionOptions {bool subscribedDataOnly; u8 BitstreamVersion[4]} + 4.
  auto p = header(kNatNetConnect, 264 + 5 + 4);
  if (requested) {
    p[4 + 265] = static_cast<uint8_t>(requested->major);
    p[4 + 266] = static_cast<uint8_t>(requested->minor);
  }
  return p;
}

std::vector<uint8_t> natnet_keepalive_request() { return header(kNatNetKeepAlive, 0); }

std::vector<uint8_t> natnet_modeldef_request(bool with_type_mask) {
  if (!with_type_mask) return header(kNatNetRequestModelDef, 0);
  auto p = header(kNatNetRequestModelDef, 4);
  p[4] = 0x03;  // bit 0 marker sets, bit 1 rigid bodies
  return p;
}

std::vector<uint8_t> natnet_command_request(const std::string& command) {
  auto p = header(kNatNetRequest, command.size() + 1);
  std::memcpy(p.data() + 4, command.data(), command.size());
  return p;
}

}  // namespace ceac::hw::mocap
