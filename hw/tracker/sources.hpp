#pragma once
// Where poses come from: UDP datagrams from the lab's tracker PC, a CSV recording replayed at its
// original timing, or simulated trunk motion.
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tracker/pose.hpp"

namespace ceac::hw {

/// One input item: a parsed pose, or the Status of a refused one and its kind (counted by the
/// caller under to_string(kind)).
struct SourceEvent {
  // Not explicit: `out.push_back({pose})`, `{status, kind}` read as what they are.
  SourceEvent(util::Expected<PoseSample> pose_or_why,  // NOLINT(google-explicit-constructor)
              Rejection why = Rejection::kUnparsable)
      : pose(std::move(pose_or_why)), kind(why) {}
  util::Expected<PoseSample> pose;
  Rejection kind = Rejection::kUnparsable;  ///< why, when !pose
  /// On the first row of a sender followed after the last one went silent (UDP): its
  /// address:port. Another clock, so the caller's age estimate starts again
  /// (PoseValidator::forget_clock).
  std::string new_sender;
};

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  /// Waits up to timeout_ms for input and appends what arrived. false when the source is
  /// finished (end of a recording); never throws inside the loop.
  virtual bool poll(int timeout_ms, std::vector<SourceEvent>& out) = 0;
  virtual std::string describe() const = 0;
};

/// IPv4 networks a datagram may come from (udp.allowed_senders).
class SenderFilter {
 public:
  /// Each entry an IPv4 address ("10.0.0.5") or network ("10.0.0.0/24", "0.0.0.0/0" = any).
  /// An empty list or a malformed entry is an error naming it.
  static util::Expected<SenderFilter> parse(const std::vector<std::string>& entries);
  /// Address in network byte order, as in sockaddr_in.
  bool allows(uint32_t address_be) const;
  /// True if every network is inside 127.0.0.0/8.
  bool loopback_only() const;

 private:
  struct Net {
    uint32_t address;  // host byte order, masked
    uint32_t mask;
  };
  std::vector<Net> nets_;
};

struct UdpOptions {
  std::string bind_address = "127.0.0.1";
  int port = 5005;
  /// Default: loopback only (as the default bind): a Pi that binds 0.0.0.0 must name the
  /// tracker PC, not hear anyone who reaches the port.
  std::vector<std::string> allowed_senders{"127.0.0.0/8"};
  /// Rows handled per poll at most (whatever the datagrams' sizes), so that under a flood the
  /// loop still publishes and reports; a datagram is never split.
  int max_rows_per_poll = 256;
  /// A datagram with more rows is refused whole (kTooManyRows) without parsing them.
  int max_rows_per_datagram = 64;
  /// One sender (address:port) is followed: the first whose datagram holds a row. Another
  /// sender's datagrams are refused whole (kOtherSender) until the followed one has been silent
  /// this long (s); then the next sender heard is followed. Two senders interleaved (a stray
  /// simulator, a second reader on the tracker PC) would mix two clocks and two trunks.
  double sender_release_s = 1.0;
};

/// Text datagrams `index,time,x,y,z,qw,qx,qy,qz` (one or more rows each) on a UDP port. Arrival
/// times are the kernel's receive stamps (SO_TIMESTAMPNS): a stall of this process does not make
/// queued rows look fresh. Throws std::runtime_error naming the address if the socket cannot be
/// bound, std::invalid_argument for a bad allowed_senders list.
std::unique_ptr<PoseSource> make_udp_source(const UdpOptions& options);
std::unique_ptr<PoseSource> make_udp_source(const std::string& bind_address, int port);

/// A recording with a header: `time` or `t` (s), `x,y,z` (optional), `qw,qx,qy,qz`, `index`
/// (optional). Played at its original timing divided by `speed` (speed <= 0: as fast as possible).
/// `loop`: laps follow each other in time (10 ms of recording between a lap's last row and the
/// next one's first) and device times go on increasing. Throws util::CsvError on a malformed
/// file, and on a loop that would take no time (speed <= 0, or every row at one time), at
/// start-up, before anything is published.
std::unique_ptr<PoseSource> make_csv_source(const std::string& path, double speed, bool loop);

/// Simulated trunk flexion profiles. phi(t) in deg, + forward, on top of a standing posture.
struct SimProfile {
  std::string kind = "still";   ///< still | step | ramp | sine
  double rate_hz = 90.0;        ///< pose rate (Hz)
  double sway_deg = 0.8;        ///< sway amplitude (deg), added to every profile
  double sway_hz = 0.25;        ///< sway frequency (Hz)
  double start_s = 2.0;         ///< step / ramp / sine start time (s)
  double amplitude_deg = 10.0;  ///< step height, sine amplitude, ramp end value (deg)
  double ramp_deg_s = 5.0;      ///< ramp speed (deg/s)
  double period_s = 8.0;        ///< sine period; step: back to 0 after period_s (0 = never)
  double noise_deg = 0.05;      ///< white noise on the angle (deg)
  unsigned seed = 1;
};
/// Flexion (deg) of a profile at time t (without noise).
double sim_profile_deg(const SimProfile& p, double t_s);
std::unique_ptr<PoseSource> make_sim_source(const SimProfile& profile);

/// Pose of a tracker on an upright back, flexed by phi (deg) about the mediolateral axis of the
/// OpenVR standing universe (+y up, -z forward).
PoseSample pose_for_flexion(double phi_deg);

}  // namespace ceac::hw
