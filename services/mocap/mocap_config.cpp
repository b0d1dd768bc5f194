#include "mocap_config.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "tasks/calibration.hpp"
#include "util/config.hpp"

namespace ceac::mocap {

namespace {
using util::ConfigError;

std::string resolve(const std::string& config_path, const std::string& p) {
  if (p.empty() || std::filesystem::path(p).is_absolute()) return p;
  return (std::filesystem::path(config_path).parent_path() / p).lexically_normal().string();
}

Eigen::Vector3d vec3(const util::ConfigReader& r, const std::string& key,
                     const Eigen::Vector3d& d) {
  if (!r.has(key)) return d;
  const auto v = r.get<std::vector<double>>(key, {});
  if (v.size() != 3) throw ConfigError(r.source() + ": key '" + key + "' must be [x, y, z]");
  return {v[0], v[1], v[2]};
}
}  // namespace

Eigen::Isometry3d rigid_from_translation_quaternion(const std::vector<double>& t,
                                                    const std::vector<double>& q,
                                                    const std::string& what) {
  if (t.size() != 3) throw ConfigError(what + ": translation_m must be [x, y, z]");
  if (q.size() != 4) throw ConfigError(what + ": rotation_wxyz must be [w, x, y, z]");
  Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
  const double norm = quat.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > 0.01)
    throw ConfigError(what + ": rotation_wxyz has norm " + std::to_string(norm) +
                      " (must be a unit quaternion)");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = quat.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return T;
}

Eigen::Isometry3d rigid_from_matrix(const std::vector<double>& m, const std::string& what) {
  if (m.size() != 16) throw ConfigError(what + ": matrix must have 16 numbers (row-major 4x4)");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = m[(4 * static_cast<size_t>(r)) + static_cast<size_t>(c)];
  if (!M.allFinite() || (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    throw ConfigError(what + ": matrix last row must be [0, 0, 0, 1]");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  // A scale or shear would silently distort the task geometry (both frames are in metres).
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (err > 1e-4 || R.determinant() < 0)
    throw ConfigError(what +
                      ": matrix rotation part is not a proper rotation (orthonormality error " +
                      std::to_string(err) + ", det " + std::to_string(R.determinant()) + ")");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

MocapConfig load_mocap_config(const std::string& path) {
  MocapConfig c;
  if (path.empty()) return c;
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown(
      "", {"source_id", "source", "natnet", "csv", "transform", "heartbeat_period_s", "log_level"});
  r.reject_unknown("natnet", {"bind", "port", "multicast_group", "multicast_interface", "version",
                              "server_address", "command_port", "keepalive_period_s",
                              "pen_rigid_body_id", "pen_rigid_body_name", "pen_tip_offset_m"});
  r.reject_unknown("csv", {"path", "speed", "loop", "wait_for_reader_s"});
  r.reject_unknown("transform",
                   {"translation_m", "rotation_wxyz", "matrix", "calibration_points_file"});
  c.source_id = r.get<std::string>("source_id", c.source_id);
  if (c.source_id.empty()) throw ConfigError(path + ": key 'source_id' must not be empty");
  c.source = r.get<std::string>("source", c.source, util::one_of({"natnet", "csv"}));
  c.bind = r.get<std::string>("natnet.bind", c.bind);
  c.port = r.get<int>("natnet.port", c.port);
  if (c.port < 0 || c.port > 65535)
    throw ConfigError(path + ": key 'natnet.port': value '" + std::to_string(c.port) +
                      "' must be in 0..65535");
  c.multicast_group = r.get<std::string>("natnet.multicast_group", c.multicast_group);
  c.multicast_interface = r.get<std::string>("natnet.multicast_interface", c.multicast_interface);
  const std::string version = r.get<std::string>("natnet.version", "auto");
  if (version != "auto") {
    const auto v = hw::mocap::parse_natnet_version(version);
    if (!v)
      throw ConfigError(path + ": key 'natnet.version': value '" + version +
                        "' is not auto or a version (3.1, 4.1, ...)");
    if (auto s = hw::mocap::check_natnet_version(*v); !s.ok())
      throw ConfigError(path + ": key 'natnet.version': " + s.message());
    c.natnet_version = v;
  }
  c.server_address = r.get<std::string>("natnet.server_address", c.server_address);
  c.command_port = r.get<int>("natnet.command_port", c.command_port);
  if (c.command_port < 1 || c.command_port > 65535)
    throw ConfigError(path + ": key 'natnet.command_port': value '" +
                      std::to_string(c.command_port) + "' must be in 1..65535");
  c.keepalive_period_s =
      r.get<double>("natnet.keepalive_period_s", c.keepalive_period_s, util::in_range(0.05, 5.0));
  c.pen_rigid_body_id = r.get<int>("natnet.pen_rigid_body_id", c.pen_rigid_body_id);
  c.pen_rigid_body_name = r.get<std::string>("natnet.pen_rigid_body_name", c.pen_rigid_body_name);
  if (!c.pen_rigid_body_name.empty() && c.server_address.empty())
    throw ConfigError(path +
                      ": key 'natnet.pen_rigid_body_name' needs natnet.server_address (names "
                      "come from Motive's model definitions)");
  c.pen_tip_offset_m = vec3(r, "natnet.pen_tip_offset_m", c.pen_tip_offset_m);
  c.csv_path = resolve(path, r.get<std::string>("csv.path", c.csv_path));
  c.csv_speed = r.get<double>("csv.speed", c.csv_speed);
  c.csv_loop = r.get<bool>("csv.loop", c.csv_loop);
  c.wait_for_reader_s =
      r.get<double>("csv.wait_for_reader_s", c.wait_for_reader_s, util::non_negative());

  const bool has_tq = r.has("transform.translation_m") || r.has("transform.rotation_wxyz");
  const bool has_matrix = r.has("transform.matrix");
  const std::string points =
      resolve(path, r.get<std::string>("transform.calibration_points_file", ""));
  if (int(has_tq) + int(has_matrix) + int(!points.empty()) > 1)
    throw ConfigError(path +
                      ": transform: give only one of translation_m/rotation_wxyz, matrix, "
                      "calibration_points_file");
  if (has_tq) {
    c.mocap_to_task = rigid_from_translation_quaternion(
        r.get<std::vector<double>>("transform.translation_m", {0, 0, 0}),
        r.get<std::vector<double>>("transform.rotation_wxyz", {1, 0, 0, 0}), path + ": transform");
    c.transform_description = "translation + quaternion";
  } else if (has_matrix) {
    c.mocap_to_task =
        rigid_from_matrix(r.get<std::vector<double>>("transform.matrix", {}), path + ": transform");
    c.transform_description = "4x4 matrix";
  } else if (!points.empty()) {
    // The screen calibration of experiment/tasks: refused fits throw CalibrationError.
    const tasks::Calibration cal = tasks::fit_calibration(tasks::load_calibration_points(points));
    c.mocap_to_task = cal.mocap_to_screen;
    std::ostringstream d;
    d << "calibration " << points << " (" << cal.points << " points, RMS "
      << cal.rms_residual_m * 1e3 << " mm, max " << cal.max_residual_m * 1e3 << " mm)";
    c.transform_description = d.str();
  }
  c.heartbeat_period_s =
      r.get<double>("heartbeat_period_s", c.heartbeat_period_s, util::in_range(0.01, 10.0));
  c.log_level = r.get<std::string>("log_level", c.log_level);
  return c;
}

}  // namespace ceac::mocap
