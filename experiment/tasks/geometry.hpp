#pragma once
// Drawing-task geometry: a path is a polyline in metres in the screen frame (origin at the screen
// centre, x right, y up), first point = start. The queries the task server needs per pen sample:
// distance to the path, tolerance-zone membership, and the start line through the first point.
#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

namespace ceac::tasks {

class TaskFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A named point shown beside the path (the line task's A, B, B').
struct PathMark {
  std::string label;
  Eigen::Vector2d point_m{0, 0};
};

struct Path {
  std::string name;                     ///< file stem, e.g. "experimental_large"
  std::vector<Eigen::Vector2d> points;  ///< polyline (m); points[0] is the start
  bool closed = false;                  ///< last point coincides with the first
  std::vector<PathMark> marks;          ///< optional labels (column `mark`)

  double length_m() const;
  /// Axis-aligned bounding box size (m): width, height.
  Eigen::Vector2d extent_m() const;
};

/// Parses CSV text with columns x,y (metres) and optional `mark` (a label shown at that point) and
/// `role` (`path`, the default, or `mark`: a labelled point that is not on the path). Throws
/// TaskFileError (util::CsvError text: "<source>:<line>:<col>: ...") for bad numbers, fewer than
/// 2 points, repeated points, or a role other than path / mark.
Path parse_path(const std::string& csv_text, const std::string& source);
/// Whole file as text; throws TaskFileError "<file>: cannot open <what> file".
std::string read_text_file(const std::string& file, const char* what);
/// Reads a path file; the path's name is the file stem.
Path load_path(const std::string& file);

struct Projection {
  double distance_m = 0.0;        ///< Euclidean distance point -> polyline (m)
  Eigen::Vector2d closest{0, 0};  ///< closest point on the polyline
  size_t segment = 0;             ///< index of the segment holding it
  double arc_m = 0.0;             ///< arc length from the start to the closest point (m)
};

/// Closest point of the polyline to `p` (O(segments); ~600 segments per path).
Projection project(const Path& path, const Eigen::Vector2d& p);
/// Closest point of the part of the polyline between arc lengths from_m and to_m: where a path
/// runs over itself (an out-and-back line), the part the pen is drawing now. Points no more than
/// tie_m farther than the closest count as equally close; the first along the path wins.
Projection project_within(const Path& path, const Eigen::Vector2d& p, double from_m, double to_m,
                          double tie_m = 0.0);
/// Arc length at each point of the path (m): the index project_within() uses to visit only the
/// segments inside its window.
std::vector<double> segment_start_arcs(const Path& path);
/// project_within() over the segments inside the window only; `arcs` from segment_start_arcs().
Projection project_within(const Path& path, const std::vector<double>& arcs,
                          const Eigen::Vector2d& p, double from_m, double to_m, double tie_m = 0.0);
inline double distance_to_path(const Path& path, const Eigen::Vector2d& p) {
  return project(path, p).distance_m;
}
/// Inside the tolerance zone: distance to the path <= zone_half_width_m (1 cm in the paper).
inline bool in_zone(const Path& path, const Eigen::Vector2d& p, double zone_half_width_m) {
  return distance_to_path(path, p) <= zone_half_width_m;
}

/// The point at arc length `arc_m` from the start (clamped to the path), e.g. for a simulated pen.
Eigen::Vector2d point_at(const Path& path, double arc_m);

/// The start line: through the first point, perpendicular to the first segment.
struct StartLine {
  Eigen::Vector2d origin{0, 0};     ///< the first point of the path
  Eigen::Vector2d direction{1, 0};  ///< unit vector along the first segment (drawing direction)

  /// Signed distance of `p` from the line (m): > 0 beyond it, in the drawing direction.
  double signed_distance(const Eigen::Vector2d& p) const { return (p - origin).dot(direction); }
  /// True if the step a -> b crosses the line from behind (<= 0) to beyond (> 0).
  bool crossed_forward(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    return signed_distance(a) <= 0.0 && signed_distance(b) > 0.0;
  }
  /// True if the step a -> b crosses the line from beyond to behind (the return of a contour).
  bool crossed_backward(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    return signed_distance(a) > 0.0 && signed_distance(b) <= 0.0;
  }
  /// The two end points of the drawn line, `half_length_m` each side of the origin.
  std::pair<Eigen::Vector2d, Eigen::Vector2d> ends(double half_length_m) const;
};

StartLine start_line(const Path& path);

/// Pen down: the pen tip within `threshold_m` (2 mm in the paper) of the surface (z = 0).
inline bool pen_down(double z_m, double threshold_m = 0.002) { return z_m <= threshold_m; }

}  // namespace ceac::tasks
