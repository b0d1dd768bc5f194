#pragma once
// The participant's screen, drawn with OpenCV from a TaskSession: the drawing frame (path, its
// tolerance zone, green / white background, the pen-down trace, the speed instruction above the
// path, end and A / B / B' marks) and the reaching frame (targets with their number and depth, the
// cued one, the countdown), and the calibration screen (rulers, targets at known millimetres).
//
// Cost per frame does not grow with the trial: the static layer of each background (band, path,
// marks, text) is drawn once per path; the trace is drawn segment by segment onto a persistent
// copy of each layer; the pen (and the operator line, if shown) are overlays whose pixels are put
// back before the next frame. The reaching and calibration frames are a static layer (header and
// the targets not cued; rulers and points) drawn once per state of the round, with sprites over
// it (the cued target and its countdown, labels, pen, instruction): only the sprites that changed,
// and those they touch, are drawn again, on the layer's pixels put back under them.
// changed() lists what a frame changed, for a partial upload; take_delta() what changed in each of
// the renderer's images since it was last called, for the recorder's copy of the screen.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tasks/screen_delta.hpp"
#include "tasks/session.hpp"

namespace ceac::tasks {

/// Where the screen frame (m, origin at the screen centre, y up) lands in the image.
struct DisplayConfig {
  int width_px = 1280;  ///< image width (px)
  int height_px = 720;  ///< image height (px)
  /// Scale (px per m). The paper's 42-inch 16:9 screen is 0.930 m wide: 1920 px -> 2064 px/m;
  /// at 1280 px wide the same physical layout is 1376 px/m.
  double px_per_m = 1376.0;
  /// Operator line (trial, phase, timer) on the participant's screen. Off: the operator reads
  /// it in the log / ceac monitor; a running timer in view changes how people draw.
  bool show_status = false;
  double text_mm = 7.0;    ///< cap height of labels and instructions (mm on the screen)
  double title_mm = 12.0;  ///< cap height of the speed instruction and the reaching header (mm)
};

/// The colours used (BGR), public so that tests can compute their contrast.
namespace palette {
inline const cv::Scalar kWhite(255, 255, 255);
inline const cv::Scalar kGreen(140, 230, 140);  ///< in-zone background
/// Tolerance band, opaque: WCAG contrast 5.2:1 on white, 3.4:1 on green, 4.1:1 to the trace.
inline const cv::Scalar kBand(125, 110, 100);
inline const cv::Scalar kPathLine(255, 255, 255);  ///< centre line, on the band
inline const cv::Scalar kTrace(0, 0, 0);           ///< the participant's trace
inline const cv::Scalar kStartCore(0, 215, 255);   ///< start line: yellow core ...
inline const cv::Scalar kOutline(0, 0, 0);         ///< ... on a black outline
inline const cv::Scalar kText(20, 20, 20);
inline const cv::Scalar kMuted(90, 90, 90);
inline const cv::Scalar kCue(0, 110, 230);     ///< active target (orange)
inline const cv::Scalar kInside(40, 150, 40);  ///< pen inside the target sphere (green)
inline const cv::Scalar kDone(200, 200, 200);
inline const cv::Scalar kRuler(0, 0, 0);
}  // namespace palette

/// WCAG 2 relative luminance of an sRGB colour given as BGR 0..255.
double relative_luminance(const cv::Scalar& bgr);
/// WCAG 2 contrast ratio (1..21).
double contrast_ratio(const cv::Scalar& a, const cv::Scalar& b);

/// A label to place next to an anchor (a target, the pen), clear of obstacles and other labels.
struct LabelRequest {
  cv::Point anchor;
  int clearance_px = 0;  ///< keep the label at least this far from the anchor
  cv::Size size;
  int preferred = -1;  ///< candidate tried first (the last frame's: labels do not jump)
};
struct PlacedLabel {
  cv::Rect rect;
  int candidate = -1;  ///< -1: no free place was found (then rect overlaps something)
};
/// Places labels in order, each at the first of its candidate positions (8 directions, at growing
/// distances) inside `bounds` that meets no obstacle and no label placed before it.
std::vector<PlacedLabel> place_labels(const std::vector<LabelRequest>& requests,
                                      const std::vector<cv::Rect>& obstacles, cv::Rect bounds);

/// What the calibration screen shows.
struct CalibrationView {
  std::vector<Eigen::Vector2d> targets_m;  ///< known points (m, screen frame)
  size_t active = 0;                       ///< the target to touch now (>= size: none)
  double hold_progress = 0.0;              ///< 0..1 of the hold at the active target
  std::string instruction;                 ///< one line for the operator, at the top
  std::optional<Eigen::Vector2d> pen_m;    ///< the pen mapped through the current fit, if any
};

class Renderer {
 public:
  explicit Renderer(DisplayConfig config = {});

