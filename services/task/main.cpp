// ceac-task: the drawing / reaching task server. Pen-tip frames in (ceac/mocap/frame), commands
// from the protocol runner (ceac/task/command: load, start, abort), the participant's screen out
// (an SDL2 window with vsync, or headless), recorded in either mode as PNG snapshots and a
// constant-rate MJPG video per trial with its frame times, written off the render thread; the task
// state on ceac/task/state, a heartbeat on ceac/health/heartbeat.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <vector>

#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "task_config.hpp"
#include "task_msg.hpp"
#include "tasks/calibration.hpp"
#include "tasks/recorder.hpp"
#include "tasks/render.hpp"
#include "tasks/sdl_window.hpp"
#include "tasks/session.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/guarded_main.hpp"
#include "util/inbound_queue.hpp"
#include "util/logging.hpp"
#include "util/loop_stats.hpp"
#include "util/signals.hpp"
#include "util/source_lock.hpp"

namespace ceac {
namespace {

using contracts::TaskEvent;

msg::TaskState to_msg(const tasks::Status& s) {
  msg::TaskState m;
  m.request_id(s.request_id);
  m.time_ns(util::wall_ns());
  m.trial_id(s.trial_id);
  m.task(s.task);
  m.phase(tasks::to_msg(s.phase));
  m.elapsed_s(s.elapsed_s);
  m.in_zone(s.in_zone);
  m.distance_to_path_m(s.distance_to_path_m);
  m.pen_down(s.pen_down);
  m.active_target(s.active_target);
  m.dwell_remaining_s(s.dwell_remaining_s);
  m.event(contracts::to_string(s.event));
  return m;
}

/// Sample-in -> frame-out latencies (ms), summarised as percentiles.
class Latency {
 public:
  void add(double ms) {
    if (values_.size() < 200000) values_.push_back(ms);
  }
  size_t size() const { return values_.size(); }
  double percentile(double q) const {
    if (values_.empty()) return 0.0;
    std::vector<double> v = values_;
    const size_t k = std::min(
        v.size() - 1, static_cast<size_t>(std::lround(q * static_cast<double>(v.size() - 1))));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
  }
  std::string json() const {
    char buffer[256];
    std::snprintf(buffer, sizeof buffer,
                  "{\"count\": %zu, \"p50\": %.3f, \"p95\": %.3f, \"p99\": %.3f, \"max\": %.3f}",
                  values_.size(), percentile(0.5), percentile(0.95), percentile(0.99),
                  percentile(1.0));
    return buffer;
  }

