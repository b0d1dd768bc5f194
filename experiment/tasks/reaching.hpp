#pragma once
// Reaching task: nine cylindrical targets cued one at a time in a fixed sequence. The pen tip must
// enter a 1 cm-radius sphere on the active target and stay 2 s (the countdown); leaving resets the
// countdown; after the dwell the next target is cued; the round ends after the last target.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "tasks/geometry.hpp"

namespace ceac::tasks {

struct Target {
  int id = 0;                      ///< number shown on screen (1..9)
  Eigen::Vector2d screen_m{0, 0};  ///< cylinder axis on the screen (m, screen frame)
  double depth_m = 0.0;            ///< height of the cylinder top above the screen (m)
  double radius_m = 0.02;          ///< cylinder radius (m), for drawing only
  /// Centre of the tolerance sphere: the cylinder top, in the pen frame (x, y, z off the screen).
  Eigen::Vector3d centre_m() const { return {screen_m.x(), screen_m.y(), depth_m}; }
};

struct Layout {
  std::string name;             ///< file stem, e.g. "reaching_main"
  std::vector<Target> targets;  ///< in cue order
};

/// CSV columns target,x,y,depth_m[,radius_m]; rows in cue order. Throws TaskFileError with
/// file:line:col for bad cells, duplicate ids, negative depths or an empty layout.
Layout parse_layout(const std::string& csv_text, const std::string& source);
Layout load_layout(const std::string& file);

struct ReachingConfig {
  double sphere_radius_m = 0.01;  ///< tolerance sphere radius around the target top (m)
  double dwell_s = 2.0;           ///< time to stay inside the sphere (s)
};

enum class ReachingEvent { kNone, kEntered, kLeft, kAcquired, kFinished };

class ReachingRound {
 public:
  ReachingRound(const Layout& layout, ReachingConfig config = {});

  /// Cues the first target at t_ns.
  void start(int64_t t_ns);
  /// The pen was not seen (untracked frames, a gap in time): the dwell inside the sphere must be
  /// observed again, from the next frame on.
  void lose_track() { inside_ = false; }
  /// One pen-tip sample (x, y on the screen, z off it, m). kFinished replaces kAcquired for the
  /// last target.
  ReachingEvent update(int64_t t_ns, const Eigen::Vector3d& pen);

  bool started() const { return started_; }
  bool finished() const { return index_ >= layout_.targets.size(); }
  size_t active_index() const { return index_; }  ///< cue position 0..n-1; n once finished
  int active_target() const;                      ///< target id, 0 when none
  bool in_sphere() const { return inside_; }
  double dwell_remaining_s() const;  ///< countdown; dwell_s when outside
  double distance_to_target_m() const { return distance_m_; }
  /// Time from the first cue to the stable contact (entry of the final dwell) with the last target.
  double completion_s() const { return (contact_last_ns_ - start_ns_) * 1e-9; }
  int64_t start_ns() const { return start_ns_; }
  const Layout& layout() const { return layout_; }
  const ReachingConfig& config() const { return config_; }

 private:
  const Layout& layout_;
  ReachingConfig config_;
  bool started_ = false;
  size_t index_ = 0;
  bool inside_ = false;
  int64_t enter_ns_ = 0, now_ns_ = 0, start_ns_ = 0, contact_last_ns_ = 0;
  double distance_m_ = 0.0;
};

}  // namespace ceac::tasks
