// bench_render: the participant's screen at 1920 x 1080, receive -> frame-ready and -> presented
// (through SDL2 with --present), for the first and the last second of
//   - a 60 s SLOW drawing trial on the large path: the incremental renderer without and with the
//     recorder, and the old renderer (the whole trace redrawn every frame, kept here as it was);
//   - a reaching round (nine targets, approach and 2 s dwell each, ~23 s): the incremental frame
//     without and with the recorder, and the full redraw (Renderer::set_full_redraw);
//   with the recorder three ways: given the renderer's changed rectangles (ScreenDelta) with its
//   worker at SCHED_IDLE (the service's), the same with the worker at normal priority, and the
//   whole frame copied with the worker at normal priority (the recorder before, the baseline);
//   - a blank frame, uploaded whole: the floor of a present on this machine.
// Baselines are measured in the same run; the ratios (last / first second, baseline / new) are in
// the JSON on stdout, and a Markdown table of them goes to stderr.
//
//   build/tests/bench_render [--seconds 60] [--present] [--no-realtime] > bench.json
//
// With the recorder the frames are paced in real time (its encoder runs on its own thread at the
// display's rate); without, as fast as they render. A pen sample is "received" when the loop takes
// it; the figures are the render thread's own cost. The static layers are drawn at load, before
// the trial, as in the service. The recorder gets the frame after the present (before "ready"
// without --present), as ceac-task does; that hand-off is timed on its own (recorder_handoff_ms).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tasks/recorder.hpp"
#include "tasks/render.hpp"
#include "tasks/sdl_window.hpp"
#include "tasks/session.hpp"

using namespace ceac::tasks;

namespace {

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// ---- the old renderer (before the incremental one), as it was: a cached static layer with the
// band blended at 45 %, then every frame the copy, the whole trace, the pen. -------------------
struct LegacyRenderer {
  const Renderer& geometry;
  cv::Mat layer[2];
  const Path* key = nullptr;

  void static_layer(const TaskSession& s, bool green) {
    cv::Mat& image = layer[green ? 1 : 0];
    const DisplayConfig& c = geometry.config();
    image.create(c.height_px, c.width_px, CV_8UC3);
    image.setTo(green ? cv::Scalar(140, 230, 140) : cv::Scalar(255, 255, 255));
    std::vector<cv::Point> pts;
    for (const auto& p : s.path()->points) pts.push_back(geometry.to_px(p));
    const int band_px =
        std::max(1, static_cast<int>(std::lround(2.0 * s.config().zone_half_width_m * c.px_per_m)));
    cv::Mat overlay = image.clone();
    cv::polylines(overlay, pts, false, cv::Scalar(190, 190, 190), band_px, cv::LINE_AA);
    cv::addWeighted(overlay, 0.45, image, 0.55, 0.0, image);
    cv::polylines(image, pts, false, cv::Scalar(120, 60, 20), 2, cv::LINE_AA);
  }
  void render(const TaskSession& s, cv::Mat& image) {
    if (key != s.path()) {
      static_layer(s, false);
      static_layer(s, true);
      key = s.path();
    }
    layer[s.background_green() ? 1 : 0].copyTo(image);
    for (const auto& stroke : s.strokes()) {
      if (stroke.size() < 2) continue;
      std::vector<cv::Point> pts;
      pts.reserve(stroke.size());
      for (const auto& p : stroke) pts.push_back(geometry.to_px(p));
      cv::polylines(image, pts, false, cv::Scalar(30, 30, 30), 3, cv::LINE_AA);
    }
    if (s.pen())
      cv::circle(image, geometry.to_px(s.pen()->head<2>()), 6, cv::Scalar(30, 30, 30), -1,
                 cv::LINE_AA);
  }
};

double percentile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return NAN;
  const size_t k = std::min(
      v.size() - 1, static_cast<size_t>(std::llround(q * static_cast<double>(v.size() - 1))));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

struct Seconds {
  double p50_first, p99_first, p50_last, p99_last;
};
Seconds seconds_of(const std::vector<double>& ms, int fps) {
  const size_t n = ms.size();
  const std::vector<double> first(ms.begin(), ms.begin() + std::min<size_t>(n, fps));
  const std::vector<double> last(ms.end() - std::min<size_t>(n, fps), ms.end());
  return {percentile(first, 0.5), percentile(first, 0.99), percentile(last, 0.5),
          percentile(last, 0.99)};
}

std::string summary(const std::vector<double>& ms, int fps) {
  const Seconds s = seconds_of(ms, fps);
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"p50\": %.3f, \"p99\": %.3f, \"max\": %.3f, \"first_s\": {\"p50\": %.3f, "
                "\"p99\": %.3f}, \"last_s\": {\"p50\": %.3f, \"p99\": %.3f}, "
                "\"last_over_first_p50\": %.2f, \"last_over_first_p99\": %.2f}",
                percentile(ms, 0.5), percentile(ms, 0.99), percentile(ms, 1.0), s.p50_first,
                s.p99_first, s.p50_last, s.p99_last, s.p50_last / s.p50_first,
                s.p99_last / s.p99_first);
  return buf;
}

