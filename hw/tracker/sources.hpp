#pragma once
// Where poses come from: UDP datagrams from the lab's tracker PC, a CSV recording replayed at its
// original timing, or simulated trunk motion.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tracker/pose.hpp"

namespace ceac::hw {

/// One input item: a parsed pose, or the Status of an unparsable one (counted by the caller).
struct SourceEvent {
  util::Expected<PoseSample> pose;
};

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  /// Waits up to timeout_ms for input and appends what arrived. false when the source is
  /// finished (end of a recording); never throws inside the loop.
  virtual bool poll(int timeout_ms, std::vector<SourceEvent>& out) = 0;
  virtual std::string describe() const = 0;
};

/// Text datagrams `index,time,x,y,z,qw,qx,qy,qz` (one or more rows each) on a UDP port.
/// Throws std::runtime_error naming the address if the socket cannot be bound.
std::unique_ptr<PoseSource> make_udp_source(const std::string& bind_address, int port);

/// A recording with a header: `time` or `t` (s), `x,y,z` (optional), `qw,qx,qy,qz`, `index`
/// (optional). Played at its original timing divided by `speed` (speed <= 0: as fast as possible).
/// Throws util::CsvError on a malformed file (at start-up, before anything is published).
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
