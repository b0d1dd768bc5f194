#include "tasks/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace ceac::tasks {

namespace pal = palette;

namespace {
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

double linear(double c8) {
  const double c = c8 / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

cv::Rect inflate(const cv::Rect& r, int by) {
  return {r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by};
}

cv::Rect circle_rect(cv::Point c, int r) { return {c.x - r, c.y - r, 2 * r + 1, 2 * r + 1}; }
}  // namespace

double relative_luminance(const cv::Scalar& bgr) {
  return 0.2126 * linear(bgr[2]) + 0.7152 * linear(bgr[1]) + 0.0722 * linear(bgr[0]);
}

double contrast_ratio(const cv::Scalar& a, const cv::Scalar& b) {
  const double la = relative_luminance(a), lb = relative_luminance(b);
  return (std::max(la, lb) + 0.05) / (std::min(la, lb) + 0.05);
}

std::vector<PlacedLabel> place_labels(const std::vector<LabelRequest>& requests,
                                      const std::vector<cv::Rect>& obstacles, cv::Rect bounds) {
  // Right, left, up, down, then the diagonals; each at 4 growing distances.
  static const double kDir[8][2] = {{1, 0},        {-1, 0},        {0, -1},      {0, 1},
                                    {0.71, -0.71}, {-0.71, -0.71}, {0.71, 0.71}, {-0.71, 0.71}};
  constexpr int kRings = 4, kCandidates = 8 * kRings;
  std::vector<PlacedLabel> placed;
  placed.reserve(requests.size());
  auto candidate = [](const LabelRequest& q, int k) {
    const double* d = kDir[k % 8];
    const int gap = 4 + (k / 8) * (q.size.height + 6);
    const double dist = q.clearance_px + gap;
    // The point at `dist` along the direction is the label's nearest edge / corner.
    const double px = q.anchor.x + d[0] * dist, py = q.anchor.y + d[1] * dist;
    const int w = q.size.width, h = q.size.height;
    const int half_w = w / 2, half_h = h / 2;  // whole pixels, as before
    const int x = static_cast<int>(std::lround(d[0] > 0.1    ? px
                                               : d[0] < -0.1 ? px - w
                                                             : px - half_w));
    const int y = static_cast<int>(std::lround(d[1] > 0.1    ? py
                                               : d[1] < -0.1 ? py - h
                                                             : py - half_h));
    return cv::Rect(x, y, w, h);
  };
  for (const LabelRequest& q : requests) {
    auto free_at = [&](const cv::Rect& r) {
      if ((r & bounds) != r) return false;
      for (const cv::Rect& o : obstacles)
        if ((r & o).area() > 0) return false;
      for (const PlacedLabel& p : placed)
        if ((r & p.rect).area() > 0) return false;
      return true;
    };
    PlacedLabel best;
    if (q.preferred >= 0 && q.preferred < kCandidates && free_at(candidate(q, q.preferred))) {
      best = {candidate(q, q.preferred), q.preferred};
    } else {
      for (int k = 0; k < kCandidates; ++k) {
        if (free_at(candidate(q, k))) {
          best = {candidate(q, k), k};
          break;
        }
      }
    }
    if (best.candidate < 0) best.rect = candidate(q, 0);
    placed.push_back(best);
  }
  return placed;
}

Renderer::Renderer(DisplayConfig config) : config_(config) {
  int baseline = 0;
  cap_px_at_scale1_ = std::max(1, cv::getTextSize("H", kFont, 1.0, 1, &baseline).height);
  bounds_ = {0, 0, config_.width_px, config_.height_px};
}

cv::Point Renderer::to_px(const Eigen::Vector2d& p) const {
  return {static_cast<int>(std::lround(config_.width_px / 2.0 + p.x() * config_.px_per_m)),
          static_cast<int>(std::lround(config_.height_px / 2.0 - p.y() * config_.px_per_m))};
}

Eigen::Vector2d Renderer::to_screen_m(const cv::Point2d& px) const {
  return {(px.x - config_.width_px / 2.0) / config_.px_per_m,
          (config_.height_px / 2.0 - px.y) / config_.px_per_m};
}

int Renderer::mm_to_px(double mm) const {
  return static_cast<int>(std::lround(mm * 1e-3 * config_.px_per_m));
}

double Renderer::font_scale(double mm) const {
  return mm * 1e-3 * config_.px_per_m / cap_px_at_scale1_;
}

int Renderer::font_thickness(double mm) const {
  // Stroke ~1/8 of the cap height, as a bold-ish sans at reading distance.
  return std::max(1, static_cast<int>(std::lround(mm * 1e-3 * config_.px_per_m / 8.0)));
}

namespace {
struct TextBox {
  cv::Size size;
  int baseline = 0;
};
TextBox text_box(const std::string& text, double scale, int thickness) {
  TextBox b;
  b.size = cv::getTextSize(text, kFont, scale, thickness, &b.baseline);
  return b;
}
/// Draws text whose bounding box (cap top to baseline) is `box`'s top-left at `at`.
void text_at(cv::Mat& image, const std::string& text, cv::Point top_left, double scale,
             const cv::Scalar& colour, int thickness) {
  const TextBox b = text_box(text, scale, thickness);
  cv::putText(image, text, {top_left.x, top_left.y + b.size.height}, kFont, scale, colour,
              thickness, cv::LINE_AA);
}
void centred_text(cv::Mat& image, const std::string& text, cv::Point centre, double scale,
                  const cv::Scalar& colour, int thickness) {
  const TextBox b = text_box(text, scale, thickness);
  cv::putText(image, text, {centre.x - b.size.width / 2, centre.y + b.size.height / 2}, kFont,
              scale, colour, thickness, cv::LINE_AA);
}
}  // namespace

void Renderer::mark(cv::Rect rect) {
  rect &= bounds_;
  if (rect.area() > 0 && !full_) changed_.push_back(rect);
}

void Renderer::mark_full() {
  full_ = true;
  changed_.assign(1, bounds_);
}

void Renderer::delta_reset(int canvas, const cv::Mat& source) {
  ScreenDelta::Canvas& c = delta_.canvases[canvas];
  c.reset = source;  // shared, not copied: `source` is not written while anyone holds it
  c.rects.clear();
}

void Renderer::delta_rect(int canvas, cv::Rect rect) {
  rect &= bounds_;
  if (rect.area() <= 0) return;
  std::vector<cv::Rect>& rects = delta_.canvases[canvas].rects;
  if (rects.size() == 1 && rects.front() == bounds_) return;
  // Nobody takes the delta (no recording) or many small changes: one copy of the whole canvas.
  if (rects.size() >= 64) {
    rects.assign(1, bounds_);
    delta_.canvases[canvas].reset.release();
    return;
  }
  rects.push_back(rect);
}

void Renderer::detach_shared(cv::Mat& image) {
  if (image.empty()) return;
  for (int k = 0; k < ScreenDelta::kCanvases; ++k) {
    ScreenDelta::Canvas& c = delta_.canvases[k];
    if (!c.reset.empty() && c.reset.data == image.data) {
      c.reset.release();
      c.rects.assign(1, bounds_);
    }
  }
  // The count is changed atomically (acquire-release) by every holder: seeing 1 here means the
  // recorder has finished reading the pixels, so they may be written.
  if (image.u && __atomic_load_n(&image.u->refcount, __ATOMIC_ACQUIRE) > 1) image.release();
}

ScreenDelta Renderer::take_delta() {
  cv::Mat* images[ScreenDelta::kCanvases] = {&composite_[0], &composite_[1], &frame_, &blank_};
  ScreenDelta out = std::move(delta_);
  delta_ = ScreenDelta{};
  for (int k = 0; k < ScreenDelta::kCanvases; ++k) {
    out.canvases[k].image = images[k];
    if (out_ == images[k]) out.shown = k;
  }
  return out;
}

const cv::Mat& Renderer::render(const TaskSession& session) {
  changed_.clear();
  full_ = false;
  segments_drawn_ = 0;
  sprites_drawn_ = 0;
  if (session.task() == "drawing" && session.path() != nullptr) {
    render_drawing(session);
  } else if (session.task() == "reaching" && session.layout() != nullptr) {
    render_reaching(session);
  } else {
    render_blank();
  }
  return *out_;
}

void Renderer::render(const TaskSession& session, cv::Mat& image) { render(session).copyTo(image); }

void Renderer::render_blank() {
  if (mode_ != Mode::kBlank || blank_.size() != bounds_.size()) {
    if (blank_.size() != bounds_.size()) {
      // Made once and never written again: the recorder may be reading it.
      blank_.create(config_.height_px, config_.width_px, CV_8UC3);
      blank_.setTo(pal::kWhite);
    }
    mode_ = Mode::kBlank;
    mark_full();
    delta_reset(3, blank_);
  }
  out_ = &blank_;
}

// ---- drawing ------------------------------------------------------------------------------------

void Renderer::draw_static_layer(const TaskSession& session, bool green, cv::Mat& image) {
  const Path& path = *session.path();
  detach_shared(image);
  image.create(config_.height_px, config_.width_px, CV_8UC3);
  image.setTo(green ? pal::kGreen : pal::kWhite);
  std::vector<cv::Point> pts;
  pts.reserve(path.points.size());
  for (const auto& p : path.points) pts.push_back(to_px(p));

  // The tolerance zone: a band 2 x zone wide around the path (round joins = exact offset of a
  // polyline), opaque, so its contrast is the same on both backgrounds.
  const int band_px = std::max(
      1,
      static_cast<int>(std::lround(2.0 * session.config().zone_half_width_m * config_.px_per_m)));
  cv::polylines(image, pts, path.closed, pal::kBand, band_px, cv::LINE_AA);
  cv::polylines(image, pts, path.closed, pal::kPathLine, std::max(1, mm_to_px(0.8)), cv::LINE_AA);

  const double text_scale = font_scale(config_.text_mm);
  const int text_thick = font_thickness(config_.text_mm);
  // Start line: yellow on black, visible on the band and on both backgrounds.
  const StartLine line = start_line(path);
  const auto ends = line.ends(0.025);
  const int line_px = std::max(2, mm_to_px(1.5));
  cv::line(image, to_px(ends.first), to_px(ends.second), pal::kOutline, line_px + 4, cv::LINE_AA);
  cv::line(image, to_px(ends.first), to_px(ends.second), pal::kStartCore, line_px, cv::LINE_AA);
  // Arrow along the drawing direction, so the participant knows which way to go.
  const cv::Point a0 = to_px(line.origin + line.direction * 0.012);
  const cv::Point a1 = to_px(line.origin + line.direction * 0.045);
  cv::arrowedLine(image, a0, a1, pal::kOutline, line_px + 3, cv::LINE_AA, 0, 0.35);
  cv::arrowedLine(image, a0, a1, pal::kStartCore, std::max(1, line_px - 1), cv::LINE_AA, 0, 0.35);

  // End marker of an open path: a black disc with a white centre across the band.
  if (!path.closed) {
    const cv::Point e = to_px(path.points.back());
    const int r = std::max(4, band_px / 2 + 2);
    cv::circle(image, e, r, pal::kOutline, -1, cv::LINE_AA);
    cv::circle(image, e, r / 2, pal::kWhite, -1, cv::LINE_AA);
  }
  // Named marks (A / B / B' of the line task): a tick across the band and the letter beside it.
  for (const PathMark& m : path.marks) {
    const cv::Point c = to_px(m.point_m);
    const int half = band_px / 2 + mm_to_px(4);
    cv::line(image, {c.x - half, c.y}, {c.x + half, c.y}, pal::kOutline, std::max(2, mm_to_px(1)),
             cv::LINE_AA);
    // Beside the start line too (2.5 cm each side), which an A at the start would touch.
    const int label_x = c.x + std::max(half, mm_to_px(25)) + mm_to_px(3);
    text_at(image, m.label, {label_x, c.y - mm_to_px(config_.text_mm) / 2}, text_scale, pal::kText,
            text_thick);
  }

  if (!session.speed().empty()) {
    // Above the path's bounding box.
    double top_m = path.points.front().y(), cx_lo = path.points.front().x(), cx_hi = cx_lo;
    for (const auto& m : path.marks) top_m = std::max(top_m, m.point_m.y());
    for (const auto& p : path.points) {
      top_m = std::max(top_m, p.y());
      cx_lo = std::min(cx_lo, p.x());
      cx_hi = std::max(cx_hi, p.x());
    }
    const double s = font_scale(config_.title_mm);
    const int t = font_thickness(config_.title_mm);
    cv::Point at = to_px({(cx_lo + cx_hi) / 2.0, top_m});
    at.y = std::max(mm_to_px(config_.title_mm), at.y - band_px - mm_to_px(config_.title_mm));
    centred_text(image, session.speed(), at, s, pal::kText, t);
  }
}

void Renderer::rebuild_trace(const TaskSession& session) {
  for (int i = 0; i < 2; ++i) {
    layer_[i].copyTo(composite_[i]);
    delta_reset(i, layer_[i]);
  }
  overlays_.clear();
  strokes_done_ = 0;
  points_done_ = 0;
  trace_generation_ = session.trace_generation();
  mark_full();
}

void Renderer::draw_new_trace(const TaskSession& session) {
  const auto& strokes = session.strokes();
  const int thick = std::max(2, mm_to_px(1.5));
  while (strokes_done_ < strokes.size()) {
    const auto& stroke = strokes[strokes_done_];
    for (size_t j = points_done_; j < stroke.size(); ++j) {
      const cv::Point b = to_px(stroke[j]);
      cv::Rect r;
      for (auto& image : composite_) {
        if (j == 0) {
          cv::circle(image, b, thick / 2, pal::kTrace, -1, cv::LINE_AA);
        } else {
          cv::line(image, to_px(stroke[j - 1]), b, pal::kTrace, thick, cv::LINE_AA);
        }
      }
      if (j == 0) {
        r = circle_rect(b, thick);
      } else {
        const cv::Point a = to_px(stroke[j - 1]);
        r = inflate(cv::Rect(std::min(a.x, b.x), std::min(a.y, b.y), std::abs(a.x - b.x) + 1,
                             std::abs(a.y - b.y) + 1),
                    thick + 1);
        ++segments_drawn_;
      }
      mark(r);
      delta_rect(0, r);  // drawn on both
      delta_rect(1, r);
    }
    points_done_ = stroke.size();
    // The last stroke may still grow: stay on it.
    if (strokes_done_ + 1 == strokes.size()) break;
    ++strokes_done_;
    points_done_ = 0;
  }
}

void Renderer::restore_overlays() {
  // Put back in reverse order: overlapping overlays restore the oldest pixels last.
  for (auto it = overlays_.rbegin(); it != overlays_.rend(); ++it) {
    it->saved.copyTo(composite_[it->layer](it->rect));
    mark(it->rect);
    delta_rect(it->layer, it->rect);
  }
  overlays_.clear();
}

void Renderer::save_overlay(int layer, cv::Rect rect) {
  rect &= bounds_;
  if (rect.area() <= 0) return;
  overlays_.push_back({layer, rect, composite_[layer](rect).clone()});
  mark(rect);
  delta_rect(layer, rect);  // what is drawn over it next
}

void Renderer::draw_status(const TaskSession& session, cv::Mat& image, int layer) {
  cv::Rect box;
  const Sprite text = status_sprite(session, &box);
  // The sprite's rectangle bounds the strokes (they stand out of the text box by half their
  // thickness); both are put back.
  save_overlay(layer, box | text.rect);
  draw(text, image);
}

void Renderer::render_drawing(const TaskSession& session) {
  const Path& path = *session.path();
  const LayerKey key{&path, path.points.size(), path.name, session.speed(),
                     session.config().zone_half_width_m};
  if (mode_ != Mode::kDrawing || !have_key_ || !(key == key_)) {
    key_ = key;
    have_key_ = true;
    mode_ = Mode::kDrawing;
    draw_static_layer(session, false, layer_[0]);
    draw_static_layer(session, true, layer_[1]);
    rebuild_trace(session);
    shown_ = -1;
  } else if (session.trace_generation() != trace_generation_) {
    rebuild_trace(session);
  } else {
    restore_overlays();
  }
  draw_new_trace(session);

  const int layer = session.background_green() ? 1 : 0;
  if (layer != shown_) mark_full();
  shown_ = layer;
  cv::Mat& image = composite_[layer];
  if (session.pen()) {
    const cv::Point p = to_px(session.pen()->head<2>());
    const bool down = session.status().pen_down;
    const int r = std::max(4, mm_to_px(3));
    save_overlay(layer, circle_rect(p, r + 3));
    cv::circle(image, p, r, down ? pal::kTrace : pal::kMuted, down ? -1 : 2, cv::LINE_AA);
  }
  if (config_.show_status) draw_status(session, image, layer);
  out_ = &image;
}

// ---- sprites: what is drawn over a static layer ------------------------------------------------

Renderer::Sprite Renderer::Sprite::circle(cv::Point c, int r, const cv::Scalar& colour, int thick) {
  Sprite s;
  s.kind = kCircle;
  s.at = c;
  s.size = r;
  s.thickness = thick;
  s.colour = colour;
  // Anti-aliasing reaches about a pixel past the stroke.
  s.rect = circle_rect(c, r + std::max(0, thick) / 2 + 2);
  return s;
}

Renderer::Sprite Renderer::Sprite::arc(cv::Point c, int r, double end_deg, const cv::Scalar& colour,
                                       int thick) {
  Sprite s = circle(c, r, colour, thick);
  s.kind = kArc;
  s.end_deg = end_deg;
  return s;
}

Renderer::Sprite Renderer::Sprite::cross(cv::Point c, int size, const cv::Scalar& colour,
                                         int thick) {
  Sprite s;
  s.kind = kCross;
  s.at = c;
  s.size = size;
  s.thickness = thick;
  s.colour = colour;
  s.rect = circle_rect(c, size / 2 + thick + 2);
  return s;
}

Renderer::Sprite Renderer::Sprite::label(const std::string& text, cv::Point origin, double scale,
                                         const cv::Scalar& colour, int thick) {
  Sprite s;
  s.kind = kText;
  s.at = origin;
  s.text = text;
  s.scale = scale;
  s.thickness = thick;
  s.colour = colour;
  const TextBox b = text_box(text, scale, thick);
  // Hershey strokes stand out of getTextSize's box by up to half their thickness.
  s.rect = inflate(
      cv::Rect(origin.x, origin.y - b.size.height, b.size.width, b.size.height + b.baseline),
      thick + 2);
  return s;
}

bool Renderer::Sprite::operator==(const Sprite& o) const {
  return kind == o.kind && at == o.at && size == o.size && thickness == o.thickness &&
         colour == o.colour && end_deg == o.end_deg && scale == o.scale && text == o.text &&
         rect == o.rect;
}

void Renderer::draw(const Sprite& s, cv::Mat& image) const {
  switch (s.kind) {
    case Sprite::kCircle:
      cv::circle(image, s.at, s.size, s.colour, s.thickness, cv::LINE_AA);
      break;
    case Sprite::kArc:
      cv::ellipse(image, s.at, {s.size, s.size}, -90.0, 0.0, s.end_deg, s.colour, s.thickness,
                  cv::LINE_AA);
      break;
    case Sprite::kCross:
      cv::drawMarker(image, s.at, s.colour, cv::MARKER_CROSS, s.size, s.thickness, cv::LINE_AA);
      break;
    case Sprite::kText:
      cv::putText(image, s.text, s.at, kFont, s.scale, s.colour, s.thickness, cv::LINE_AA);
      break;
  }
}

void Renderer::compose(const cv::Mat& base, bool base_changed, std::vector<Sprite> now) {
  if (base_changed || full_redraw_ || frame_.size() != base.size()) {
    base.copyTo(frame_);
    for (const Sprite& s : now) draw(s, frame_);
    sprites_drawn_ = now.size();
    mark_full();
    delta_reset(2, base);
    for (const Sprite& s : now) delta_rect(2, s.rect);
  } else {
    // Sprites kept from the last frame: the longest common subsequence of the two lists (so a
    // label added in the middle does not make the ones after it "changed", and the kept ones stay
    // in the same order). A sprite that is new, gone, moved or changed puts the static layer back
    // under its old and new rectangles; any sprite meeting a rectangle put back is drawn again,
    // whole, and its own rectangle put back first (so no pixel is blended twice). Sprites are
    // drawn in list order, so every pixel ends as a full redraw would leave it.
    const size_t n = sprites_.size(), m = now.size();
    std::vector<int> lcs((n + 1) * (m + 1), 0);  // lcs[j * (m + 1) + i]: of the suffixes j.., i..
    for (size_t j = n; j-- > 0;)
      for (size_t i = m; i-- > 0;)
        lcs[j * (m + 1) + i] = sprites_[j] == now[i]
                                   ? lcs[(j + 1) * (m + 1) + i + 1] + 1
                                   : std::max(lcs[(j + 1) * (m + 1) + i], lcs[j * (m + 1) + i + 1]);
    std::vector<char> kept_old(n, 0), redraw(m, 1);
    for (size_t j = 0, i = 0; j < n && i < m;) {
      if (sprites_[j] == now[i]) {
        kept_old[j] = 1;
        redraw[i] = 0;
        ++j;
        ++i;
      } else if (lcs[(j + 1) * (m + 1) + i] >= lcs[j * (m + 1) + i + 1]) {
        ++j;
      } else {
        ++i;
      }
    }
    std::vector<cv::Rect> damage;
    auto add = [&](const cv::Rect& r) {
      const cv::Rect c = r & bounds_;
      if (c.area() > 0) damage.push_back(c);
    };
    for (size_t j = 0; j < n; ++j)
      if (!kept_old[j]) add(sprites_[j].rect);
    for (size_t i = 0; i < m; ++i)
      if (redraw[i]) add(now[i].rect);
    for (bool grew = !damage.empty(); grew;) {
      grew = false;
      for (size_t i = 0; i < now.size(); ++i) {
        if (redraw[i]) continue;
        for (size_t d = 0; d < damage.size(); ++d) {
          if ((now[i].rect & damage[d]).area() > 0) {
            redraw[i] = 1;
            add(now[i].rect);
            grew = true;
            break;
          }
        }
      }
    }
    for (const cv::Rect& d : damage) {
      base(d).copyTo(frame_(d));
      mark(d);
      delta_rect(2, d);
    }
    sprites_drawn_ = 0;
    for (size_t i = 0; i < now.size(); ++i) {
      if (!redraw[i]) continue;
      draw(now[i], frame_);
      ++sprites_drawn_;
    }
  }
  sprites_ = std::move(now);
  out_ = &frame_;
}

Renderer::Sprite Renderer::status_sprite(const TaskSession& session, cv::Rect* box) const {
  const Status s = session.status();
  char text[160];
  std::snprintf(text, sizeof text, "%s  %s  %s  t=%.2f s", s.trial_id.c_str(), s.task.c_str(),
                phase_name(s.phase), s.elapsed_s);
  const double scale = font_scale(config_.text_mm * 0.6);
  const int thick = font_thickness(config_.text_mm * 0.6);
  const TextBox b = text_box(text, scale, thick);
  const cv::Point at{10, config_.height_px - 10 - b.size.height - b.baseline};
  if (box) *box = cv::Rect(at.x - 2, at.y - 2, b.size.width + 4, b.size.height + b.baseline + 6);
  return Sprite::label(text, {at.x, at.y + b.size.height}, scale, pal::kMuted, thick);
}

// ---- reaching -----------------------------------------------------------------------------------

void Renderer::render_reaching(const TaskSession& session) {
  if (mode_ != Mode::kReaching) label_choice_.clear();
  const Layout& layout = *session.layout();
  const ReachingRound* round = session.round();
  const size_t active = round && round->started() ? round->active_index() : layout.targets.size();
  const double label_scale = font_scale(config_.text_mm);
  const int label_thick = font_thickness(config_.text_mm);
  const int cue_gap = mm_to_px(5), ring_gap = mm_to_px(11), ring_thick = mm_to_px(4);
  // The static layer: the header and every target but the cued one (they change only when the
  // cue moves on). Over it: the cued target, the labels, the pen, the operator line.
  std::vector<Sprite> base, top;

  label_obstacles_.clear();
  std::vector<LabelRequest> requests;
  std::vector<std::string> texts;
  auto request = [&](cv::Point anchor, int clearance, const std::string& text) {
    const TextBox b = text_box(text, label_scale, label_thick);
    LabelRequest q;
    q.anchor = anchor;
    q.clearance_px = clearance;
    q.size = {b.size.width + 4, b.size.height + b.baseline + 4};
    q.preferred = requests.size() < label_choice_.size() ? label_choice_[requests.size()] : -1;
    requests.push_back(q);
    texts.push_back(text);
  };

  // Header: the cue in words, at the top.
  if (round && round->started()) {
    char h[64];
    if (round->finished())
      std::snprintf(h, sizeof h, "Round complete");
    else
      std::snprintf(h, sizeof h, "Target %d  (%zu / %zu)", round->active_target(), active + 1,
                    layout.targets.size());
    const double s = font_scale(config_.title_mm);
    const int t = font_thickness(config_.title_mm);
    const TextBox b = text_box(h, s, t);
    const cv::Point c{config_.width_px / 2, mm_to_px(config_.title_mm) + b.size.height / 2 + 4};
    base.push_back(
        Sprite::label(h, {c.x - b.size.width / 2, c.y + b.size.height / 2}, s, pal::kText, t));
    label_obstacles_.push_back(inflate(
        cv::Rect(c.x - b.size.width / 2, c.y - b.size.height / 2, b.size.width, b.size.height), 4));
  }

  // The pen's cross and its height readout come first: nothing may cover the pen.
  std::optional<cv::Point> pen_px;
  if (session.pen()) {
    pen_px = to_px(session.pen()->head<2>());
    const int half = std::max(6, mm_to_px(5));
    label_obstacles_.push_back(inflate(circle_rect(*pen_px, half), 2));
  }
  for (size_t i = 0; i < layout.targets.size(); ++i) {
    const Target& t = layout.targets[i];
    const cv::Point c = to_px(t.screen_m);
    const int r = std::max(4, static_cast<int>(std::lround(t.radius_m * config_.px_per_m)));
    const bool cued = i == active && round && !round->finished();
    const int outer = cued ? r + ring_gap + ring_thick : r + 2;
    label_obstacles_.push_back(circle_rect(c, outer + 2));
  }
  if (pen_px) {
    char text[32];
    std::snprintf(text, sizeof text, "z %.0f mm", session.pen()->z() * 1000.0);
    request(*pen_px, std::max(6, mm_to_px(5)), text);
  }
  std::optional<size_t> countdown_label;
  for (size_t i = 0; i < layout.targets.size(); ++i) {
    const Target& t = layout.targets[i];
    const cv::Point c = to_px(t.screen_m);
    const int r = std::max(4, static_cast<int>(std::lround(t.radius_m * config_.px_per_m)));
    const bool cued = i == active && round && !round->finished();
    const int outer = cued ? r + ring_gap + ring_thick : r + 2;
    char text[48];
    std::snprintf(text, sizeof text, "%d  %.0f cm", t.id, t.depth_m * 100.0);
    request(c, outer, text);
    if (cued && round->in_sphere()) {
      char left[16];
      std::snprintf(left, sizeof left, "%.1f s", round->dwell_remaining_s());
      countdown_label = requests.size();
      request(c, outer, left);
    }
  }
  const std::vector<PlacedLabel> placed = place_labels(requests, label_obstacles_, bounds_);
  label_choice_.resize(placed.size());
  label_rects_.clear();
  label_texts_ = texts;
  for (size_t k = 0; k < placed.size(); ++k) {
    label_choice_[k] = placed[k].candidate;
    label_rects_.push_back(placed[k].rect);
  }

  // Targets.
  for (size_t i = 0; i < layout.targets.size(); ++i) {
    const Target& t = layout.targets[i];
    const cv::Point c = to_px(t.screen_m);
    const int r = std::max(4, static_cast<int>(std::lround(t.radius_m * config_.px_per_m)));
    const bool done = round && round->started() && i < active;
    if (i == active && round && !round->finished()) {
      const bool inside = round->in_sphere();
      const cv::Scalar colour = inside ? pal::kInside : pal::kCue;
      top.push_back(Sprite::circle(c, r, colour, -1));
      top.push_back(Sprite::circle(c, r + cue_gap, colour, std::max(2, mm_to_px(1.5))));
      if (inside) {
        // Countdown: the ring empties as the dwell runs.
        const double frac = round->dwell_remaining_s() / std::max(1e-9, round->config().dwell_s);
        top.push_back(
            Sprite::arc(c, r + ring_gap + ring_thick / 2, 360.0 * frac, pal::kInside, ring_thick));
      }
    } else {
      base.push_back(Sprite::circle(c, r, done ? pal::kDone : pal::kMuted, done ? -1 : 2));
    }
  }
  // Labels.
  for (size_t k = 0; k < placed.size(); ++k) {
    const bool big = countdown_label && k == *countdown_label;
    const cv::Scalar colour = big ? pal::kInside : (k == 0 && pen_px ? pal::kMuted : pal::kText);
    const TextBox b = text_box(texts[k], label_scale, label_thick);
    top.push_back(Sprite::label(texts[k],
                                {placed[k].rect.x + 2, placed[k].rect.y + 2 + b.size.height},
                                label_scale, colour, label_thick));
  }
  if (pen_px) {
    const int half = std::max(6, mm_to_px(5));
    top.push_back(Sprite::cross(*pen_px, 2 * half, pal::kTrace, std::max(2, mm_to_px(0.8))));
  }
  if (config_.show_status) top.push_back(status_sprite(session, nullptr));

  const bool base_changed = mode_ != Mode::kReaching || base != reaching_base_sprites_ ||
                            reaching_base_.size() != bounds_.size();
  if (base_changed) {
    detach_shared(reaching_base_);
    reaching_base_.create(config_.height_px, config_.width_px, CV_8UC3);
    reaching_base_.setTo(pal::kWhite);
    for (const Sprite& s : base) draw(s, reaching_base_);
    reaching_base_sprites_ = std::move(base);
  }
  mode_ = Mode::kReaching;
  compose(reaching_base_, base_changed, std::move(top));
}

// ---- calibration --------------------------------------------------------------------------------

const cv::Mat& Renderer::render_calibration(const CalibrationView& view) {
  changed_.clear();
  full_ = false;
  segments_drawn_ = 0;
  sprites_drawn_ = 0;
  const double s = font_scale(config_.text_mm);
  const int t = font_thickness(config_.text_mm);
  const bool base_changed = mode_ != Mode::kCalibration || calibration_key_ != view.targets_m ||
                            calibration_layer_.size() != bounds_.size();
  if (base_changed) {
    mode_ = Mode::kCalibration;
    calibration_key_ = view.targets_m;
    cv::Mat& img = calibration_layer_;
    detach_shared(img);
    img.create(config_.height_px, config_.width_px, CV_8UC3);
    img.setTo(pal::kWhite);
    const int line = std::max(1, mm_to_px(0.4));
    // Horizontal ruler, 300 mm centred, 60 mm above the bottom edge: a tick every mm, longer
    // every 5 and 10 mm, a number every 50 mm. Check it with a steel rule on the screen.
    const double y_m = -config_.height_px / 2.0 / config_.px_per_m + 0.06;
    for (int mm = -150; mm <= 150; ++mm) {
      const int len = mm % 10 == 0 ? mm_to_px(8) : mm % 5 == 0 ? mm_to_px(5) : mm_to_px(3);
      const cv::Point a = to_px({mm * 1e-3, y_m});
      cv::line(img, a, {a.x, a.y - len}, pal::kRuler, line, cv::LINE_8);
      if (mm % 50 == 0)
        centred_text(img, std::to_string(mm + 150), {a.x, a.y + mm_to_px(6)}, s, pal::kText, t);
    }
    text_at(img, "mm", to_px({0.158, y_m + 0.004}), s, pal::kText, t);
    // Vertical ruler, 200 mm, 40 mm from the left edge.
    const double x_m = -config_.width_px / 2.0 / config_.px_per_m + 0.04;
    for (int mm = -100; mm <= 100; ++mm) {
      const int len = mm % 10 == 0 ? mm_to_px(8) : mm % 5 == 0 ? mm_to_px(5) : mm_to_px(3);
      const cv::Point a = to_px({x_m, mm * 1e-3});
      cv::line(img, a, {a.x + len, a.y}, pal::kRuler, line, cv::LINE_8);
      if (mm % 50 == 0)
        text_at(img, std::to_string(mm + 100), {a.x + mm_to_px(10), a.y - mm_to_px(3)}, s,
                pal::kText, t);
    }
    // A 100 mm square at the centre: both sides should measure 100 mm.
    cv::rectangle(img, to_px({-0.05, 0.05}), to_px({0.05, -0.05}), pal::kMuted, line, cv::LINE_8);
    centred_text(img, "100 x 100 mm", to_px({0.0, 0.0}), s, pal::kMuted, t);
    // The known points, labelled with their screen coordinates.
    for (size_t i = 0; i < view.targets_m.size(); ++i) {
      const cv::Point c = to_px(view.targets_m[i]);
      const int arm = mm_to_px(8);
      cv::line(img, {c.x - arm, c.y}, {c.x + arm, c.y}, pal::kRuler, line, cv::LINE_AA);
      cv::line(img, {c.x, c.y - arm}, {c.x, c.y + arm}, pal::kRuler, line, cv::LINE_AA);
      cv::circle(img, c, mm_to_px(4), pal::kRuler, line, cv::LINE_AA);
      char text[64];
      std::snprintf(text, sizeof text, "P%zu (%+.0f, %+.0f) mm", i + 1, view.targets_m[i].x() * 1e3,
                    view.targets_m[i].y() * 1e3);
      const TextBox b = text_box(text, s, t);
      const bool left = view.targets_m[i].x() > 0.0;
      text_at(img, text, {left ? c.x - arm - 6 - b.size.width : c.x + arm + 6, c.y + mm_to_px(4)},
              s, pal::kText, t);
    }
  }
  // Over the rulers and points: the active point's circle and hold ring, the points taken, the
  // pen, the instruction.
  std::vector<Sprite> top;
  if (view.active < view.targets_m.size()) {
    const cv::Point c = to_px(view.targets_m[view.active]);
    const int r = mm_to_px(7);
    top.push_back(Sprite::circle(c, r, pal::kCue, std::max(2, mm_to_px(1.2))));
    if (view.hold_progress > 0.0)
      top.push_back(Sprite::arc(c, r + mm_to_px(3), 360.0 * std::min(1.0, view.hold_progress),
                                pal::kInside, mm_to_px(2)));
  }
  for (size_t i = 0; i < std::min(view.active, view.targets_m.size()); ++i)
    top.push_back(Sprite::circle(to_px(view.targets_m[i]), mm_to_px(2), pal::kInside, -1));
  if (view.pen_m)
    top.push_back(
        Sprite::cross(to_px(*view.pen_m), mm_to_px(10), pal::kCue, std::max(1, mm_to_px(0.6))));
  if (!view.instruction.empty()) {
    const TextBox b = text_box(view.instruction, s, t);
    top.push_back(
        Sprite::label(view.instruction,
                      {config_.width_px / 2 - b.size.width / 2, mm_to_px(12) + b.size.height / 2},
                      s, pal::kText, t));
  }
  compose(calibration_layer_, base_changed, std::move(top));
  return frame_;
}

}  // namespace ceac::tasks