struct Trial {
  std::unique_ptr<TaskSession> session;
  std::vector<PenSample> samples;
};

SessionConfig session_config() {
  SessionConfig cfg;
  cfg.paths_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/paths";
  cfg.layouts_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/layouts";
  return cfg;
}

Trial make_trial(double seconds, int fps) {
  Trial t;
  t.session = std::make_unique<TaskSession>(session_config());
  t.session->handle({1, "load", "bench", "drawing", "experimental_large", "SLOW", true}, 1);
  t.session->handle({2, "start", "", "", "", "", true}, 1);
  const Path& p = *t.session->path();
  // SLOW: the path in the trial's time, a little wobble across it so the background changes.
  const double speed = p.length_m() / (seconds + 1.0);
  const int n = static_cast<int>(seconds * fps);
  for (int k = 0; k < n; ++k) {
    const double s = speed * k / fps;
    const Eigen::Vector2d c = point_at(p, s);
    const Eigen::Vector2d d = (point_at(p, s + 0.002) - c).normalized();
    const double off = 0.011 * std::sin(k * 0.05);  // crosses the 1 cm zone edge
    const Eigen::Vector2d xy = c + off * Eigen::Vector2d(-d.y(), d.x());
    t.samples.push_back({1'000'000'000 + k * 1'000'000'000LL / fps, {xy.x(), xy.y(), 0.0}, true});
  }
  return t;
}

/// The recorded reaching round: to each target in 0.4 s (an arc over the screen, the labels of
/// the others moving out of the pen's way), then 2.2 s in its sphere (the countdown runs out).
Trial make_round(int fps) {
  Trial t;
  t.session = std::make_unique<TaskSession>(session_config());
  t.session->handle({1, "load", "bench", "reaching", "reaching_main", "", true}, 1);
  t.session->handle({2, "start", "", "", "", "", true}, 1);
  int64_t t_ns = 1'000'000'000;
  Eigen::Vector3d pen(-0.3, -0.2, 0.12);
  for (const Target& target : t.session->layout()->targets) {
    const Eigen::Vector3d goal = target.centre_m() + Eigen::Vector3d(0.002, -0.001, 0.0);
    const int approach = static_cast<int>(0.4 * fps), dwell = static_cast<int>(2.2 * fps);
    for (int k = 1; k <= approach + dwell; ++k) {
      const double a = std::min(1.0, static_cast<double>(k) / approach);
      Eigen::Vector3d p = pen + a * (goal - pen);
      p.z() += 0.04 * std::sin(a * M_PI);
      p.x() += 0.0005 * std::sin(k);  // a hand is never quite still
      t_ns += 1'000'000'000LL / fps;
      t.samples.push_back({t_ns, p, true});
    }
    pen = goal;
  }
  return t;
}

struct Frame {
  const cv::Mat* image = nullptr;
  Renderer* renderer = nullptr;  ///< its delta goes to the recorder (else the whole image)
  const std::vector<cv::Rect>* changed = nullptr;  ///< nullptr: upload the whole frame
  double work = 0;                                 ///< segments / sprites drawn
};

struct Result {
  std::vector<double> ready, shown, handoff, work;
  bool recorded = false;
  RecorderStats record{};
};

/// How the frames are recorded.
struct Recording {
  bool on = false;
  bool whole = false;  ///< copy the whole frame (the recorder before) instead of the delta
  RecorderConfig::Priority priority = RecorderConfig::Priority::kIdle;
};