  /// Draws the current frame of `session`; the image is the renderer's and stays valid (and
  /// unchanged) until the next call.
  const cv::Mat& render(const TaskSession& session);
  /// As above, copied into `image`.
  void render(const TaskSession& session, cv::Mat& image);
  const cv::Mat& render_calibration(const CalibrationView& view);

  /// Regions of the image the last render changed; one full-image rect after a background
  /// change, a new path or task.
  const std::vector<cv::Rect>& changed() const { return changed_; }
  bool full_frame_changed() const { return full_; }
  /// What changed in each canvas since the last call (over every render in between), and the
  /// canvas the last frame shows; the rectangles' pixels are to be read before the next render.
  /// Canvases: 0 / 1 the drawing frame on white / green, 2 reaching and calibration, 3 blank.
  /// Not taken, the list of a canvas collapses into one whole-frame rectangle at 64 entries.
  ScreenDelta take_delta();
  /// Trace segments drawn by the last render (incremental: the new ones only).
  size_t segments_drawn() const { return segments_drawn_; }
  /// Reaching / calibration: sprites drawn by the last render (the changed ones and those they
  /// touch; all of them after a change of the static layer).
  size_t sprites_drawn() const { return sprites_drawn_; }
  /// Reaching / calibration: the whole frame every time (static layer copied, every sprite
  /// drawn), the reference the incremental frame is tested against and the bench's baseline.
  void set_full_redraw(bool on) { full_redraw_ = on; }

  /// Reaching: the labels of the last frame and what they had to keep clear of (pen, rings,
  /// header), for tests.
  const std::vector<cv::Rect>& label_rects() const { return label_rects_; }
  const std::vector<cv::Rect>& label_obstacles() const { return label_obstacles_; }
  const std::vector<std::string>& label_texts() const { return label_texts_; }

  cv::Point to_px(const Eigen::Vector2d& screen_m) const;
  Eigen::Vector2d to_screen_m(const cv::Point2d& px) const;
  int mm_to_px(double mm) const;
  /// Font scale of FONT_HERSHEY_SIMPLEX whose capital letters are `mm` tall on the screen.
  double font_scale(double mm) const;
  int font_thickness(double mm) const;
  const DisplayConfig& config() const { return config_; }

 private:
  enum class Mode { kNone, kBlank, kDrawing, kReaching, kCalibration };
  struct Overlay {
    int layer;
    cv::Rect rect;
    cv::Mat saved;
  };

  void render_drawing(const TaskSession& session);
  void render_reaching(const TaskSession& session);
  void render_blank();

