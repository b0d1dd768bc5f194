#include "replay/replay.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "control/control_loop.hpp"
#include "util/csv.hpp"

namespace ceac::replay {

namespace {

std::vector<ReplayRow> run(const std::vector<double>& t_s, const std::vector<double>& phi_deg,
                           const ReplayOptions& options) {
  control::TrunkController controller(options.params, options.mode);
  std::vector<ReplayRow> rows;
  rows.reserve(t_s.size());
  double theta_deg = 0.0;
  double previous_omega = 0.0;
  for (size_t i = 0; i < t_s.size(); ++i) {
    const double dt = i == 0 ? 0.0 : t_s[i] - t_s[i - 1];
    // The elbow integrates the command that was held since the previous sample.
    theta_deg += previous_omega * dt;
    const control::Output out = controller.update(phi_deg[i], dt);
    rows.push_back({t_s[i], out.phi_deg, out.phi_ref_deg, out.error_deg, out.omega_deg_s, theta_deg,
                    out.outside_deadzone});
    previous_omega = out.omega_deg_s;
  }
  return rows;
}

}  // namespace

std::vector<ReplayRow> replay_angles(const std::vector<double>& t_s,
                                     const std::vector<double>& phi_deg,
                                     const ReplayOptions& options) {
  if (t_s.size() != phi_deg.size()) throw std::invalid_argument("t and phi differ in length");
  return run(t_s, phi_deg, options);
}

std::vector<ReplayRow> replay_file(const std::string& input_csv, const ReplayOptions& options) {
  if (auto error = control::validate(options.params)) throw std::invalid_argument(*error);
  const util::CsvTable table = util::read_csv(input_csv);
  const size_t t_col = table.require("t");
  const auto phi_col = table.find("phi_deg");
  const bool poses = !phi_col && table.find("qw");
  if (!phi_col && !poses)
    throw util::CsvError(input_csv +
                         ":1: need either a 'phi_deg' column or quaternion columns qw,qx,qy,qz");
  if (table.rows.empty()) throw util::CsvError(input_csv + ": no data rows");

  std::vector<double> t_s, phi_deg;
  t_s.reserve(table.rows.size());
  phi_deg.reserve(table.rows.size());
  kinematics::TrunkAngleEstimator estimator(options.axes);
  size_t qcol[4] = {0, 0, 0, 0};
  if (poses) {
    const char* names[4] = {"qw", "qx", "qy", "qz"};
    for (int k = 0; k < 4; ++k) qcol[k] = table.require(names[k]);
  }
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const double t = table.number(r, t_col);
    if (!t_s.empty() && t < t_s.back())
      throw util::CsvError(table.where(r, t_col) + ": column 't': time goes backwards (" +
                           std::to_string(t) + " s after " + std::to_string(t_s.back()) + " s)");
    double phi = 0.0;
    if (poses) {
      double q[4];
      for (int k = 0; k < 4; ++k) q[k] = table.number(r, qcol[k]);
      const auto quat = kinematics::normalised_quaternion(q[0], q[1], q[2], q[3],
                                                          options.quaternion_norm_tolerance);
      if (!quat)
        throw util::CsvError(table.where(r, qcol[0]) +
                             ": columns 'qw,qx,qy,qz': degenerate quaternion (norm far from 1)");
      if (!estimator.calibrated()) estimator.calibrate(*quat);
      const auto flexion = estimator.flexion_deg(*quat);
      if (!flexion)
        throw util::CsvError(
            table.where(r, qcol[0]) +
            ": columns 'qw,qx,qy,qz': trunk flexion undefined (lying on its side)");
      phi = *flexion;
    } else {
      phi = table.number(r, *phi_col);
      // The controller refuses such a sample as no trunk angle (LoopConfig::max_abs_phi_deg);
      // through the bare law one phi of 1e308 made omega and theta inf.
      const double max_abs_phi_deg = control::LoopConfig{}.max_abs_phi_deg;
      if (std::fabs(phi) > max_abs_phi_deg)
        throw util::CsvError(table.where(r, *phi_col) + ": column 'phi_deg': '" +
                             table.rows[r][*phi_col] + "' is not a trunk angle (beyond +-" +
                             std::to_string(static_cast<int>(max_abs_phi_deg)) + " deg)");
    }
    t_s.push_back(t);
    phi_deg.push_back(phi);
  }
  return run(t_s, phi_deg, options);
}

void write_replay_csv(const std::string& output_csv, const std::vector<ReplayRow>& rows) {
  std::FILE* out = std::fopen(output_csv.c_str(), "w");
  if (out == nullptr) throw std::runtime_error(output_csv + ": cannot open for writing");
  std::fprintf(out, "t,phi_deg,phi_ref_deg,error_deg,omega_deg_s,theta_deg,active\n");
  for (const auto& r : rows)
    std::fprintf(out, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n", r.t_s, r.phi_deg, r.phi_ref_deg,
                 r.error_deg, r.omega_deg_s, r.theta_deg, r.active ? 1 : 0);
  if (std::fclose(out) != 0) throw std::runtime_error(output_csv + ": write failed");
}

}  // namespace ceac::replay