/// Feeds the trial's samples one per frame; `render` draws the frame after the update; frames
/// for which `measure(k)` is false are updated but not drawn (NaN).
Result run(Trial& t, const std::function<Frame()>& render, SdlWindow* window,
           const Recording& record, bool paced, int fps,
           const std::function<bool(size_t)>& measure = {}) {
  Result out;
  std::unique_ptr<FrameRecorder> rec;
  const std::string dir = (std::filesystem::temp_directory_path() / "ceac-bench-render").string();
  if (record.on) {
    RecorderConfig rc;
    rc.scale = 0.5;
    rc.worker_priority = record.priority;
    rec = std::make_unique<FrameRecorder>(dir, rc);
    const Frame f = render();
    rec->begin_trial("bench", f.image->size());
    rec->flush();  // as at `load` in the service: the video opened, buffers ready, then the trial
  } else {
    render();  // the service renders on `load`: the static layers exist before the first sample
  }
  const int64_t start = now_ns();
  for (size_t k = 0; k < t.samples.size(); ++k) {
    if (paced) {
      const int64_t due = start + static_cast<int64_t>(k) * 1'000'000'000 / fps;
      while (now_ns() < due) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    const int64_t t_in = now_ns();
    t.session->update(t.samples[k]);
    if (measure && !measure(k)) {
      out.ready.push_back(NAN);
      out.shown.push_back(NAN);
      out.handoff.push_back(NAN);
      out.work.push_back(NAN);
      continue;
    }
    const Frame f = render();
    // The recorder's copy (of the changed rectangles, or of the frame) is the render thread's
    // share of the recording. As in ceac-task: with a window it is made after the flip (the
    // frame is on screen, and the worker encodes in the time to the next frame), headless
    // before the frame counts as ready.
    auto hand_off = [&] {
      if (rec && f.renderer && !record.whole)
        rec->frame(f.renderer->take_delta(), t.samples[k].t_ns);
      else if (rec)
        rec->frame(*f.image, t.samples[k].t_ns);
    };
    const int64_t t_hand = now_ns();
    if (!window) hand_off();
    const int64_t t_ready = now_ns();
    if (window) window->present(*f.image, f.changed ? *f.changed : std::vector<cv::Rect>{});
    const int64_t t_shown = now_ns();
    if (window) hand_off();
    const int64_t t_handed = now_ns();
    out.ready.push_back((t_ready - t_in) * 1e-6);
    out.shown.push_back((t_shown - t_in) * 1e-6);
    out.handoff.push_back(((window ? t_handed - t_shown : t_ready - t_hand)) * 1e-6);
    out.work.push_back(f.work);
  }
  if (rec) {
    rec->end_trial(t.samples.back().t_ns + 1'000'000'000 / fps);  // the frames' clock
    rec->flush();
    out.recorded = true;
    out.record = rec->stats();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  return out;
}

Frame frame_of(Renderer& r, const cv::Mat& image, bool sprites) {
  return {&image, &r, r.full_frame_changed() ? nullptr : &r.changed(),
          static_cast<double>(sprites ? r.sprites_drawn() : r.segments_drawn())};
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0;
  bool present = false, realtime = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--present"))
      present = true;
    else if (!std::strcmp(argv[i], "--no-realtime"))
      realtime = false;
    else {
      std::fprintf(stderr, "usage: bench_render [--seconds S] [--present] [--no-realtime]\n");
      return 2;
    }
  }
  constexpr int kFps = 60;
  DisplayConfig d;
  d.width_px = 1920;
  d.height_px = 1080;
  d.px_per_m = 2064;

  std::unique_ptr<SdlWindow> window;
  if (present) {
    // Before any thread of this process exists: nothing reads the environment meanwhile.
    if (!std::getenv("SDL_VIDEODRIVER"))
      setenv("SDL_VIDEODRIVER", "dummy", 1);  // NOLINT(concurrency-mt-unsafe)
    SdlWindowConfig wc;
    wc.fullscreen = false;
    window = std::make_unique<SdlWindow>(cv::Size(d.width_px, d.height_px), wc);
  }
  std::printf(
      "{\"width_px\": %d, \"height_px\": %d, \"seconds\": %.0f, \"path\": "
      "\"experimental_large\", \"speed\": \"SLOW\", \"layout\": \"reaching_main\"",
      d.width_px, d.height_px, seconds);
  if (window)
    std::printf(", \"sdl\": {\"driver\": \"%s\", \"renderer\": \"%s\", \"vsync\": %s}",
                window->driver().c_str(), window->renderer().c_str(),
                window->vsync() ? "true" : "false");

  struct Named {
    std::string name;
    Result result;
  };
  std::vector<Named> results;
  auto report = [&](const std::string& name, Result r, const char* work_name) {
    std::printf(",\n \"%s\": {\"receive_to_ready_ms\": %s", name.c_str(),
                summary(r.ready, kFps).c_str());
    if (window) std::printf(", \"receive_to_presented_ms\": %s", summary(r.shown, kFps).c_str());
    if (r.recorded) std::printf(", \"recorder_handoff_ms\": %s", summary(r.handoff, kFps).c_str());
    if (r.recorded)
      std::printf(
          ", \"record\": {\"shown\": %llu, \"video_frames\": %llu, \"not_encoded\": "
          "%llu, \"repeated\": %llu, \"whole_copies\": %llu, \"patch_bytes_per_frame\": %.0f, "
          "\"worker_priority_set\": %s}",
          static_cast<unsigned long long>(r.record.shown),
          static_cast<unsigned long long>(r.record.video_frames),
          static_cast<unsigned long long>(r.record.not_encoded),
          static_cast<unsigned long long>(r.record.repeated),
          static_cast<unsigned long long>(r.record.whole_copies),
          static_cast<double>(r.record.patch_bytes) /
              static_cast<double>(std::max<uint64_t>(1, r.record.shown)),
          r.record.worker_priority_set ? "true" : "false");
    if (work_name)
      std::printf(", \"%s_per_frame\": {\"p50\": %.0f, \"p99\": %.0f, \"max\": %.0f}", work_name,
                  percentile(r.work, 0.5), percentile(r.work, 0.99), percentile(r.work, 1.0));
    std::printf("}");
    std::fflush(stdout);
    results.push_back({name, std::move(r)});
  };

  // The recorders compared (MJPG, half size): the delta at SCHED_IDLE (the service's), the delta
  // at normal priority, the whole frame at normal priority (the recorder before this).
  using P = RecorderConfig::Priority;
  const std::vector<std::pair<std::string, Recording>> recordings = {
      {"", {false, false, P::kNormal}},
      {"_recording", {true, false, P::kIdle}},
      {"_recording_normal_priority", {true, false, P::kNormal}},
      {"_recording_whole_frame", {true, true, P::kNormal}}};
  // Drawing: the incremental renderer, without and with the recorder.
  for (const auto& [suffix, record] : recordings) {
    Trial t = make_trial(seconds, kFps);
    Renderer r(d);
    Result res = run(
        t, [&] { return frame_of(r, r.render(*t.session), false); }, window.get(), record,
        record.on && realtime, kFps);
    report("incremental" + suffix, std::move(res), "segments");
  }
  // The old renderer at the same trace lengths, the whole frame uploaded: every frame of the
  // first and last second, every 30th between (its cost depends on the trace length only).
  cv::Mat old_image;
  {
    Trial t = make_trial(seconds, kFps);
    Renderer geometry(d);
    LegacyRenderer old{geometry, {}, nullptr};
    const size_t n = t.samples.size();
    Result res = run(
        t,
        [&] {
          old.render(*t.session, old_image);
          return Frame{&old_image, nullptr, nullptr, 0};
        },
        window.get(), Recording{}, false, kFps,
        [&](size_t k) { return k < kFps || k + kFps >= n || k % 30 == 0; });
    report("old_full_redraw", std::move(res), nullptr);
  }
  // Reaching: the incremental frame without and with the recorders, and the full redraw.
  for (size_t variant = 0; variant <= recordings.size(); ++variant) {
    const bool full = variant == recordings.size();
    const Recording record = full ? Recording{} : recordings[variant].second;
    Trial t = make_round(kFps);
    Renderer r(d);
    r.set_full_redraw(full);
    Result res = run(
        t, [&] { return frame_of(r, r.render(*t.session), true); }, window.get(), record,
        record.on && realtime, kFps);
    if (!t.session->round()->finished()) std::fprintf(stderr, "reaching round not finished\n");
    report(full ? "reaching_full_redraw" : "reaching_incremental" + recordings[variant].first,
           std::move(res), "sprites");
  }
  // A blank frame uploaded whole: what a present costs here whatever is drawn.
  {
    Trial t = make_trial(10.0, kFps);
    Renderer r(d);
    cv::Mat blank(d.height_px, d.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
    Result res = run(
        t,
        [&] {
          return Frame{&blank, nullptr, nullptr, 0};
        },
        window.get(), Recording{}, false, kFps);
    report("blank_full_upload", std::move(res), nullptr);
  }

  // The old recording: MJPG of the full frame on the render thread, per frame.
  {
    cv::VideoWriter w((std::filesystem::temp_directory_path() / "ceac-bench-old.avi").string(),
                      cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 60.0, old_image.size(), true);
    std::vector<double> enc;
    for (int k = 0; k < 30; ++k) {
      const int64_t t0 = now_ns();
      w.write(old_image);
      enc.push_back((now_ns() - t0) * 1e-6);
    }
    w.release();
    std::filesystem::remove(std::filesystem::temp_directory_path() / "ceac-bench-old.avi");
    std::printf(",\n \"old_mjpg_write_on_render_thread_ms\": {\"p50\": %.3f, \"p99\": %.3f}",
                percentile(enc, 0.5), percentile(enc, 0.99));
  }

  // Ratios against the baselines of this run, on the presented times (ready without --present).
  auto find = [&](const std::string& name) -> const Result& {
    for (const auto& n : results)
      if (n.name == name) return n.result;
    return results.front().result;
  };
  auto times = [&](const Result& r) { return seconds_of(window ? r.shown : r.ready, kFps); };
  const Seconds blank = times(find("blank_full_upload"));
  // Each against its baseline: the renderer's against the old full redraws, the recorders' against
  // the whole-frame recorder.
  const std::vector<std::pair<std::string, std::string>> baselines = {
      {"incremental", "old_full_redraw"},
      {"incremental_recording", "incremental_recording_whole_frame"},
      {"incremental_recording_normal_priority", "incremental_recording_whole_frame"},
      {"incremental_recording_whole_frame", "old_full_redraw"},
      {"reaching_incremental", "reaching_full_redraw"},
      {"reaching_incremental_recording", "reaching_incremental_recording_whole_frame"},
      {"reaching_incremental_recording_normal_priority",
       "reaching_incremental_recording_whole_frame"},
      {"reaching_incremental_recording_whole_frame", "reaching_full_redraw"}};
  std::printf(",\n \"ratios\": {\"measure\": \"%s\"", window ? "presented" : "ready");
  for (const auto& [name, base] : baselines) {
    const Seconds a = times(find(name)), b = times(find(base));
    std::printf(
        ", \"%s\": {\"last_over_first_p50\": %.2f, \"last_over_first_p99\": %.2f, "
        "\"%s_over_this_p50_first_s\": %.2f, \"%s_over_this_p50_last_s\": %.2f, "
        "\"over_blank_p50_last_s\": %.2f}",
        name.c_str(), a.p50_last / a.p50_first, a.p99_last / a.p99_first, base.c_str(),
        b.p50_first / a.p50_first, base.c_str(), b.p50_last / a.p50_last,
        a.p50_last / blank.p50_last);
  }
  std::printf("}}\n");

  // The table for docs/benchmarks.md.
  std::fprintf(stderr,
               "| variant | ready p50 first / last s | %s p50 / p99 first s | p50 / p99 last s | "
               "last / first p50 | baseline / this, p50 last s | recorder hand-off p50 / p99 |\n"
               "|---|---|---|---|---|---|---|\n",
               window ? "presented" : "ready");
  for (const auto& n : results) {
    const Seconds s = times(n.result), ready = seconds_of(n.result.ready, kFps);
    std::string vs = "—";
    for (const auto& [name, base] : baselines) {
      if (n.name != name) continue;
      char b[128];
      std::snprintf(b, sizeof b, "%.1f (%s)", times(find(base)).p50_last / s.p50_last,
                    base.c_str());
      vs = b;
    }
    std::string hand = "—";
    if (n.result.recorded) {
      char b[64];
      std::snprintf(b, sizeof b, "%.3f / %.3f ms", percentile(n.result.handoff, 0.5),
                    percentile(n.result.handoff, 0.99));
      hand = b;
    }
    std::fprintf(stderr,
                 "| %s | %.3f / %.3f ms | %.3f / %.3f ms | %.3f / %.3f ms | %.2f | %s | %s |\n",
                 n.name.c_str(), ready.p50_first, ready.p50_last, s.p50_first, s.p99_first,
                 s.p50_last, s.p99_last, s.p50_last / s.p50_first, vs.c_str(), hand.c_str());
  }
  return 0;
}
