// ceac-sim: the simulated participant in real time (docs/simulation.md, "Real time over DDS").
// The model of experiment/sim (the same SimulatedParticipant as `ceac simulate`) is stepped at a
// fixed rate on the wall clock; it feeds the real services unchanged:
//   tracker rows (index,time,x,y,z,qw,qx,qy,qz) over UDP to 127.0.0.1:P -> ceac-tracker --source
//   udp MocapFrame (pen tip, trunk / shoulder / elbow) on ceac/mocap/frame -> ceac-task, the logger
//   ElbowState (flexion_deg) from ceac-controller --sim -> the prosthesis' elbow (closing the loop)
//   TaskCommand load + TaskState on ceac/task/* -> which trial to perform, when, which target
//   SessionEvent trial_load / trial_start (detail.arm) on ceac/session/events -> which arm performs
//   the trial
// and publishes its heartbeat (ceac-sim) with counters.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <iostream>
#include <optional>
#include <random>
#include <thread>
#include <variant>
#include <vector>

#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "sim/arms.hpp"
#include "sim/live.hpp"
#include "sim/offline.hpp"
#include "task_msg.hpp"
#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"
#include "tasks/session.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/inbound_queue.hpp"
#include "util/logging.hpp"
#include "util/loop_stats.hpp"
#include "util/signals.hpp"

