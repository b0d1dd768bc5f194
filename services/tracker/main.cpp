// ceac-tracker: tracker ingestion. Poses in (UDP rows from the lab's tracker PC, a CSV recording,
// or simulated trunk motion) -> validated -> trunk flexion -> DDS (pose + trunk angle).
// Bad input is counted by kind and dropped; nothing invalid is published as valid.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <mutex>

#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "kinematics/trunk_angle.hpp"
#include "tracker/pose.hpp"
#include "tracker/sources.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/guarded_main.hpp"
#include "util/logging.hpp"
#include "util/signals.hpp"

namespace ceac {
namespace {

struct TrackerConfig {
  std::string source_id = "vive-back";  ///< key of the published samples
  std::string source = "udp";           ///< udp | csv | sim
  std::string udp_bind = "127.0.0.1";   ///< address to bind (0.0.0.0 on the Pi to hear the lab PC)
  int udp_port = 5005;                  ///< UDP port of the tracker PC's stream
  std::string csv_path;                 ///< recording for source csv
  double csv_speed = 1.0;               ///< replay speed factor (<= 0: as fast as possible)
  bool csv_loop = false;                ///< replay forever
  hw::SimProfile sim;                   ///< simulated trunk motion
  kinematics::WorldAxes axes;           ///< tracking universe axes
  hw::PoseValidatorConfig validation;   ///< jump limits, quaternion tolerance
  bool exit_at_end = true;              ///< csv: exit when the recording ends
};

Eigen::Vector3d vec3(const util::ConfigReader& r, const std::string& key,
                     const Eigen::Vector3d& d) {
  if (!r.has(key)) return d;
  auto v = r.get<std::vector<double>>(key, {});
  if (v.size() != 3) throw util::ConfigError(r.source() + ": key '" + key + "' must be [x, y, z]");
  return {v[0], v[1], v[2]};
}

TrackerConfig load(const std::string& path) {
  TrackerConfig c;
  if (path.empty()) return c;
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown("", {"source_id", "source", "udp", "csv", "sim", "axes", "validation"});
  // A mistyped key in a section must not silently keep its default either.
  r.reject_unknown("udp", {"bind", "port"});
  r.reject_unknown("csv", {"path", "speed", "loop"});
  r.reject_unknown("sim", {"profile", "rate_hz", "sway_deg", "sway_hz", "start_s", "amplitude_deg",
                           "ramp_deg_s", "period_s", "noise_deg"});
  r.reject_unknown("axes", {"up", "forward", "tracker_forward"});
  r.reject_unknown("validation", {"max_jump_m", "max_jump_deg", "quaternion_norm_tolerance",
                                  "relocalisation_holdoff_s", "max_time_gap_s"});
  c.source_id = r.get<std::string>("source_id", c.source_id);
  c.source = r.get<std::string>("source", c.source, util::one_of({"udp", "csv", "sim"}));
  c.udp_bind = r.get<std::string>("udp.bind", c.udp_bind);
  c.udp_port = r.get<int>("udp.port", c.udp_port);
  if (c.udp_port < 1 || c.udp_port > 65535)
    throw util::ConfigError(path + ": key 'udp.port': value '" + std::to_string(c.udp_port) +
                            "' must be in 1..65535");
  c.csv_path = r.get<std::string>("csv.path", c.csv_path);
  c.csv_speed = r.get<double>("csv.speed", c.csv_speed);
  c.csv_loop = r.get<bool>("csv.loop", c.csv_loop);
  c.sim.kind = r.get<std::string>("sim.profile", c.sim.kind,
                                  util::one_of({"still", "step", "ramp", "sine"}));
  c.sim.rate_hz = r.get<double>("sim.rate_hz", c.sim.rate_hz, util::in_range(1, 10000));
  c.sim.sway_deg = r.get<double>("sim.sway_deg", c.sim.sway_deg, util::non_negative());
  c.sim.sway_hz = r.get<double>("sim.sway_hz", c.sim.sway_hz, util::non_negative());
  c.sim.start_s = r.get<double>("sim.start_s", c.sim.start_s, util::non_negative());
  c.sim.amplitude_deg = r.get<double>("sim.amplitude_deg", c.sim.amplitude_deg);
  c.sim.ramp_deg_s = r.get<double>("sim.ramp_deg_s", c.sim.ramp_deg_s);
  c.sim.period_s = r.get<double>("sim.period_s", c.sim.period_s, util::non_negative());
  c.sim.noise_deg = r.get<double>("sim.noise_deg", c.sim.noise_deg, util::non_negative());
  c.axes.up = vec3(r, "axes.up", c.axes.up);
  // "auto": forward is where the tracker's tracker_forward axis points at calibration.
  c.axes.forward_from_tracker = r.has("axes.forward") && r.node("axes.forward").IsScalar() &&
                                r.get<std::string>("axes.forward", "") == "auto";
  if (!c.axes.forward_from_tracker) c.axes.forward = vec3(r, "axes.forward", c.axes.forward);
  c.axes.tracker_forward = vec3(r, "axes.tracker_forward", c.axes.tracker_forward);
  c.validation.max_jump_m =
      r.get<double>("validation.max_jump_m", c.validation.max_jump_m, util::positive());
  c.validation.max_jump_deg =
      r.get<double>("validation.max_jump_deg", c.validation.max_jump_deg, util::positive());
  c.validation.relocalisation_holdoff_s =
      r.get<double>("validation.relocalisation_holdoff_s", c.validation.relocalisation_holdoff_s,
                    util::in_range(0, 5));
  c.validation.max_time_gap_s =
      r.get<double>("validation.max_time_gap_s", c.validation.max_time_gap_s, util::positive());
  c.validation.quaternion_norm_tolerance =
      r.get<double>("validation.quaternion_norm_tolerance", c.validation.quaternion_norm_tolerance,
                    util::in_range(0, 0.5));
  return c;
}

int run(int argc, char** argv) {
  CLI::App app{
      "ceac-tracker: trunk tracker ingestion (UDP / CSV / simulated) -> trunk angle on DDS"};
  std::string config_path, source, csv, profile;
  int port = -1;
  double speed = -1;
  bool sim = false;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (deploy/tracker.yaml)");
  app.add_flag("--sim", sim, "Simulated trunk motion (same as --source sim)");
  app.add_option("--source", source, "udp | csv | sim")
      ->check(CLI::IsMember({"udp", "csv", "sim"}));
  app.add_option("--port", port, "UDP port")->check(CLI::Range(1, 65535));
  app.add_option("--csv", csv, "Recording to replay (implies --source csv)");
  app.add_option("--speed", speed, "CSV replay speed factor (<= 0: as fast as possible)");
  app.add_option("--profile", profile, "Sim profile: still | step | ramp | sine");
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  auto log = util::setup_logging("ceac-tracker", {service.level_or("info"), service.log_file});
  TrackerConfig cfg = load(config_path);
  if (sim) cfg.source = "sim";
  if (!csv.empty()) {
    cfg.source = "csv";
    cfg.csv_path = csv;
  }
  if (!source.empty()) cfg.source = source;
  if (port >= 0) cfg.udp_port = port;
  if (speed >= 0 || speed < -0.5) cfg.csv_speed = speed;
  if (!profile.empty()) cfg.sim.kind = profile;
  const dds::ParticipantOptions dds_options = service.participant("ceac-tracker");

  std::unique_ptr<hw::PoseSource> input;
  if (cfg.source == "udp") {
    input = hw::make_udp_source(cfg.udp_bind, cfg.udp_port);
  } else if (cfg.source == "csv") {
    if (cfg.csv_path.empty()) throw util::ConfigError("source csv needs csv.path or --csv FILE");
    input = hw::make_csv_source(cfg.csv_path, cfg.csv_speed, cfg.csv_loop);
  } else {
    input = hw::make_sim_source(cfg.sim);
  }
  kinematics::TrunkAngleEstimator estimator(cfg.axes);
  hw::PoseValidator validator(cfg.validation);

  dds::Participant participant(dds_options);
  dds::Writer<dds::TrackerPoseTopic> pose_out(participant);
  dds::Writer<dds::TrunkAngleTopic> angle_out(participant);
  dds::HealthReporter health(participant, "ceac-tracker");
  std::atomic<bool> calibrate_request{false};
  dds::Reader<dds::TrackerCommandTopic> commands(
      participant, [&](const msg::TrackerCommand& c, const dds::fdds::SampleInfo&) {
        if (c.action() == "calibrate") calibrate_request = true;
      });

  util::install_stop_handlers();
  log->info("reading {} (domain {}), source id '{}'", input->describe(), dds_options.domain_id,
            cfg.source_id);
  // Not OK before the first pose: an absent tracker must not look healthy.
  health.set_status(msg::SERVICE_DEGRADED, "waiting for poses from " + input->describe());

  uint64_t counts[hw::kRejectionKinds] = {};
  uint64_t received = 0, published = 0;
  uint32_t calibration_id = 0;
  util::LoopStats loop_stats(cfg.source == "sim" ? 1.0 / cfg.sim.rate_hz : 0.0);
  int64_t last_health_ns = 0, last_pose_mono = 0;
  dds::InputHealth input_health(health, "receiving poses", "no valid pose for 0.5 s");
  std::vector<hw::SourceEvent> events;

  while (!util::stop_requested()) {
    events.clear();
    const bool more = input->poll(20, events);
    const int64_t now_mono = util::monotonic_ns();
    for (auto& e : events) {
      ++received;
      if (!e.pose) {
        ++counts[static_cast<int>(hw::Rejection::kUnparsable)];
        continue;
      }
      hw::PoseSample& p = *e.pose;
      if (auto why = validator.check(p)) {
        ++counts[static_cast<int>(*why)];
        continue;
      }
      loop_stats.tick(now_mono);
      last_pose_mono = now_mono;
      const Eigen::Quaterniond q(p.q_wxyz[0], p.q_wxyz[1], p.q_wxyz[2], p.q_wxyz[3]);
      if (!estimator.calibrated() || calibrate_request.exchange(false)) {
        estimator.calibrate(q);
        ++calibration_id;
        log->info("calibrated on the current posture (calibration {})", calibration_id);
      }
      const auto phi = estimator.flexion_deg(q);

      // The control path first: the trunk angle goes out before the pose (for the task and
      // the logger), so the pose's write never delays the elbow.
      msg::TrunkAngle angle;
      angle.source_id(cfg.source_id);
      angle.sequence_number(p.index);
      angle.sample_time_ns(p.arrival_ns);
      angle.device_time_s(p.device_time_s);
      angle.valid(p.tracking_valid && phi.has_value());
      angle.phi_deg(phi.value_or(0.0));
      angle.calibration_id(calibration_id);
      angle.publish_time_ns(util::wall_ns());
      if (angle_out.write(angle)) ++published;

      msg::TrackerPose pose;
      pose.source_id(cfg.source_id);
      pose.sequence_number(p.index);
      pose.sample_time_ns(p.arrival_ns);
      pose.device_time_s(p.device_time_s);
      pose.position_m({p.position_m[0], p.position_m[1], p.position_m[2]});
      pose.orientation({p.q_wxyz[0], p.q_wxyz[1], p.q_wxyz[2], p.q_wxyz[3]});
      pose.valid(p.tracking_valid);
      pose.publish_time_ns(util::wall_ns());
      pose_out.write(pose);
    }
    if (!more) {
      log->info("end of input {}", input->describe());
      break;
    }
    // Loop health: a source that went quiet is reported (the controller stops on its deadline).
    input_health.update(last_pose_mono, now_mono);
    if (now_mono - last_health_ns > 200'000'000) {
      last_health_ns = now_mono;
      health.set_counter("received", received);
      health.set_counter("published", published);
      for (int k = 0; k < hw::kRejectionKinds; ++k)
        health.set_counter(hw::to_string(static_cast<hw::Rejection>(k)), counts[k]);
      health.set_counter("calibrations", calibration_id);
      health.set_loop(loop_stats.snapshot());
    }
  }
  health.set_counter("received", received);
  health.set_counter("published", published);
  for (int k = 0; k < hw::kRejectionKinds; ++k)
    health.set_counter(hw::to_string(static_cast<hw::Rejection>(k)), counts[k]);
  log->info("stopping: {} inputs, {} published", received, published);
  return 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-tracker", ceac::run, argc, argv);
}