  /// One primitive drawn over a static layer; `rect` bounds every pixel it can touch.
  struct Sprite {
    enum Kind { kCircle, kArc, kCross, kText } kind = kCircle;
    cv::Point at;  ///< centre; for text the baseline origin (as cv::putText)
    int size = 0;  ///< radius; marker size for the cross
    int thickness = 1;
    cv::Scalar colour;
    double end_deg = 0.0;  ///< arc: from 12 o'clock, clockwise
    double scale = 1.0;    ///< text: font scale
    std::string text;
    cv::Rect rect;
    static Sprite circle(cv::Point c, int r, const cv::Scalar& colour, int thick);
    static Sprite arc(cv::Point c, int r, double end_deg, const cv::Scalar& colour, int thick);
    static Sprite cross(cv::Point c, int size, const cv::Scalar& colour, int thick);
    static Sprite label(const std::string& text, cv::Point origin, double scale,
                        const cv::Scalar& colour, int thick);
    bool operator==(const Sprite& o) const;
  };
  void draw(const Sprite& sprite, cv::Mat& image) const;
  /// frame_ = `base` with the sprites `now` over it, drawing only what differs from the last
  /// frame's sprites (everything if `base_changed`).
  void compose(const cv::Mat& base, bool base_changed, std::vector<Sprite> now);
  /// The operator line; `box` gets the rectangle it covers.
  Sprite status_sprite(const TaskSession& session, cv::Rect* box) const;
  void draw_static_layer(const TaskSession& session, bool green, cv::Mat& image);
  void rebuild_trace(const TaskSession& session);
  void draw_new_trace(const TaskSession& session);
  void restore_overlays();
  /// Saves the pixels under `rect` of composite `layer`, for restore_overlays().
  void save_overlay(int layer, cv::Rect rect);
  void draw_status(const TaskSession& session, cv::Mat& image, int layer);
  void mark(cv::Rect rect);
  void mark_full();
  /// The delta: `canvas` became a copy of `source` / its `rect` was drawn.
  void delta_reset(int canvas, const cv::Mat& source);
  void delta_rect(int canvas, cv::Rect rect);
  /// Before `image` is written again: if a delta not yet taken (or its taker) still holds it as
  /// a reset source, this renderer's own pending reset of it is replaced by a whole-frame
  /// rectangle, and `image` is left to the holder (a fresh buffer is made on the next create).
  void detach_shared(cv::Mat& image);

  DisplayConfig config_;
  double cap_px_at_scale1_ = 22.0;  // Hershey simplex cap height at scale 1 (measured)
  cv::Rect bounds_;
  Mode mode_ = Mode::kNone;

  struct LayerKey {
    const Path* path = nullptr;
    size_t points = 0;
    std::string name, speed;
    double zone_m = 0;
    bool operator==(const LayerKey& o) const {
      return path == o.path && points == o.points && name == o.name && speed == o.speed &&
             zone_m == o.zone_m;
    }
  };
  LayerKey key_;
  bool have_key_ = false;
  cv::Mat layer_[2];      // static: [0] white, [1] green
  cv::Mat composite_[2];  // static + trace
  uint64_t trace_generation_ = ~0ull;
  size_t strokes_done_ = 0, points_done_ = 0;  // trace drawn up to (stroke, point)
  int shown_ = -1;                             // composite shown by the last frame
  std::vector<Overlay> overlays_;

  cv::Mat frame_;  // reaching / calibration frames
  cv::Mat blank_;  // the blank frame (never written once made: a reset source)
  bool full_redraw_ = false;
  std::vector<Sprite> sprites_;  // over frame_'s static layer in the last frame
  size_t sprites_drawn_ = 0;
  cv::Mat reaching_base_;
  std::vector<Sprite> reaching_base_sprites_;  // what reaching_base_ shows
  cv::Mat calibration_layer_;
  std::vector<Eigen::Vector2d> calibration_key_;
  std::vector<int> label_choice_;  // reaching: last candidate per label
  std::vector<cv::Rect> label_rects_, label_obstacles_;
  std::vector<std::string> label_texts_;

  const cv::Mat* out_ = nullptr;
  std::vector<cv::Rect> changed_;
  bool full_ = false;
  size_t segments_drawn_ = 0;
  ScreenDelta delta_;
};

}  // namespace ceac::tasks
