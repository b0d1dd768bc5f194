// bench_render: the participant's screen over a 60 s SLOW trial on the large path at 1920 x 1080,
// receive -> frame-ready (and -> presented through SDL2 with --present), per second of the trial,
// for the incremental renderer with and without the recorder, and for the old renderer (the whole
// trace redrawn every frame, kept here as it was) at the same trace lengths. Prints JSON.
//
//   build/tests/bench_render [--seconds 60] [--present] [--no-realtime] > bench.json
//
// With the recorder the frames are paced in real time (its encoder runs on its own thread at the
// display's rate); without, as fast as they render. A pen sample is "received" when the loop takes
// it; the figures are the render thread's own cost. The static layers are drawn at load, before
// the trial, as in the service.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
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

struct Series {
  std::vector<double> ms;  // per frame; NaN where not measured
};

double percentile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return NAN;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

std::string summary(const std::vector<double>& ms, int fps) {
  const size_t n = ms.size();
  const std::vector<double> first(ms.begin(), ms.begin() + std::min<size_t>(n, fps));
  const std::vector<double> last(ms.end() - std::min<size_t>(n, fps), ms.end());
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"p50\": %.3f, \"p99\": %.3f, \"max\": %.3f, \"first_s\": {\"p50\": %.3f, "
                "\"p99\": %.3f}, \"last_s\": {\"p50\": %.3f, \"p99\": %.3f}, "
                "\"last_over_first_p50\": %.2f, \"last_over_first_p99\": %.2f}",
                percentile(ms, 0.5), percentile(ms, 0.99), percentile(ms, 1.0),
                percentile(first, 0.5), percentile(first, 0.99), percentile(last, 0.5),
                percentile(last, 0.99), percentile(last, 0.5) / percentile(first, 0.5),
                percentile(last, 0.99) / percentile(first, 0.99));
  return buf;
}

struct Trial {
  std::unique_ptr<TaskSession> session;
  std::vector<PenSample> samples;
};

Trial make_trial(double seconds, int fps) {
  SessionConfig cfg;
  cfg.paths_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/paths";
  Trial t;
  t.session = std::make_unique<TaskSession>(cfg);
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
    if (!std::getenv("SDL_VIDEODRIVER")) setenv("SDL_VIDEODRIVER", "dummy", 1);
    SdlWindowConfig wc;
    wc.fullscreen = false;
    window = std::make_unique<SdlWindow>(cv::Size(d.width_px, d.height_px), wc);
  }
  std::printf(
      "{\"width_px\": %d, \"height_px\": %d, \"seconds\": %.0f, \"path\": "
      "\"experimental_large\", \"speed\": \"SLOW\"",
      d.width_px, d.height_px, seconds);
  if (window)
    std::printf(", \"sdl\": {\"driver\": \"%s\", \"renderer\": \"%s\", \"vsync\": %s}",
                window->driver().c_str(), window->renderer().c_str(),
                window->vsync() ? "true" : "false");

  // 1. The incremental renderer, no recording; 2. with the recorder (MJPG, half size).
  for (int variant = 0; variant < 2; ++variant) {
    const bool record = variant == 1;
    Trial t = make_trial(seconds, kFps);
    Renderer r(d);
    std::unique_ptr<FrameRecorder> rec;
    const std::string dir = (std::filesystem::temp_directory_path() / "ceac-bench-render").string();
    if (record) {
      RecorderConfig rc;
      rc.scale = 0.5;
      rec = std::make_unique<FrameRecorder>(dir, rc);
      rec->begin_trial("bench", {d.width_px, d.height_px});
    }
    // The service renders on `load`: the static layers exist before the first pen sample.
    r.render(*t.session);
    std::vector<double> ready, shown, segs;
    const int64_t start = now_ns();
    for (size_t k = 0; k < t.samples.size(); ++k) {
      if (realtime && record) {
        const int64_t due = start + static_cast<int64_t>(k) * 1'000'000'000 / kFps;
        while (now_ns() < due) std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      const int64_t t_in = now_ns();
      t.session->update(t.samples[k]);
      const cv::Mat& img = r.render(*t.session);
      // The recorder's copy is the render thread's share of the recording.
      if (rec) rec->frame(img, t.samples[k].t_ns);
      const int64_t t_ready = now_ns();
      if (window)
        window->present(img, r.full_frame_changed() ? std::vector<cv::Rect>{} : r.changed());
      const int64_t t_shown = now_ns();
      ready.push_back((t_ready - t_in) * 1e-6);
      shown.push_back((t_shown - t_in) * 1e-6);
      segs.push_back(static_cast<double>(r.segments_drawn()));
    }
    std::printf(",\n \"%s\": {\"receive_to_ready_ms\": %s",
                record ? "incremental_recording" : "incremental", summary(ready, kFps).c_str());
    if (window) std::printf(", \"receive_to_presented_ms\": %s", summary(shown, kFps).c_str());
    if (rec) {
      rec->end_trial(t.samples.back().t_ns + 1'000'000'000 / kFps);  // the frames' clock
      rec->flush();
      const RecorderStats st = rec->stats();
      std::printf(
          ", \"record\": {\"shown\": %llu, \"video_frames\": %llu, \"not_encoded\": "
          "%llu, \"repeated\": %llu}",
          static_cast<unsigned long long>(st.shown),
          static_cast<unsigned long long>(st.video_frames),
          static_cast<unsigned long long>(st.not_encoded),
          static_cast<unsigned long long>(st.repeated));
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
    std::printf(", \"segments_per_frame_max\": %.0f}", percentile(segs, 1.0));
    std::fflush(stdout);
  }

  // 3. The old renderer at the same trace lengths: every frame of the first and last second,
  // every 30th between (its cost depends on the trace length only).
  {
    Trial t = make_trial(seconds, kFps);
    Renderer geometry(d);
    LegacyRenderer old{geometry, {}, nullptr};
    cv::Mat image;
    old.render(*t.session, image);
    std::vector<double> ms;
    const size_t n = t.samples.size();
    for (size_t k = 0; k < n; ++k) {
      const int64_t t_in = now_ns();
      t.session->update(t.samples[k]);
      const bool measure = k < kFps || k + kFps >= n || k % 30 == 0;
      if (measure) old.render(*t.session, image);
      ms.push_back(measure ? (now_ns() - t_in) * 1e-6 : NAN);
    }
    std::printf(",\n \"old_full_redraw\": {\"receive_to_ready_ms\": %s}",
                summary(ms, kFps).c_str());
    // The old recording: MJPG of the full frame on the render thread, per frame.
    cv::VideoWriter w((std::filesystem::temp_directory_path() / "ceac-bench-old.avi").string(),
                      cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 60.0, image.size(), true);
    std::vector<double> enc;
    for (int k = 0; k < 30; ++k) {
      const int64_t t0 = now_ns();
      w.write(image);
      enc.push_back((now_ns() - t0) * 1e-6);
    }
    w.release();
    std::filesystem::remove(std::filesystem::temp_directory_path() / "ceac-bench-old.avi");
    std::printf(",\n \"old_mjpg_write_on_render_thread_ms\": {\"p50\": %.3f, \"p99\": %.3f}",
                percentile(enc, 0.5), percentile(enc, 0.99));
  }
  std::printf("}\n");
  return 0;
}
