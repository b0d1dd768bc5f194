#include "tasks/render.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace ceac::tasks {

namespace {
// BGR colours.
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kGreen(140, 230, 140);    // in-zone background
const cv::Scalar kZone(190, 190, 190);     // tolerance band (blended)
const cv::Scalar kPathLine(120, 60, 20);   // dark blue centre line
const cv::Scalar kStartLine(40, 40, 220);  // red start line
const cv::Scalar kTrace(30, 30, 30);       // the participant's trace
const cv::Scalar kText(20, 20, 20);
const cv::Scalar kMuted(150, 150, 150);
const cv::Scalar kCue(0, 140, 255);     // orange: the active target
const cv::Scalar kInside(60, 180, 60);  // green: pen inside the target sphere
const cv::Scalar kDone(210, 210, 210);

void centred_text(cv::Mat& image, const std::string& text, cv::Point centre, double scale,
                  const cv::Scalar& colour, int thickness) {
  int baseline = 0;
  const cv::Size size =
      cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
  cv::putText(image, text, {centre.x - size.width / 2, centre.y + size.height / 2},
              cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}
}  // namespace

cv::Point Renderer::to_px(const Eigen::Vector2d& p) const {
  return {static_cast<int>(std::lround(config_.width_px / 2.0 + p.x() * config_.px_per_m)),
          static_cast<int>(std::lround(config_.height_px / 2.0 - p.y() * config_.px_per_m))};
}

Eigen::Vector2d Renderer::to_screen_m(const cv::Point2d& px) const {
  return {(px.x - config_.width_px / 2.0) / config_.px_per_m,
          (config_.height_px / 2.0 - px.y) / config_.px_per_m};
}

void Renderer::render(const TaskSession& session, cv::Mat& image) const {
  image.create(config_.height_px, config_.width_px, CV_8UC3);
  if (session.task() == "drawing" && session.path() != nullptr) {
    render_drawing(session, image);
  } else if (session.task() == "reaching" && session.layout() != nullptr) {
    render_reaching(session, image);
  } else {
    image.setTo(kWhite);
  }
  if (config_.show_status) render_status(session, image);
}

const cv::Mat& Renderer::drawing_layer(const TaskSession& session, bool green) const {
  const Path& path = *session.path();
  const LayerKey key{&path, path.points.size(), path.name, session.speed(),
                     session.config().zone_half_width_m};
  cv::Mat& image = layer_[green ? 1 : 0];
  if (layer_key_[green ? 1 : 0] == key && !image.empty() && image.cols == config_.width_px &&
      image.rows == config_.height_px)
    return image;
  layer_key_[green ? 1 : 0] = key;
  image.create(config_.height_px, config_.width_px, CV_8UC3);
  image.setTo(green ? kGreen : kWhite);
  std::vector<cv::Point> pts;
  pts.reserve(path.points.size());
  for (const auto& p : path.points) pts.push_back(to_px(p));

  // The tolerance zone: a band 2 x zone wide around the path (round joins = exact offset of a
  // polyline), blended so the background colour shows through.
  const int band_px = std::max(
      1,
      static_cast<int>(std::lround(2.0 * session.config().zone_half_width_m * config_.px_per_m)));
  cv::Mat overlay = image.clone();
  cv::polylines(overlay, pts, false, kZone, band_px, cv::LINE_AA);
  cv::addWeighted(overlay, 0.45, image, 0.55, 0.0, image);
  cv::polylines(image, pts, false, kPathLine, 2, cv::LINE_AA);

  const StartLine line = start_line(path);
  const auto ends = line.ends(0.025);
  cv::line(image, to_px(ends.first), to_px(ends.second), kStartLine, 3, cv::LINE_AA);
  // Arrow along the drawing direction, so the participant knows which way to go.
  cv::arrowedLine(image, to_px(line.origin + line.direction * 0.012),
                  to_px(line.origin + line.direction * 0.045), kStartLine, 2, cv::LINE_AA, 0, 0.35);

  if (!session.speed().empty()) {
    // Above the path's bounding box.
    double top_m = path.points.front().y(), cx_lo = path.points.front().x(), cx_hi = cx_lo;
    for (const auto& p : path.points) {
      top_m = std::max(top_m, p.y());
      cx_lo = std::min(cx_lo, p.x());
      cx_hi = std::max(cx_hi, p.x());
    }
    cv::Point at = to_px({(cx_lo + cx_hi) / 2.0, top_m});
    at.y = std::max(30, at.y - 45);
    centred_text(image, session.speed(), at, 1.6, kText, 3);
  }
  return image;
}

void Renderer::render_drawing(const TaskSession& session, cv::Mat& image) const {
  drawing_layer(session, session.background_green()).copyTo(image);
  for (const auto& stroke : session.strokes()) {
    if (stroke.size() == 1) cv::circle(image, to_px(stroke[0]), 1, kTrace, -1, cv::LINE_AA);
    if (stroke.size() < 2) continue;
    std::vector<cv::Point> s;
    s.reserve(stroke.size());
    for (const auto& p : stroke) s.push_back(to_px(p));
    cv::polylines(image, s, false, kTrace, 3, cv::LINE_AA);
  }

  if (session.pen()) {
    const cv::Point p = to_px(session.pen()->head<2>());
    const bool down = session.status().pen_down;
    cv::circle(image, p, 6, down ? kTrace : kMuted, down ? -1 : 2, cv::LINE_AA);
  }
}

void Renderer::render_reaching(const TaskSession& session, cv::Mat& image) const {
  image.setTo(kWhite);
  const Layout& layout = *session.layout();
  const ReachingRound* round = session.round();
  const size_t active = round && round->started() ? round->active_index() : layout.targets.size();
  for (size_t i = 0; i < layout.targets.size(); ++i) {
    const Target& t = layout.targets[i];
    const cv::Point c = to_px(t.screen_m);
    const int r = std::max(4, static_cast<int>(std::lround(t.radius_m * config_.px_per_m)));
    const bool done = round && round->started() && i < active;
    if (i == active && round && !round->finished()) {
      const bool inside = round->in_sphere();
      const cv::Scalar colour = inside ? kInside : kCue;
      cv::circle(image, c, r, colour, -1, cv::LINE_AA);
      cv::circle(image, c, r + 10, colour, 3, cv::LINE_AA);
      if (inside) {
        // Countdown: the ring empties as the dwell runs, with the seconds left in large type.
        const double left = round->dwell_remaining_s();
        const double frac = left / std::max(1e-9, round->config().dwell_s);
        cv::ellipse(image, c, {r + 22, r + 22}, -90.0, 0.0, 360.0 * frac, kInside, 8, cv::LINE_AA);
        char text[16];
        std::snprintf(text, sizeof text, "%.1f s", left);
        centred_text(image, text, {c.x, c.y - r - 55}, 1.4, kText, 3);
      }
    } else {
      cv::circle(image, c, r, done ? kDone : kMuted, done ? -1 : 2, cv::LINE_AA);
    }
    centred_text(image, std::to_string(t.id), c, 0.8, i == active ? kWhite : kText, 2);
  }
  if (round && round->started()) {
    char header[64];
    if (round->finished())
      std::snprintf(header, sizeof header, "Round complete");
    else
      std::snprintf(header, sizeof header, "Target %d  (%zu / %zu)", round->active_target(),
                    active + 1, layout.targets.size());
    centred_text(image, header, {config_.width_px / 2, 40}, 1.1, kText, 2);
  }
  if (session.pen()) {
    const Eigen::Vector3d pen = *session.pen();
    const cv::Point p = to_px(pen.head<2>());
    cv::drawMarker(image, p, kTrace, cv::MARKER_CROSS, 18, 2, cv::LINE_AA);
    char text[32];
    std::snprintf(text, sizeof text, "z %.0f mm", pen.z() * 1000.0);
    cv::putText(image, text, {p.x + 40, p.y + 40}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kMuted, 1,
                cv::LINE_AA);
  }
}

void Renderer::render_status(const TaskSession& session, cv::Mat& image) const {
  const Status s = session.status();
  char text[160];
  std::snprintf(text, sizeof text, "%s  %s  %s  t=%.2f s", s.trial_id.c_str(), s.task.c_str(),
                phase_name(s.phase), s.elapsed_s);
  cv::putText(image, text, {10, config_.height_px - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kMuted, 1,
              cv::LINE_AA);
}

HeadlessOutput::HeadlessOutput(std::string dir, double video_fps)
    : dir_(std::move(dir)), fps_(video_fps) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw std::runtime_error("cannot create output folder '" + dir_ + "': " + ec.message());
}

HeadlessOutput::~HeadlessOutput() { end_trial(); }

bool HeadlessOutput::begin_trial(const std::string& trial_id, cv::Size size) {
  end_trial();
  const std::string file = dir_ + "/" + trial_id + ".avi";
  return video_.open(file, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps_, size, true);
}

void HeadlessOutput::frame(const cv::Mat& image) {
  if (!video_.isOpened()) return;
  video_.write(image);
  ++frames_;
}

void HeadlessOutput::end_trial() {
  if (video_.isOpened()) video_.release();
}

std::string HeadlessOutput::snapshot(const std::string& name, const cv::Mat& image) const {
  const std::string file = dir_ + "/" + name + ".png";
  try {
    return cv::imwrite(file, image) ? file : std::string();
  } catch (const cv::Exception&) {
    return {};
  }
}

WindowOutput::WindowOutput(std::string name, bool fullscreen) : name_(std::move(name)) {
  cv::namedWindow(name_, cv::WINDOW_NORMAL);
  if (fullscreen) cv::setWindowProperty(name_, cv::WND_PROP_FULLSCREEN, cv::WINDOW_FULLSCREEN);
}

WindowOutput::~WindowOutput() {
  try {
    cv::destroyWindow(name_);
  } catch (const cv::Exception&) {
  }
}

int WindowOutput::show(const cv::Mat& image) {
  cv::imshow(name_, image);
  return cv::waitKey(1);
}

}  // namespace ceac::tasks
