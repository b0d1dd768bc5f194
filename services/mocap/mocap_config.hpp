#pragma once
// ceac-mocap configuration (deploy/mocap.yaml): YAML -> struct, every error naming key and value.
#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "mocap/natnet.hpp"

namespace ceac::mocap {

struct MocapConfig {
  std::string source_id = "optitrack";  ///< MocapFrame.source_id (the DDS key)
  std::string source = "natnet";        ///< natnet | csv
  // NatNet (Motive's data stream).
  std::string bind = "127.0.0.1";         ///< local address; 0.0.0.0 (or the group) in the lab
  int port = hw::mocap::kNatNetDataPort;  ///< Motive's data port
  std::string multicast_group;            ///< e.g. 239.255.42.99; empty = unicast
  std::string multicast_interface = "0.0.0.0";  ///< local interface that joins the group
  /// Bitstream version ("auto": from the server's reply to NAT_CONNECT, else from the layout).
  std::optional<hw::mocap::NatNetVersion> natnet_version;
  /// Motive PC for the NAT_CONNECT handshake (unicast needs it); empty = listen only.
  std::string server_address;
  int command_port = hw::mocap::kNatNetCommandPort;  ///< Motive's command port
  double keepalive_period_s = 1.0;                   ///< unicast NAT_KEEPALIVE period
  int pen_rigid_body_id = 1;                         ///< Motive streaming id of the pen rigid body
  std::string pen_rigid_body_name;                   ///< or its Motive name (needs server_address)
  Eigen::Vector3d pen_tip_offset_m{0, 0, 0};         ///< pen tip in the pen body frame (m)
  // CSV replay.
  std::string csv_path;            ///< recording (hw/mocap CsvReplaySource columns)
  double csv_speed = 1.0;          ///< replay speed factor (<= 0: as fast as possible)
  bool csv_loop = false;           ///< replay forever
  double wait_for_reader_s = 5.0;  ///< csv: wait this long for a subscriber before replaying
  // Mocap frame -> task frame.
  Eigen::Isometry3d mocap_to_task = Eigen::Isometry3d::Identity();
  std::string transform_description = "identity";  ///< for the start-up log
  double heartbeat_period_s = 0.5;                 ///< heartbeat rate
  std::string log_level = "info";                  ///< spdlog level
};

/// Loads the YAML file (empty path = defaults). Relative paths are relative to the file. Throws
/// util::ConfigError (or tasks::CalibrationError for a refused calibration fit).
MocapConfig load_mocap_config(const std::string& path);

/// A rigid transform from translation [x,y,z] (m) and quaternion [w,x,y,z] (normalised; a norm
/// far from 1 is refused as a likely typo), or from a row-major 4x4 matrix that must be rigid.
/// Throws util::ConfigError naming `what`.
Eigen::Isometry3d rigid_from_translation_quaternion(const std::vector<double>& t,
                                                    const std::vector<double>& q_wxyz,
                                                    const std::string& what);
Eigen::Isometry3d rigid_from_matrix(const std::vector<double>& m16, const std::string& what);

}  // namespace ceac::mocap
