#pragma once
// The E-TWO / Hosmer elbow driven by a Basicmicro RoboClaw (motor 1, quadrature encoder) over
// packet serial on the Pi's UART.
//
// Mapping: encoder counts = offset_counts + encoder_sign * counts_per_deg * flexion_deg.
// Commands: in "position" mode (default) a non-zero velocity is sent as command 65, a
// speed-limited move towards the ROM limit in the direction of motion, so the DRIVE stops the
// joint at the limit even if the Pi stops talking; it is sent once per move (again only when the
// target or, beyond resend_speed_fraction, the speed changes); zero is sent as command 38
// (decelerate to 0).
// In "speed" mode velocities go as command 38 and the ROM is enforced here from the last read.
// The drive's own serial timeout (command 14) stops the motor if packets stop arriving.
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "elbow/elbow_interface.hpp"
#include "roboclaw/roboclaw_client.hpp"
#include "roboclaw/serial_port.hpp"
#include "util/status.hpp"

namespace ceac::util {
class ConfigReader;
}

namespace ceac::hw {

/// Defaults: the one public ISIR Hosmer E-TWO configuration, isir/SAM
/// (src/components/internal/actuators/osmer_elbow.cpp, class OsmerElbow, "elbow_v1"): address
/// 0x80, M1, 230400 baud, 23422 counts/deg, QPPS 1,295,000, ROM -100..0 deg in SAM's angle
/// (0 = straight, flexion negative, so encoder_sign -1 here), homed at its +2 deg end stop
/// (= flexion -2 deg) where SAM sets the count to 2 x 23422 (so offset_counts 0). See
/// docs/hardware.md for where each number comes from and the bench calibration.
struct RoboclawElbowConfig {
  std::string device = "/dev/serial0";  ///< UART device (Pi: /dev/serial0 = GPIO14/15)
  int baud = 230400;                    ///< packet serial baud set on the drive (SAM)
  int address = 0x80;                   ///< packet serial address set on the drive (0x80..0x87)
  double counts_per_deg = 23422.0;      ///< encoder counts per degree of flexion (SAM; calibrate)
  int32_t offset_counts = 0;            ///< encoder count at flexion 0 deg (straight)
  int encoder_sign = -1;                ///< +1: counts increase with flexion, -1: decrease (SAM)
  double max_qpps = 1'295'000.0;        ///< speed ceiling in counts/s, the drive's QPPS (SAM)
  double accel_deg_s2 = 600.0;          ///< acceleration/deceleration of every move (deg/s^2)
  /// ROM limits sent to the drive as move targets: SAM's -100..0 deg as flexion 0..100 deg.
  ElbowLimits limits{50.0, 0.0, 100.0, 0.25};
  /// Budget of one read()/write(), retries and the silence before each included (ms).
  int timeout_ms = 30;
  int max_attempts = 2;          ///< tries of one request on CRC error / no reply
  double loop_period_s = 0.005;  ///< the controller's loop period: one read()+write() must fit
  std::string command_mode = "position";  ///< "position" (drive enforces ROM) or "speed"
  /// Position mode re-sends command 65 for the same target only when the speed differs from
  /// the one sent by more than this fraction of it (a move is restarted by each command 65).
  double resend_speed_fraction = 0.1;
  double drive_serial_timeout_s = 0.5;  ///< drive stops if no packet for this long; 0 = off
  int status_every = 10;                ///< read the status word every N read() calls
  /// Bit map and width of the command 90 reply: "auto" (from the firmware version read at
  /// configure(): 4.x -> "v4", older -> "legacy"), "v4" (4 bytes) or "legacy" (2 bytes).
  /// The old key `status_bytes: 4 | 2` means "v4" | "legacy".
  std::string status_format = "auto";
  /// Homing (`ceac elbow calibrate` / `ceac elbow home`; not used by the backend): the open-loop
  /// duty that drives slowly to the extension end stop (+ = the drive's forward; SAM:
  /// forward(15) of 127 = 11.8 %) and the flexion angle of that stop (SAM: +2 deg in its angle
  /// = flexion -2 deg). The RoboClaw's count restarts at 0 at power-up: home after each one.
  double home_duty_percent = 11.8;
  double home_stop_flexion_deg = -2.0;
};

/// The serial line's time budget of a configuration (8N1: 10 bits a byte).
struct WireBudget {
  int read_bytes = 0;    ///< one read(): encoder, speed and status, requests + replies
  int write_bytes = 0;   ///< one write(): the largest command + its ack
  double read_ms = 0.0;  ///< their time on the wire at the configured baud
  double write_ms = 0.0;
  double cycle_ms = 0.0;    ///< read() + write()
  double attempt_ms = 0.0;  ///< what one attempt has: (timeout - silences) / attempts
  util::Status problem;     ///< ok, or why the configuration cannot work, with the numbers
};
WireBudget wire_budget(const RoboclawElbowConfig& config);

/// Reads the keys of a `roboclaw:` section (see docs/hardware.md). Throws util::ConfigError.
RoboclawElbowConfig roboclaw_config_from(const util::ConfigReader& reader,
                                         RoboclawElbowConfig defaults = {});

class RoboclawElbow : public ElbowInterface {
 public:
  explicit RoboclawElbow(RoboclawElbowConfig config);
  ~RoboclawElbow() override;

  util::Status configure() override;
  util::Status activate() override;
  void deactivate() override;
  /// Sends speed 0 if the serial line is free; returns false while a packet is on the wire
  /// (a second packet would corrupt both): the drive's serial timeout
  /// (drive_serial_timeout_s, command 14) then stops the motor.
  bool emergency_stop() override;
  util::Status read(ElbowReading& out) override;
  util::Status write(double extension_velocity_deg_s) override;
  const char* backend() const override { return "roboclaw"; }

  const std::string& firmware_version() const { return firmware_; }
  /// The status bit map in use (resolved at configure()).
  roboclaw::StatusFormat status_format() const { return format_; }
  /// Empty, or which protection this drive lacks (e.g. no serial timeout on older firmware),
  /// set by activate() and logged once as a warning.
  const std::string& missing_protection() const { return missing_protection_; }
  const roboclaw::ClientStats& stats() const { return client_.stats(); }

  int32_t deg_to_counts(double flexion_deg) const;
  double counts_to_deg(int32_t counts) const;

 private:
  int64_t deadline() const;

  RoboclawElbowConfig cfg_;
  roboclaw::SerialPort port_;
  roboclaw::Client client_;
  std::string firmware_;
  std::optional<roboclaw::FirmwareVersion> version_;
  roboclaw::StatusFormat format_ = roboclaw::StatusFormat::kV4;
  std::string missing_protection_;
  // The controller's watchdog may call deactivate() while the loop is inside read() or write():
  // every call holds this, so device exchanges never interleave (they are bounded by their own
  // timeouts, so the wait is too).
  std::mutex io_mutex_;
  bool configured_ = false;
  bool active_ = false;
  unsigned reads_ = 0;
  uint32_t last_status_ = 0;
  double last_flexion_deg_ = 0.0;
  // The command 65 move the drive is executing (position mode), to send it once per move.
  struct Move {
    int32_t target_counts;
    uint32_t speed_qpps;
  };
  std::optional<Move> move_;
  bool have_reading_ = false;
};

}  // namespace ceac::hw