 private:
  std::vector<double> values_;
};

struct QueuedFrame {
  msg::MocapFrame frame;
  int64_t received_mono_ns;
};

int run(int argc, char** argv) {
  CLI::App app{
      "ceac-task: drawing / reaching task server (mocap frames in, screen + task state out)"};
  std::string config_path, output_dir, latency_report, calibrate_dir;
  bool headless = false, fullscreen = false, windowed = false;
  double duration_s = 0.0;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (deploy/task.yaml)");
  app.add_flag("--headless", headless, "No window (the record is still written to --output)");
  app.add_option("--output", output_dir,
                 "Folder for each trial's video, frame times and snapshots (both modes)");
  app.add_flag("--fullscreen", fullscreen, "Full-screen window on the lab display");
  app.add_flag("--window", windowed, "Normal (not full-screen) window");
  app.add_option("--latency-report", latency_report,
                 "Write the pen-to-feedback latency summary (JSON) to this file at exit");
  util::add_duration_option(app, duration_s);
  app.add_option("--calibrate", calibrate_dir,
                 "Calibration mode: show the rulers and known points, take a held pen on each, "
                 "fit, and write screen_calibration.json / _points.csv into this session folder");
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  task::TaskServiceConfig cfg =
      config_path.empty() ? task::default_config() : task::load_config(config_path);
  if (headless) cfg.headless = true;
  if (fullscreen || windowed) {
    cfg.headless = false;
    cfg.fullscreen = fullscreen;
  }
  if (!output_dir.empty()) cfg.output_dir = output_dir;
  cfg.log_level = service.level_or(cfg.log_level);
  const dds::ParticipantOptions dds_options = service.participant("ceac-task");
  auto log = util::setup_logging("ceac-task", {cfg.log_level, service.log_file});
  if (cfg.headless && cfg.output_dir.empty())
    throw util::ConfigError("headless mode needs --output DIR (or output.dir in the config)");

  std::optional<tasks::Calibration> calibration;
  if (!cfg.calibration_points.empty() && calibrate_dir.empty()) {
    calibration = tasks::fit_calibration(tasks::load_calibration_points(cfg.calibration_points),
                                         cfg.calibration);
    log->info("screen calibration: {} points, RMS residual {:.2f} mm (max {:.2f} mm)",
              calibration->points, calibration->rms_residual_m * 1e3,
              calibration->max_residual_m * 1e3);
  }

  tasks::TaskSession session(cfg.session);
  tasks::Renderer renderer(cfg.display);
  std::unique_ptr<tasks::FrameRecorder> recorder;
  std::unique_ptr<tasks::SdlWindow> window_out;
  if (!cfg.output_dir.empty() && (cfg.video || cfg.snapshots)) {
    tasks::RecorderConfig rc;
    rc.fps = cfg.video_fps;
    rc.scale = cfg.video_scale;
    rc.video = cfg.video;
    recorder = std::make_unique<tasks::FrameRecorder>(cfg.output_dir, rc);
  }
  if (!cfg.headless) {
    tasks::SdlWindowConfig wc;
    wc.fullscreen = cfg.fullscreen;
    wc.vsync = cfg.vsync;
    wc.display_index = cfg.display_index;
    window_out = std::make_unique<tasks::SdlWindow>(
        cv::Size(cfg.display.width_px, cfg.display.height_px), wc);
    log->info("SDL window: video driver {}, renderer {}, vsync {}", window_out->driver(),
              window_out->renderer(), window_out->vsync() ? "on" : "off");
  }

  dds::Participant participant(dds_options);
  dds::Writer<dds::TaskStateTopic> state_out(participant);
  dds::HealthReporter health(participant, "ceac-task", cfg.heartbeat_period_s);
  {
    // What the participant saw, in every beat (contracts::task_heartbeat): the session's record.
    namespace hb = contracts::task_heartbeat;
    health.set_counter(hb::kDisplayWidthPx, static_cast<uint64_t>(cfg.display.width_px));
    health.set_counter(hb::kDisplayHeightPx, static_cast<uint64_t>(cfg.display.height_px));
    health.set_counter(hb::kDisplayPxPerKm,
                       static_cast<uint64_t>(std::llround(cfg.display.px_per_m * 1e3)));
    health.set_counter(hb::kDisplayHeadless, cfg.headless ? 1 : 0);
    health.set_counter(hb::kDisplayFullscreen, !cfg.headless && cfg.fullscreen ? 1 : 0);
    health.set_counter(hb::kDisplayVsync, window_out && window_out->vsync() ? 1 : 0);
    health.set_counter(hb::kCalibrationPoints, calibration ? calibration->points : 0);
    health.set_counter(
        hb::kCalibrationRmsNm,
        calibration ? static_cast<uint64_t>(std::llround(calibration->rms_residual_m * 1e9)) : 0);
    health.set_counter(
        hb::kCalibrationMaxNm,
        calibration ? static_cast<uint64_t>(std::llround(calibration->max_residual_m * 1e9)) : 0);
  }

  constexpr size_t kMaxQueued = 256;  // ~4 s at 60 Hz: a stalled renderer must not grow memory
  util::Doorbell bell;
  util::InboundQueue<QueuedFrame> frames(kMaxQueued, &bell);  // a flood drops the oldest
  util::InboundQueue<msg::TaskCommand> commands(kMaxQueued, &bell);
  // One source drives the task: interleaved frames of two would reset the dwell on every frame.
  std::mutex source_mutex;                       // the lock is the frame callback's state
  util::SourceLock source(cfg.mocap_source_id);  // guarded by `source_mutex`
  std::atomic<uint64_t> foreign_frames{0};
  dds::Reader<dds::MocapFrameTopic> frame_in(
      participant, [&](const msg::MocapFrame& f, const dds::fdds::SampleInfo&) {
        const int64_t now = util::monotonic_ns();
        {
          std::lock_guard<std::mutex> lock(source_mutex);
          const bool accepted = util::SourceLock::accepted(source.check(f.source_id()));
          foreign_frames.store(source.foreign(), std::memory_order_relaxed);
          if (!accepted) return;
        }
        frames.push({f, now});
      });
  dds::Reader<dds::TaskCommandTopic> command_in(
      participant,
      [&](const msg::TaskCommand& c, const dds::fdds::SampleInfo&) { commands.push(c); });

  util::install_stop_handlers();
  log->info("domain {}, {} output{}, paths {}, layouts {}", dds_options.domain_id,
            cfg.headless ? "headless" : (cfg.fullscreen ? "full-screen" : "window"),
            cfg.headless ? " to " + cfg.output_dir : "", cfg.session.paths_dir,
            cfg.session.layouts_dir);
  health.set_status(msg::SERVICE_OK, "idle");

  Latency receive_to_frame, receive_to_presented, publish_to_frame;
  util::LoopStats loop_stats(0.0);
  uint64_t n_frames_in = 0, n_invalid = 0, n_commands = 0, n_rejected = 0, n_states = 0,
           n_rendered = 0;
  const int64_t start_mono = util::monotonic_ns();
  int64_t last_frame_mono = start_mono, last_health_ns = 0;
  std::string video_trial;
  bool dirty = true, full_upload = true;

  auto publish = [&](const tasks::Status& s) {
    if (state_out.write(to_msg(s))) ++n_states;
  };
  auto snapshot = [&](const std::string& name) {
    if (!recorder || !cfg.snapshots) return;
    renderer.render(session);
    // The worker writes its copy of the frame: no copy of the frame here.
    recorder->snapshot(session.status().trial_id + "_" + name, renderer.take_delta());
    // That render's changes are not in the next one's list: the window uploads all of it.
    dirty = true;
    full_upload = true;
  };
  auto on_event = [&](const tasks::Status& s, int acquired_count) {
    if (s.event == TaskEvent::kNone) return;
    if (s.event == TaskEvent::kRejected) {
      ++n_rejected;
      log->warn("command rejected: {}", s.error);
      return;
    }
    log->info("trial {} ({}): {}{}", s.trial_id, s.task, contracts::to_string(s.event),
              s.event == TaskEvent::kFinished ? fmt::format(" after {:.3f} s", s.elapsed_s) : "");
    if (s.event == TaskEvent::kLoaded && recorder) {
      if (!video_trial.empty()) recorder->end_trial(util::monotonic_ns());
      recorder->begin_trial(s.trial_id, {cfg.display.width_px, cfg.display.height_px});
      video_trial = s.trial_id;
    }
    if (s.event == TaskEvent::kTargetAcquired)
      snapshot("target_" + std::to_string(acquired_count));
    else
      snapshot(contracts::to_string(s.event));
    if ((s.event == TaskEvent::kFinished || s.event == TaskEvent::kAborted) && recorder) {
      recorder->end_trial(util::monotonic_ns());
      video_trial.clear();
    }
    health.publish_now();
  };
  // Calibration mode: raw pen in, the calibration screen out, the record written at the end.
  std::optional<tasks::CalibrationProcedure> procedure;
  std::optional<tasks::Calibration> running_fit;  // shows the pen once 4 points are in
  if (!calibrate_dir.empty()) {
    procedure.emplace();
    log->info("calibration mode: {} points; record to {}/{}", procedure->config().targets_m.size(),
              calibrate_dir, tasks::kCalibrationRecordFile);
  }
  int calibration_exit = 0;
  int acquired = 0;
  std::vector<QueuedFrame> batch;
  batch.reserve(frames.capacity());
  std::vector<msg::TaskCommand> batch_commands;
  batch_commands.reserve(commands.capacity());

  while (!util::stop_requested()) {
    batch.clear();
    batch_commands.clear();
    if (frames.size() == 0 && commands.size() == 0) bell.wait_for(std::chrono::milliseconds(50));
    // Commands first, as before: a load and the frames that follow it in the same batch.
    commands.drain(batch_commands);
    frames.drain(batch);
    const int64_t now_mono = util::monotonic_ns();
    if (duration_s > 0 && util::ns_to_s(now_mono - start_mono) >= duration_s) break;

    if (procedure) {
      std::optional<Eigen::Vector3d> last_raw;
      for (const auto& q : batch) {
        ++n_frames_in;
        last_frame_mono = q.received_mono_ns;
        const Eigen::Vector3d raw(q.frame.pen_m()[0], q.frame.pen_m()[1], q.frame.pen_m()[2]);
        if (q.frame.pen_valid() && raw.allFinite()) last_raw = raw;
        if (procedure->update(q.frame.sample_time_ns(), raw, q.frame.pen_valid())) {
          const auto& pt = procedure->points().back();
          log->info(
              "calibration point P{} at screen ({:.3f}, {:.3f}) m: mocap ({:.4f}, {:.4f}, "
              "{:.4f}) m",
              procedure->points().size(), pt.screen_m.x(), pt.screen_m.y(), pt.mocap_m.x(),
              pt.mocap_m.y(), pt.mocap_m.z());
          try {
            running_fit = tasks::fit_calibration(procedure->points(), cfg.calibration);
          } catch (const tasks::CalibrationError&) {
            running_fit.reset();
          }
        }
      }
      tasks::CalibrationView view;
      view.targets_m = procedure->config().targets_m;
      view.active = procedure->active();
      view.hold_progress = procedure->hold_progress();
      view.instruction = procedure->instruction();
      if (running_fit && last_raw) view.pen_m = running_fit->apply(*last_raw).head<2>();
      const cv::Mat& image = renderer.render_calibration(view);
      if (window_out)
        window_out->present(
            image, renderer.full_frame_changed() ? std::vector<cv::Rect>{} : renderer.changed());
      if (procedure->complete()) {
        const std::string file =
            tasks::write_calibration_record(calibrate_dir, procedure->points(), cfg.calibration);
        try {
          const tasks::Calibration fit =
              tasks::fit_calibration(procedure->points(), cfg.calibration);
          log->info("calibration accepted: RMS residual {:.2f} mm (max {:.2f} mm); {}",
                    fit.rms_residual_m * 1e3, fit.max_residual_m * 1e3, file);
        } catch (const tasks::CalibrationError& e) {
          log->error("{}; recorded in {}", e.what(), file);
          calibration_exit = 2;
        }
        break;
      }
      continue;
    }

    for (const auto& c : batch_commands) {
      ++n_commands;
      tasks::Command cmd{c.request_id(), c.action(), c.trial_id(),     c.task(),
                         c.path(),       c.speed(),  c.zone_feedback()};
      if (contracts::is(cmd.action, contracts::TaskAction::kLoad)) acquired = 0;
      const tasks::Status s = session.handle(cmd, util::wall_ns());
      publish(s);
      on_event(s, acquired);
      dirty = true;
    }

    std::optional<QueuedFrame> newest;
    for (const auto& q : batch) {
      ++n_frames_in;
      last_frame_mono = q.received_mono_ns;
      tasks::PenSample sample;
      sample.t_ns = q.frame.sample_time_ns();
      sample.valid = q.frame.pen_valid();
      sample.pen_m = {q.frame.pen_m()[0], q.frame.pen_m()[1], q.frame.pen_m()[2]};
      if (!sample.pen_m.allFinite()) sample.valid = false;
      if (!sample.valid) ++n_invalid;
      if (calibration && sample.valid) sample.pen_m = calibration->apply(sample.pen_m);
      const auto statuses = session.update(sample);
      for (const auto& s : statuses) {
        if (s.event == TaskEvent::kTargetAcquired) ++acquired;
        if (s.event != TaskEvent::kNone) {
          publish(s);
          on_event(s, acquired);
        }
      }
      newest = q;
    }
    if (newest) {
      // One regular state per batch (the event states went out above).
      if (session.phase() != tasks::Phase::kIdle) publish(session.status());
      dirty = true;
    }

    if (dirty) {
      loop_stats.tick(now_mono);
      const cv::Mat& image = renderer.render(session);
      const int64_t ready_ns = util::monotonic_ns();
      int64_t shown_ns = ready_ns;
      if (window_out) {
        const bool full = full_upload || renderer.full_frame_changed();
        if (!window_out->present(image, full ? std::vector<cv::Rect>{} : renderer.changed()))
          log->warn("SDL present: {}", window_out->error());
        full_upload = false;
        shown_ns = util::monotonic_ns();  // after the flip (with vsync)
        if (window_out->poll_quit())
          log->info("window close / ESC on the task window (ignored: stop with SIGINT)");
      }
      // The record gets what changed in the frame (the changed rectangles, copied) with the time
      // it was shown; between trials too, so that the worker's copy of the screen stays exact.
      if (recorder) recorder->frame(renderer.take_delta(), shown_ns);
      ++n_rendered;
      dirty = false;
      if (newest) {
        receive_to_frame.add((ready_ns - newest->received_mono_ns) * 1e-6);
        receive_to_presented.add((shown_ns - newest->received_mono_ns) * 1e-6);
        if (newest->frame.publish_time_ns() > 0)
          publish_to_frame.add((util::wall_ns() - newest->frame.publish_time_ns()) * 1e-6);
      }
    }

    const int64_t now_ns = util::monotonic_ns();
    if (now_ns - last_health_ns > util::s_to_ns(0.25)) {
      last_health_ns = now_ns;
      const bool live =
          session.phase() == tasks::Phase::kWaiting || session.phase() == tasks::Phase::kRunning;
      const double silent_s = util::ns_to_s(now_ns - last_frame_mono);
      if (live && silent_s > cfg.mocap_stale_s)
        health.set_status(msg::SERVICE_DEGRADED,
                          fmt::format("no mocap frame for {:.1f} s during a trial", silent_s));
      else
        health.set_status(msg::SERVICE_OK,
                          std::string("phase ") + tasks::phase_name(session.phase()));
      health.set_counter("mocap_frames", n_frames_in);
      health.set_counter("mocap_invalid", n_invalid);
      health.set_counter("mocap_dropped", frames.dropped());
      health.set_counter("mocap_foreign", foreign_frames.load(std::memory_order_relaxed));
      health.set_counter("commands", n_commands);
      health.set_counter("commands_rejected", n_rejected);
      health.set_counter("states_published", n_states);
      health.set_counter("frames_rendered", n_rendered);
      health.set_counter("latency_p50_us",
                         static_cast<uint64_t>(receive_to_frame.percentile(0.5) * 1e3));
      health.set_counter("latency_p99_us",
                         static_cast<uint64_t>(receive_to_frame.percentile(0.99) * 1e3));
      health.set_loop(loop_stats.snapshot());
    }
  }

  if (recorder && !video_trial.empty()) recorder->end_trial(util::monotonic_ns());
  tasks::RecorderStats rs;
  if (recorder) {
    recorder->flush();
    rs = recorder->stats();
  }
  log->info(
      "stopping: {} frames in, {} rendered, {} states out; latency sample->frame p50 {:.2f} ms, "
      "p99 {:.2f} ms; record: {} shown, {} video frames, {} not encoded",
      n_frames_in, n_rendered, n_states, receive_to_frame.percentile(0.5),
      receive_to_frame.percentile(0.99), rs.shown, rs.video_frames, rs.not_encoded);
  if (!latency_report.empty()) {
    std::ofstream out(latency_report);
    if (!out) throw std::runtime_error("cannot write the latency report '" + latency_report + "'");
    out << "{\"mode\": \"" << (cfg.headless ? "headless" : "window")
        << "\", \"width_px\": " << cfg.display.width_px
        << ", \"height_px\": " << cfg.display.height_px
        << ", \"video\": " << (recorder && cfg.video ? "true" : "false")
        << ", \"vsync\": " << (window_out && window_out->vsync() ? "true" : "false")
        << ",\n \"receive_to_frame_ms\": " << receive_to_frame.json()
        << ",\n \"receive_to_presented_ms\": " << receive_to_presented.json()
        << ",\n \"publish_to_frame_ms\": " << publish_to_frame.json()
        << ",\n \"record\": {\"shown\": " << rs.shown << ", \"video_frames\": " << rs.video_frames
        << ", \"repeated\": " << rs.repeated << ", \"replaced\": " << rs.replaced
        << ", \"not_encoded\": " << rs.not_encoded << ", \"snapshots\": " << rs.snapshots
        << ", \"errors\": " << rs.errors << "}}\n";
    // A full disk: the measurement would be lost without a word (exit 0, an empty file).
    out.close();
    if (!out) throw std::runtime_error("cannot write the latency report '" + latency_report + "'");
  }
  if (procedure && !procedure->complete()) {
    log->warn("calibration stopped after {} of {} points; nothing written",
              procedure->points().size(), procedure->config().targets_m.size());
    return 2;
  }
  return calibration_exit;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-task", ceac::run, argc, argv);
}
