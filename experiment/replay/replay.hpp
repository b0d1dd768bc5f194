#pragma once
// Replays a recorded trunk signal through the control core, offline.
//
// Input CSV (header required): `t,phi_deg` (s, deg) or raw tracker poses `t,qw,qx,qy,qz`
// (optionally with `x,y,z`), the first pose being the calibration posture.
// Output rows: t, phi_deg, phi_ref_deg, error_deg, omega_deg_s (law output, + = extension, no
// actuator limit), theta_deg (time integral of omega from 0, omega held between samples), active.
#include <string>
#include <vector>

#include "control/trunk_controller.hpp"
#include "kinematics/trunk_angle.hpp"

namespace ceac::replay {

struct ReplayOptions {
  control::Parameters params;                 ///< law parameters
  control::Mode mode = control::Mode::kCeac;  ///< ceac or ccc
  kinematics::WorldAxes axes;                 ///< for pose input
  double quaternion_norm_tolerance = 0.05;    ///< |‖q‖ - 1| accepted and normalised
};

struct ReplayRow {
  double t_s;
  double phi_deg;
  double phi_ref_deg;
  double error_deg;
  double omega_deg_s;
  double theta_deg;
  bool active;
};

/// Throws util::CsvError (file:line:column) or std::invalid_argument (options) on bad input.
std::vector<ReplayRow> replay_file(const std::string& input_csv, const ReplayOptions& options);

/// Replays an angle series (already in degrees) with timestamps in seconds.
std::vector<ReplayRow> replay_angles(const std::vector<double>& t_s,
                                     const std::vector<double>& phi_deg,
                                     const ReplayOptions& options);

/// Writes the output CSV; throws std::runtime_error if the file cannot be written.
void write_replay_csv(const std::string& output_csv, const std::vector<ReplayRow>& rows);

}  // namespace ceac::replay
