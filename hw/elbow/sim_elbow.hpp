#pragma once
// Simulated Hosmer E-TWO: the model used by every test, the demo and the simulated participant.
#include <functional>
#include <mutex>
#include <random>

#include "elbow/elbow_interface.hpp"

namespace ceac::hw {

/// Physical parameters of the E-TWO model.
struct EtwoModelParams {
  double max_flexion_velocity_deg_s = 50.0;    ///< flexing against gravity (paper: ~50 deg/s)
  double max_extension_velocity_deg_s = 60.0;  ///< extension is helped by gravity
  double motor_time_constant_s = 0.05;         ///< first-order lag from command to velocity (s)
  double hard_min_flexion_deg = 0.0;           ///< mechanical stop, extension side (deg)
  double hard_max_flexion_deg = 145.0;         ///< mechanical stop, flexion side (deg)
  double initial_flexion_deg = 90.0;           ///< start posture (deg)
  double position_noise_deg = 0.1;             ///< std dev of the position sensor noise (deg)
  unsigned seed = 1;                           ///< noise seed (deterministic runs)
};

/// Pure model, stepped explicitly (offline simulation).
class EtwoModel {
 public:
  explicit EtwoModel(EtwoModelParams params = {});
  /// Advances by dt_s with the extension-velocity command held over the step.
  void step(double dt_s, double command_extension_velocity_deg_s);
  double flexion_deg() const { return flexion_deg_; }
  /// Extension velocity (deg/s).
  double extension_velocity_deg_s() const { return velocity_deg_s_; }
  double measured_flexion_deg();  ///< with sensor noise
  const EtwoModelParams& params() const { return params_; }

 private:
  EtwoModelParams params_;
  double flexion_deg_;
  double velocity_deg_s_ = 0.0;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
};

/// The model behind the hardware interface, advanced by a clock (monotonic ns by default).
/// Thread-safe: the controller's watchdog may stop it from another thread.
class SimElbow : public ElbowInterface {
 public:
  using Clock = std::function<int64_t()>;
  /// `limits` are enforced on every write, as every backend does (velocity clamp; no motion
  /// further into a soft ROM limit from the model's position).
  explicit SimElbow(EtwoModelParams params = {}, Clock clock = {}, ElbowLimits limits = {});

  util::Status configure() override;
  util::Status activate() override;
  void deactivate() override;
  /// The model's calls never block for long: the same as deactivate().
  bool emergency_stop() override {
    deactivate();
    return true;
  }
  util::Status read(ElbowReading& out) override;
  util::Status write(double extension_velocity_deg_s) override;
  const char* backend() const override { return "sim"; }

  /// Test hooks: make reads / writes fail (a cable pulled).
  void inject_fault(bool fault);
  double true_flexion_deg();
  double commanded_deg_s();

 private:
  void advance_locked();

  std::mutex mutex_;
  EtwoModel model_;
  Clock clock_;
  ElbowLimits limits_;
  int64_t last_ns_ = 0;
  double command_ = 0.0;
  bool active_ = false;
  bool fault_ = false;
};

}  // namespace ceac::hw