namespace ceac {
namespace {

struct SimServiceConfig {
  uint64_t seed = 1;                    ///< the participant's seed (model noise, belief errors)
  double stature_m = 1.80;              ///< stature (m), 1.70-1.96 in the paper
  std::string arm = "prosthesis";       ///< natural | prosthesis
  std::string mode = "ceac";            ///< the law the user was trained with: ceac | ccc
  control::Parameters law;              ///< the law parameters the user believes (paper defaults)
  double physics_rate_hz = 200.0;       ///< model steps per second (offline default dt = 5 ms)
  int tracker_port = 5005;              ///< UDP port of ceac-tracker on 127.0.0.1
  double tracker_rate_hz = 90.0;        ///< tracker rows per second (VIVE: 90 Hz)
  double tracker_noise_deg = 0.05;      ///< tracker orientation noise about the flexion axis (deg)
  double mocap_rate_hz = 60.0;          ///< MocapFrames per second (OptiTrack in the paper: 60 Hz)
  std::string mocap_source_id = "sim";  ///< MocapFrame.source_id
  double elbow_stale_s = 0.2;           ///< ElbowState older than this is not used (s)
  double return_s = 1.5;                ///< return to rest after a trial (s)
  std::string paths_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/paths";      ///< as ceac-task
  std::string layouts_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/layouts";  ///< as ceac-task
  double heartbeat_period_s = 0.5;  ///< heartbeat period (s)
  double max_catch_up_s = 0.1;      ///< further behind than this, steps are skipped, not caught up
};

SimServiceConfig load(const std::string& path) {
  SimServiceConfig c;
  if (path.empty()) return c;
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown("", {"seed", "stature_m", "arm", "mode", "law", "physics", "tracker", "mocap",
                        "elbow", "return_s", "paths_dir", "layouts_dir", "heartbeat_period_s"});
  if (r.has("law")) r.reject_unknown("law", {"deadzone_deg", "cutoff_hz", "gain_per_s"});
  if (r.has("physics")) r.reject_unknown("physics", {"rate_hz", "max_catch_up_s"});
  if (r.has("tracker")) r.reject_unknown("tracker", {"port", "rate_hz", "noise_deg"});
  if (r.has("mocap")) r.reject_unknown("mocap", {"rate_hz", "source_id"});
  if (r.has("elbow")) r.reject_unknown("elbow", {"stale_s"});
  const int64_t seed = r.get<int64_t>("seed", static_cast<int64_t>(c.seed));
  if (seed < 0)  // it was read as 2^64 + seed without a word
    throw util::ConfigError(path + ": key 'seed': value " + std::to_string(seed) + " must be >= 0");
  c.seed = static_cast<uint64_t>(seed);
  c.stature_m = r.get<double>("stature_m", c.stature_m, util::in_range(1.4, 2.2));
  c.arm = r.get<std::string>("arm", c.arm, util::one_of({"natural", "prosthesis"}));
  c.mode = r.get<std::string>("mode", c.mode, util::one_of({"ceac", "ccc"}));
  c.law.deadzone_deg = r.get<double>("law.deadzone_deg", c.law.deadzone_deg);
  c.law.cutoff_hz = r.get<double>("law.cutoff_hz", c.law.cutoff_hz);
  c.law.gain_per_s = r.get<double>("law.gain_per_s", c.law.gain_per_s);
  if (auto e = control::validate(c.law)) throw util::ConfigError(path + ": law: " + *e);
  c.physics_rate_hz = r.get<double>("physics.rate_hz", c.physics_rate_hz, util::in_range(20, 2000));
  c.max_catch_up_s =
      r.get<double>("physics.max_catch_up_s", c.max_catch_up_s, util::in_range(0.001, 5));
  c.tracker_port = r.get<int>("tracker.port", c.tracker_port);
  c.tracker_rate_hz = r.get<double>("tracker.rate_hz", c.tracker_rate_hz, util::in_range(1, 1000));
  c.tracker_noise_deg =
      r.get<double>("tracker.noise_deg", c.tracker_noise_deg, util::non_negative());
  c.mocap_rate_hz = r.get<double>("mocap.rate_hz", c.mocap_rate_hz, util::in_range(1, 1000));
  c.mocap_source_id = r.get<std::string>("mocap.source_id", c.mocap_source_id);
  c.elbow_stale_s = r.get<double>("elbow.stale_s", c.elbow_stale_s, util::in_range(0.005, 5));
  c.return_s = r.get<double>("return_s", c.return_s, util::in_range(0.05, 30));
  c.paths_dir = r.get<std::string>("paths_dir", c.paths_dir);
  c.layouts_dir = r.get<std::string>("layouts_dir", c.layouts_dir);
  c.heartbeat_period_s =
      r.get<double>("heartbeat_period_s", c.heartbeat_period_s, util::in_range(0.05, 10));
  return c;
}

/// The trial's file, read with the task server's own reader and name resolution.
sim::TrialLoader make_loader(const SimServiceConfig& cfg) {
  return [cfg](const sim::TaskLoad& load) {
    sim::LoadedTrial trial;
    if (load.task == "drawing") {
      const auto speed = sim::parse_speed(load.speed);
      if (!speed)
        throw std::runtime_error("speed '" + load.speed + "' is not SLOW, MEDIUM or FAST");
      const tasks::Path path =
          tasks::load_path(tasks::TaskSession::resolve(cfg.paths_dir, load.path));
      trial.spec = sim::drawing_trial(path.points, *speed);
    } else if (load.task == "reaching") {
      const tasks::Layout layout =
          tasks::load_layout(tasks::TaskSession::resolve(cfg.layouts_dir, load.path));
      std::vector<Eigen::Vector3d> centres;
      for (const auto& t : layout.targets) {
        centres.push_back(t.centre_m());
        trial.target_ids.push_back(t.id);
      }
      trial.spec = sim::reaching_trial(centres);
    } else {
      throw std::runtime_error("task '" + load.task + "' is not drawing or reaching");
    }
    return trial;
  };
}

/// Tracker rows to 127.0.0.1:port, one datagram per row (the lab reader's format).
class TrackerLink {
 public:
  explicit TrackerLink(int port) {
    if (port <= 0 || port > 65535)
      throw std::invalid_argument("tracker port " + std::to_string(port) + " is not 1..65535");
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd_ < 0) throw std::runtime_error("cannot open a UDP socket");
    addr_.sin_family = AF_INET;
    addr_.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &addr_.sin_addr);
  }
  ~TrackerLink() { close(fd_); }
  bool send(uint64_t index, double time_s, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    char row[256];
    const int n = std::snprintf(row, sizeof row, "%llu,%.6f,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f\n",
                                static_cast<unsigned long long>(index), time_s, p.x(), p.y(), p.z(),
                                q.w(), q.x(), q.y(), q.z());
    return sendto(fd_, row, static_cast<size_t>(n), 0, reinterpret_cast<const sockaddr*>(&addr_),
                  sizeof addr_) == n;
  }

