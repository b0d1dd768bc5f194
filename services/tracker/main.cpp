// ceac-tracker: tracker ingestion. Poses in (UDP rows from the lab's tracker PC, a CSV recording,
// or simulated trunk motion) -> validated -> trunk flexion -> DDS (pose + trunk angle).
// Bad input is counted by kind and dropped; nothing invalid is published as valid.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <mutex>
#include <optional>

#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "kinematics/trunk_angle.hpp"
#include "tracker/calibration_store.hpp"
#include "tracker/pose.hpp"
#include "tracker/sources.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/guarded_main.hpp"
#include "util/inbound_queue.hpp"
#include "util/logging.hpp"
#include "util/signals.hpp"

namespace ceac {
namespace {

struct TrackerConfig {
  std::string source_id = "vive-back";  ///< key of the published samples
  std::string source = "udp";           ///< udp | csv | sim
  hw::UdpOptions udp;                   ///< bind (0.0.0.0 on the Pi), port, allowed senders
  std::string csv_path;                 ///< recording for source csv
  double csv_speed = 1.0;               ///< replay speed factor (<= 0: as fast as possible)
  bool csv_loop = false;                ///< replay forever (needs csv_speed > 0)
  hw::SimProfile sim;                   ///< simulated trunk motion
  kinematics::WorldAxes axes;           ///< tracking universe axes
  hw::PoseValidatorConfig validation;   ///< jump limits, quaternion tolerance
  bool exit_at_end = true;              ///< csv: exit when the recording ends
  /// Where the calibration is kept across restarts; "none" = not kept. Default for udp: the
  /// state dir's tracker-<source_id>.calibration; for csv and sim (nobody wears them): none.
  std::optional<std::string> calibration_file;
  /// Without a stored calibration: "wait" (valid = false until `ceac calibrate`) or
  /// "first_pose" (calibrate on the first pose, as a simulation or a replay needs). Default:
  /// wait for udp, first_pose for csv and sim.
  std::optional<std::string> calibration_on_missing;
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
  r.reject_unknown(
      "", {"source_id", "source", "udp", "csv", "sim", "axes", "validation", "calibration"});
  // A mistyped key in a section must not silently keep its default either.
  r.reject_unknown("udp", {"bind", "port", "allowed_senders", "max_rows_per_datagram",
                           "max_rows_per_poll", "sender_release_s"});
  r.reject_unknown("calibration", {"file", "on_missing"});
  r.reject_unknown("csv", {"path", "speed", "loop"});
  r.reject_unknown("sim", {"profile", "rate_hz", "sway_deg", "sway_hz", "start_s", "amplitude_deg",
                           "ramp_deg_s", "period_s", "noise_deg"});
  r.reject_unknown("axes", {"up", "forward", "tracker_forward"});
  r.reject_unknown("validation",
                   {"max_jump_m", "max_jump_deg", "max_rate_deg_s", "quaternion_norm_tolerance",
                    "relocalisation_holdoff_s", "max_time_gap_s", "max_age_s", "clock_drift_ppm",
                    "rebase_silence_s", "max_early_s"});
  c.source_id = r.get<std::string>("source_id", c.source_id);
  c.source = r.get<std::string>("source", c.source, util::one_of({"udp", "csv", "sim"}));
  c.udp.bind_address = r.get<std::string>("udp.bind", c.udp.bind_address);
  c.udp.port = r.get<int>("udp.port", c.udp.port);
  if (c.udp.port < 1 || c.udp.port > 65535)
    throw util::ConfigError(path + ": key 'udp.port': value '" + std::to_string(c.udp.port) +
                            "' must be in 1..65535");
  c.udp.allowed_senders =
      r.get<std::vector<std::string>>("udp.allowed_senders", c.udp.allowed_senders);
  if (auto f = hw::SenderFilter::parse(c.udp.allowed_senders); !f)
    throw util::ConfigError(path + ": key 'udp.allowed_senders': " + f.status().message());
  c.udp.max_rows_per_datagram = static_cast<int>(r.get<double>(
      "udp.max_rows_per_datagram", c.udp.max_rows_per_datagram, util::in_range(1, 10000)));
  c.udp.max_rows_per_poll = static_cast<int>(
      r.get<double>("udp.max_rows_per_poll", c.udp.max_rows_per_poll, util::in_range(1, 100000)));
  c.udp.sender_release_s =
      r.get<double>("udp.sender_release_s", c.udp.sender_release_s, util::in_range(0.05, 3600));
  if (r.has("calibration.file")) c.calibration_file = r.get<std::string>("calibration.file", "");
  if (r.has("calibration.on_missing"))
    c.calibration_on_missing =
        r.get<std::string>("calibration.on_missing", "wait", util::one_of({"wait", "first_pose"}));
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
  // Here, not in the estimator: its error names neither the file nor the key.
  if (auto problem = kinematics::check_axes(c.axes))
    throw util::ConfigError(path + ": key 'axes." + problem->field + "': " + problem->message);
  c.validation.max_jump_m =
      r.get<double>("validation.max_jump_m", c.validation.max_jump_m, util::positive());
  c.validation.max_jump_deg =
      r.get<double>("validation.max_jump_deg", c.validation.max_jump_deg, util::positive());
  c.validation.max_rate_deg_s = r.get<double>("validation.max_rate_deg_s",
                                              c.validation.max_rate_deg_s, util::in_range(0, 1e5));
  c.validation.relocalisation_holdoff_s =
      r.get<double>("validation.relocalisation_holdoff_s", c.validation.relocalisation_holdoff_s,
                    util::in_range(0, 5));
  c.validation.max_time_gap_s =
      r.get<double>("validation.max_time_gap_s", c.validation.max_time_gap_s, util::positive());
  c.validation.max_age_s =
      r.get<double>("validation.max_age_s", c.validation.max_age_s, util::in_range(0, 10));
  c.validation.clock_drift_ppm = r.get<double>(
      "validation.clock_drift_ppm", c.validation.clock_drift_ppm, util::in_range(0, 1e5));
  c.validation.rebase_silence_s = r.get<double>(
      "validation.rebase_silence_s", c.validation.rebase_silence_s, util::in_range(0, 60));
  c.validation.max_early_s =
      r.get<double>("validation.max_early_s", c.validation.max_early_s, util::in_range(0, 1));
  c.validation.quaternion_norm_tolerance =
      r.get<double>("validation.quaternion_norm_tolerance", c.validation.quaternion_norm_tolerance,
                    util::in_range(0, 0.5));
  return c;
}

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// The calibration as a restart must see it: taken on a pose, stored, or absent (valid = false
/// until a `calibrate` request). Never a silent new zero on a restart.
class Calibration {
 public:
  Calibration(const TrackerConfig& cfg, kinematics::TrunkAngleEstimator& estimator,
              const std::shared_ptr<spdlog::logger>& log)
      : cfg_(cfg), estimator_(estimator), log_(log) {
    const bool udp = cfg.source == "udp";
    path_ = cfg.calibration_file.value_or(udp ? hw::default_calibration_file(cfg.source_id) : "");
    if (path_ == "none") path_.clear();
    first_pose_ = cfg.calibration_on_missing.value_or(udp ? "wait" : "first_pose") == "first_pose";
    if (path_.empty()) {
      log_->log(udp ? spdlog::level::warn : spdlog::level::info,
                "calibration not kept across restarts (calibration.file none or no state dir)");
      return;
    }
    auto loaded = hw::load_calibration(path_);
    if (!loaded) {
      // A file that was there but cannot be used: a calibration existed, so calibrating on the
      // first pose now would be exactly the silent new zero this file is for.
      log_->error("stored calibration unusable ({}): trunk angle invalid until `ceac calibrate`",
                  loaded.status().message());
      first_pose_ = false;
      return;
    }
    if (!*loaded) {
      log_->info("no stored calibration in {}: {}", path_,
                 first_pose_ ? "calibrating on the first pose"
                             : "trunk angle invalid until `ceac calibrate`");
      return;
    }
    const hw::StoredCalibration& c = **loaded;
    if (c.source_id != cfg.source_id || c.up != arr(cfg.axes.up) ||
        c.forward != arr(cfg.axes.forward)) {
      log_->error(
          "stored calibration {} in {} is for source '{}' / other axes: trunk angle invalid "
          "until `ceac calibrate`",
          c.calibration_id, path_, c.source_id);
      first_pose_ = false;
      last_id_ = c.calibration_id;
      return;
    }
    estimator_.calibrate(
        Eigen::Quaterniond(c.q_wxyz[0], c.q_wxyz[1], c.q_wxyz[2], c.q_wxyz[3]).normalized());
    id_ = last_id_ = c.calibration_id;
    log_->info("using the stored calibration {} from {} (taken {} s ago)", id_, path_,
               (util::wall_ns() - c.taken_wall_ns) / 1'000'000'000);
  }

  /// A `calibrate` request: taken on the next accepted pose within 1 s.
  void request(uint64_t request_id, int64_t now_mono_ns) {
    pending_request_ = request_id;
    pending_until_ns_ = now_mono_ns + 1'000'000'000;
  }

  /// Before each accepted pose: calibrates on it if asked to (or on the first pose if allowed).
  void on_pose(const hw::PoseSample& p, const Eigen::Quaterniond& q, int64_t now_mono_ns) {
    if (pending_request_ && now_mono_ns > pending_until_ns_) {
      log_->warn("calibrate request {} expired: no valid pose within 1 s", *pending_request_);
      pending_request_.reset();
    }
    const bool first = !estimator_.calibrated() && first_pose_ && id_ == 0;
    if (!pending_request_ && !first) return;
    estimator_.calibrate(q);
    id_ = last_id_ = hw::next_calibration_id(last_id_, util::wall_ns());
    ++calibrations_;
    const uint64_t request_id = pending_request_.value_or(0);
    pending_request_.reset();
    log_->info("calibrated on the current posture (calibration {}, request {})", id_, request_id);
    if (path_.empty()) return;
    hw::StoredCalibration c;
    c.calibration_id = id_;
    c.source_id = cfg_.source_id;
    c.q_wxyz = {q.w(), q.x(), q.y(), q.z()};
    c.position_m = p.position_m;
    c.device_time_s = p.device_time_s;
    c.taken_wall_ns = util::wall_ns();
    c.up = arr(cfg_.axes.up);
    c.forward = arr(cfg_.axes.forward);
    c.request_id = request_id;
    if (auto st = hw::save_calibration(path_, c); !st.ok()) {
      ++save_errors_;
      log_->error("calibration {} not stored ({}): a restart will not have it", id_, st.message());
    }
  }

  bool calibrated() const { return estimator_.calibrated() && id_ != 0; }
  uint32_t id() const { return id_; }
  uint64_t calibrations() const { return calibrations_; }
  uint64_t save_errors() const { return save_errors_; }

 private:
  const TrackerConfig& cfg_;
  kinematics::TrunkAngleEstimator& estimator_;
  std::shared_ptr<spdlog::logger> log_;
  std::string path_;
  bool first_pose_ = true;
  uint32_t id_ = 0;       // the calibration in use (0: none)
  uint32_t last_id_ = 0;  // the highest id seen, for the next one
  std::optional<uint64_t> pending_request_;
  int64_t pending_until_ns_ = 0;
  uint64_t calibrations_ = 0, save_errors_ = 0;
};

int run(int argc, char** argv) {
  CLI::App app{
      "ceac-tracker: trunk tracker ingestion (UDP / CSV / simulated) -> trunk angle on DDS"};
  std::string config_path, source, csv, profile, calibration_file;
  int port = -1;
  double speed = -1, max_age_s = -1;
  bool sim = false, first_pose = false;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (deploy/tracker.yaml)");
  app.add_flag("--sim", sim, "Simulated trunk motion (same as --source sim)");
  app.add_option("--source", source, "udp | csv | sim")
      ->check(CLI::IsMember({"udp", "csv", "sim"}));
  app.add_option("--port", port, "UDP port")->check(CLI::Range(1, 65535));
  app.add_option("--csv", csv, "Recording to replay (implies --source csv)");
  app.add_option("--speed", speed, "CSV replay speed factor (<= 0: as fast as possible)")
      ->check(util::finite_number());
  app.add_option("--profile", profile, "Sim profile: still | step | ramp | sine");
  app.add_option("--calibration-file", calibration_file,
                 "Where the calibration is kept across restarts (none: not kept); overrides "
                 "calibration.file");
  app.add_flag("--calibrate-on-first-pose", first_pose,
               "Without a stored calibration, calibrate on the first pose (simulations, tests) "
               "instead of waiting for `ceac calibrate`");
  app.add_option("--max-age", max_age_s,
                 "Rows older than S s (device time against arrival) are refused; 0 = no age "
                 "check (senders whose time stamps are not a clock); overrides "
                 "validation.max_age_s")
      ->check(util::finite_in(0.0, 10.0));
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
  if (port >= 0) cfg.udp.port = port;
  if (app.count("--speed") > 0) cfg.csv_speed = speed;
  if (!profile.empty()) cfg.sim.kind = profile;
  if (!calibration_file.empty()) cfg.calibration_file = calibration_file;
  if (first_pose) cfg.calibration_on_missing = "first_pose";
  if (app.count("--max-age") > 0) cfg.validation.max_age_s = max_age_s;
  // Rows' ages only mean something for a live link: a recording replays at its own pace and the
  // simulation makes its rows when it runs.
  if (cfg.source != "udp") cfg.validation.max_age_s = 0.0;
  const dds::ParticipantOptions dds_options = service.participant("ceac-tracker");

  std::unique_ptr<hw::PoseSource> input;
  if (cfg.source == "udp") {
    input = hw::make_udp_source(cfg.udp);
    const bool loopback_bind = cfg.udp.bind_address.rfind("127.", 0) == 0;
    if (!loopback_bind && hw::SenderFilter::parse(cfg.udp.allowed_senders)->loopback_only())
      log->warn(
          "bound to {} but udp.allowed_senders is loopback only: add the tracker PC's "
          "address, or every datagram is refused (rejected_sender)",
          cfg.udp.bind_address);
  } else if (cfg.source == "csv") {
    if (cfg.csv_path.empty()) throw util::ConfigError("source csv needs csv.path or --csv FILE");
    input = hw::make_csv_source(cfg.csv_path, cfg.csv_speed, cfg.csv_loop);
  } else {
    input = hw::make_sim_source(cfg.sim);
  }
  kinematics::TrunkAngleEstimator estimator(cfg.axes);
  Calibration calibration(cfg, estimator, log);
  hw::PoseValidator validator(cfg.validation);

  dds::Participant participant(dds_options);
  dds::Writer<dds::TrackerPoseTopic> pose_out(participant);
  dds::Writer<dds::TrunkAngleTopic> angle_out(participant);
  dds::HealthReporter health(participant, "ceac-tracker");
  util::Doorbell command_bell;
  util::InboundQueue<msg::TrackerCommand> command_queue(16, &command_bell);
  dds::Reader<dds::TrackerCommandTopic> commands(
      participant,
      [&](const msg::TrackerCommand& c, const dds::fdds::SampleInfo&) { command_queue.push(c); });

  util::install_stop_handlers();
  log->info("reading {} (domain {}), source id '{}'", input->describe(), dds_options.domain_id,
            cfg.source_id);
  // Not OK before the first pose: an absent tracker must not look healthy.
  health.set_status(msg::SERVICE_DEGRADED, "waiting for poses from " + input->describe());

  uint64_t counts[hw::kRejectionKinds] = {};
  uint64_t received = 0, published = 0, uncalibrated = 0;
  util::LoopStats loop_stats(cfg.source == "sim" ? 1.0 / cfg.sim.rate_hz : 0.0);
  int64_t last_health_ns = 0, last_pose_mono = 0, last_reject_log_ns = 0;
  dds::InputHealth input_health(health, "receiving poses", "no valid pose for 0.5 s");
  std::vector<hw::SourceEvent> events;
  std::vector<msg::TrackerCommand> requests;
  auto report = [&] {
    health.set_counter("received", received);
    health.set_counter("published", published);
    for (int k = 0; k < hw::kRejectionKinds; ++k)
      health.set_counter(hw::to_string(static_cast<hw::Rejection>(k)), counts[k]);
    health.set_counter("calibrations", calibration.calibrations());
    health.set_counter("calibration_id", calibration.id());
    health.set_counter("calibration_save_errors", calibration.save_errors());
    health.set_counter("published_uncalibrated", uncalibrated);
  };

  while (!util::stop_requested()) {
    events.clear();
    const bool more = input->poll(20, events);
    const int64_t now_mono = util::monotonic_ns();
    requests.clear();
    command_queue.drain(requests);
    for (const auto& c : requests) {
      if (c.action() == "calibrate") {
        log->info("calibrate request {}", c.request_id());
        calibration.request(c.request_id(), now_mono);
      } else {
        log->warn("unknown tracker command '{}' (request {})", c.action(), c.request_id());
      }
    }
    for (auto& e : events) {
      ++received;
      if (!e.pose) {
        ++counts[static_cast<int>(e.kind)];
        if (now_mono - last_reject_log_ns > 1'000'000'000) {  // at most one a second
          last_reject_log_ns = now_mono;
          // A second sender is a set-up fault the operator must see; the rest is the link's noise.
          log->log(
              e.kind == hw::Rejection::kOtherSender ? spdlog::level::warn : spdlog::level::debug,
              "refused ({}): {}", hw::to_string(e.kind), e.pose.status().message());
        }
        continue;
      }
      if (!e.new_sender.empty()) {
        log->warn("the followed UDP sender went silent: following {}", e.new_sender);
        validator.forget_clock();
      }
      hw::PoseSample& p = *e.pose;
      if (auto why = validator.check(p, util::monotonic_ns())) {
        ++counts[static_cast<int>(*why)];
        if (*why == hw::Rejection::kStale && now_mono - last_reject_log_ns > 1'000'000'000) {
          last_reject_log_ns = now_mono;
          log->warn("row {} is {:.0f} ms old (max {:.0f} ms): not published", p.index,
                    validator.last_age_s() * 1e3, cfg.validation.max_age_s * 1e3);
        }
        continue;
      }
      loop_stats.tick(now_mono);
      last_pose_mono = now_mono;
      const Eigen::Quaterniond q(p.q_wxyz[0], p.q_wxyz[1], p.q_wxyz[2], p.q_wxyz[3]);
      calibration.on_pose(p, q, now_mono);
      const auto phi = calibration.calibrated() ? estimator.flexion_deg(q) : std::nullopt;
      if (!calibration.calibrated()) ++uncalibrated;

      // The control path first: the trunk angle goes out before the pose (for the task and
      // the logger), so the pose's write never delays the elbow.
      msg::TrunkAngle angle;
      angle.source_id(cfg.source_id);
      angle.sequence_number(p.index);
      angle.sample_time_ns(p.arrival_ns);
      angle.device_time_s(p.device_time_s);
      angle.valid(p.tracking_valid && phi.has_value());
      angle.phi_deg(phi.value_or(0.0));
      angle.calibration_id(calibration.id());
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
    if (!calibration.calibrated() && last_pose_mono != 0)
      health.set_status(msg::SERVICE_DEGRADED, "not calibrated: run `ceac calibrate`");
    else
      input_health.update(last_pose_mono, now_mono);
    if (now_mono - last_health_ns > 200'000'000) {
      last_health_ns = now_mono;
      report();
      health.set_loop(loop_stats.snapshot());
    }
  }
  report();
  log->info("stopping: {} inputs, {} published", received, published);
  return 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-tracker", ceac::run, argc, argv);
}