 private:
  int fd_ = -1;
  sockaddr_in addr_{};
};

/// What the DDS threads hand to the loop, in arrival order.
using Inbound = std::variant<sim::TaskLoad, sim::TaskStateView, sim::ArmRequest>;

/// The latest ElbowState, and when it arrived (monotonic).
struct ElbowSample {
  sim::ElbowFeedback feedback;
  int64_t arrival_mono_ns = 0;
};

int run(int argc, char** argv) {
  CLI::App app{"ceac-sim: the simulated participant in real time (tracker UDP + mocap on DDS)"};
  std::string config_path, arm;
  int port = 0;
  int64_t seed = 0;
  double stature = 0, duration_s = 0;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (services/sim/sim.yaml)");
  // Given means used: with -1 as "not given", --seed -1, --tracker-port -1 or --stature -3 were
  // silently replaced by the config's values.
  CLI::Option* seed_opt =
      app.add_option("--seed", seed, "Participant seed (same seed, same participant as offline)")
          ->check(util::seed_check());
  CLI::Option* stature_opt = app.add_option("--stature", stature, "Stature (m)");
  app.add_option("--arm", arm, "natural | prosthesis")
      ->check(CLI::IsMember({"natural", "prosthesis"}));
  CLI::Option* port_opt =
      app.add_option("--tracker-port", port, "UDP port of ceac-tracker on 127.0.0.1")
          ->check(CLI::Range(1, 65535));
  util::add_duration_option(app, duration_s);
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  auto log = util::setup_logging("ceac-sim", {service.level_or("info"), service.log_file});
  SimServiceConfig cfg = load(config_path);
  if (*seed_opt) cfg.seed = static_cast<uint64_t>(seed);
  if (*stature_opt) cfg.stature_m = stature;
  if (!arm.empty()) cfg.arm = arm;
  if (*port_opt) cfg.tracker_port = port;
  const dds::ParticipantOptions dds_options = service.participant("ceac-sim");

  sim::LiveOptions live_options;
  live_options.return_s = cfg.return_s;
  sim::ParticipantConfig pc;
  pc.stature_m = cfg.stature_m;
  pc.seed = cfg.seed;
  pc.law = *control::parse_mode(cfg.mode);
  pc.law_params = cfg.law;
  sim::ArmSwitcher arms(pc, live_options, make_loader(cfg), cfg.arm == "prosthesis");
  TrackerLink tracker(cfg.tracker_port);

  dds::Participant participant(dds_options);
  dds::Writer<dds::MocapFrameTopic> mocap_out(participant);
  dds::HealthReporter health(participant, "ceac-sim", cfg.heartbeat_period_s);
  // The loop is paced by its own clock (physics, tracker, mocap): the queues need no doorbell.
  util::InboundQueue<Inbound> inbound(1024);
  util::InboundQueue<ElbowSample> elbow_in_queue(64);
  std::atomic<uint64_t> session_events{0};
  dds::Reader<dds::TaskCommandTopic> command_in(
      participant, [&](const msg::TaskCommand& c, const dds::fdds::SampleInfo&) {
        if (!contracts::is(c.action(), contracts::TaskAction::kLoad))
          return;  // start / abort: the task server's state says it
        inbound.push(sim::TaskLoad{c.trial_id(), c.task(), c.path(), c.speed()});
      });
  dds::Reader<dds::TaskStateTopic> state_in(
      participant, [&](const msg::TaskState& s, const dds::fdds::SampleInfo&) {
        inbound.push(sim::TaskStateView{
            s.trial_id(), tasks::from_msg(s.phase()), static_cast<int>(s.active_target()),
            contracts::parse_task_event(s.event()).value_or(contracts::TaskEvent::kNone)});
      });
  // Always subscribed: the arm may switch to the prosthesis at any trial of a session.
  dds::Reader<dds::ElbowStateTopic> elbow_in(
      participant, [&](const msg::ElbowState& e, const dds::fdds::SampleInfo&) {
        elbow_in_queue.push(
            {{e.flexion_deg(), e.extension_velocity_deg_s(), !e.fault()}, util::monotonic_ns()});
      });
  dds::Reader<dds::SessionEventTopic> events_in(
      participant, [&](const msg::SessionEvent& e, const dds::fdds::SampleInfo&) {
        ++session_events;
        if (const auto arm_is_prosthesis = sim::arm_of_event(e.kind(), e.detail()))
          inbound.push(sim::ArmRequest{e.trial_id(), *arm_is_prosthesis});
      });

  util::install_stop_handlers();
  log->info(
      "{} arm (user trained with {}), stature {} m, seed {}, tracker rows to 127.0.0.1:{} at "
      "{} Hz, mocap at {} Hz, model at {} Hz, domain {}",
      cfg.arm, cfg.mode, cfg.stature_m, cfg.seed, cfg.tracker_port, cfg.tracker_rate_hz,
      cfg.mocap_rate_hz, cfg.physics_rate_hz, dds_options.domain_id);
  health.set_status(msg::SERVICE_OK, "rest");

  const double dt_s = 1.0 / cfg.physics_rate_hz;
  const int64_t dt_ns = util::s_to_ns(dt_s);
  const int64_t tracker_ns = util::s_to_ns(1.0 / cfg.tracker_rate_hz);
  const int64_t mocap_ns = util::s_to_ns(1.0 / cfg.mocap_rate_hz);
  const int64_t catch_up_ns = util::s_to_ns(cfg.max_catch_up_s);
  const int64_t stale_ns = util::s_to_ns(cfg.elbow_stale_s);
  std::mt19937_64 rng(cfg.seed ^ 0x9e3779b97f4a7c15ull);  // tracker noise, as offline
  std::normal_distribution<double> normal(0.0, 1.0);
  util::LoopStats loop_stats(dt_s);

  const int64_t t0 = util::monotonic_ns();
  int64_t next_step = t0, next_row = t0, next_frame = t0, last_health = 0;
  uint64_t steps = 0, skipped = 0, rows = 0, row_failures = 0, frames = 0, stale_steps = 0;
  sim::LiveOutput out = arms.step(dt_s, {});
  std::string last_detail;
  std::vector<Inbound> batch;
  batch.reserve(inbound.capacity());
  std::vector<ElbowSample> elbow_batch;
  elbow_batch.reserve(elbow_in_queue.capacity());
  std::optional<ElbowSample> last_elbow;

  while (!util::stop_requested()) {
    int64_t now = util::monotonic_ns();
    if (duration_s > 0 && util::ns_to_s(now - t0) >= duration_s) break;
    elbow_batch.clear();
    elbow_in_queue.drain(elbow_batch);
    if (!elbow_batch.empty()) last_elbow = elbow_batch.back();
    sim::ElbowFeedback elbow;
    if (last_elbow && now - last_elbow->arrival_mono_ns <= stale_ns) elbow = last_elbow->feedback;
    batch.clear();
    inbound.drain(batch);
    for (const Inbound& in : batch) {
      if (const auto* c = std::get_if<sim::TaskLoad>(&in))
        arms.on_command(*c);
      else if (const auto* s = std::get_if<sim::TaskStateView>(&in))
        arms.on_state(*s);
      else
        arms.on_arm(std::get<sim::ArmRequest>(in));
    }
    if (arms.update(dt_s))
      log->info("arm: {} for trial {} (session event)",
                arms.prosthesis() ? "prosthesis" : "natural", arms.switched_for());
    for (const auto& e : arms.take_errors()) log->error("cannot perform trial: {}", e);

    // Physics on a fixed grid; behind by more than max_catch_up_s, the grid is moved (counted).
    if (now - next_step > catch_up_ns) {
      skipped += static_cast<uint64_t>((now - next_step) / dt_ns);
      next_step = now;
    }
    if (next_step <= now) loop_stats.tick(now);
    while (next_step <= now) {
      if (arms.prosthesis() && !elbow.valid) ++stale_steps;
      out = arms.step(dt_s, elbow);
      ++steps;
      next_step += dt_ns;
    }
    if (next_row <= now) {
      const Eigen::Quaterniond noisy =
          Eigen::AngleAxisd(sim::rad(cfg.tracker_noise_deg * normal(rng)),
                            Eigen::Vector3d::UnitX()) *
          out.tracker_to_world;
      if (!tracker.send(++rows, util::ns_to_s(now - t0), out.tracker_position_m,
                        noisy.normalized()))
        ++row_failures;
      next_row += tracker_ns;
      if (now - next_row > catch_up_ns) next_row = now + tracker_ns;
    }
    if (next_frame <= now) {
      msg::MocapFrame f;
      f.source_id(cfg.mocap_source_id);
      f.frame(++frames);
      f.sample_time_ns(util::wall_ns());
      f.pen_m({out.pen_m.x(), out.pen_m.y(), out.pen_m.z()});
      f.pen_valid(true);
      f.trunk_deg(out.trunk_deg);
      f.shoulder_deg(out.shoulder_deg);
      f.elbow_deg(out.elbow_deg);
      f.publish_time_ns(util::wall_ns());
      mocap_out.write(f);
      next_frame += mocap_ns;
      if (now - next_frame > catch_up_ns) next_frame = now + mocap_ns;
    }

    if (now - last_health > util::s_to_ns(0.25)) {
      last_health = now;
      const sim::FollowerCounters fc = arms.counters();  // summed over both arms
      health.set_counter("physics_steps", steps);
      health.set_counter("physics_skipped_steps", skipped);
      health.set_counter("tracker_rows", rows);
      health.set_counter("tracker_send_failures", row_failures);
      health.set_counter("mocap_frames", frames);
      health.set_counter("elbow_states", elbow_in_queue.pushed());
      health.set_counter("elbow_stale_steps", stale_steps);
      health.set_counter("task_commands", fc.commands);
      health.set_counter("task_states", fc.states);
      health.set_counter("trials_loaded", fc.trials_loaded);
      health.set_counter("trials_started", fc.trials_started);
      health.set_counter("trials_ended", fc.trials_ended);
      health.set_counter("load_errors", fc.load_errors);
      health.set_counter("session_events", session_events.load());
      health.set_counter("arm_switches", arms.arm_switches());
      health.set_counter("arm_prosthesis", arms.prosthesis() ? 1 : 0);
      health.set_loop(loop_stats.snapshot());
      std::string detail = arms.detail();
      const bool degraded = arms.prosthesis() && !elbow.valid;
      if (degraded) detail.insert(0, "no ElbowState from ceac-controller (elbow held); ");
      if (detail != last_detail) {
        health.set_status(degraded ? msg::SERVICE_DEGRADED : msg::SERVICE_OK, detail);
        log->info("{}", detail);
        last_detail = detail;
      }
    }
    now = util::monotonic_ns();
    const int64_t wake = std::min({next_step, next_row, next_frame});
    if (wake > now) std::this_thread::sleep_for(std::chrono::nanoseconds(wake - now));
  }
  log->info("stopping: {} model steps ({} skipped), {} tracker rows, {} mocap frames", steps,
            skipped, rows, frames);
  return 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  try {
    return ceac::run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "ceac-sim: error: " << e.what() << "\n";
    return 1;
  }
}
