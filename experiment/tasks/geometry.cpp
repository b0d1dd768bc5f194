#include "tasks/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "util/csv.hpp"

namespace ceac::tasks {

double Path::length_m() const {
  double total = 0.0;
  for (size_t i = 1; i < points.size(); ++i) total += (points[i] - points[i - 1]).norm();
  return total;
}

Eigen::Vector2d Path::extent_m() const {
  Eigen::Vector2d lo = points.front(), hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return hi - lo;
}

Path parse_path(const std::string& csv_text, const std::string& source) {
  Path path;
  try {
    const util::CsvTable table = util::parse_csv(csv_text, source);
    const size_t cx = table.require("x"), cy = table.require("y");
    const std::optional<size_t> cmark = table.find("mark"), crole = table.find("role");
    for (size_t r = 0; r < table.rows.size(); ++r) {
      const Eigen::Vector2d p(table.number(r, cx), table.number(r, cy));
      const std::string role = crole ? table.rows[r][*crole] : std::string();
      if (!role.empty() && role != "path" && role != "mark")
        throw TaskFileError(table.where(r, *crole) + ": role '" + role + "' is not path or mark");
      if (cmark && !table.rows[r][*cmark].empty()) path.marks.push_back({table.rows[r][*cmark], p});
      if (role == "mark") continue;
      // A repeated point makes a zero-length segment: no direction for the start line, and
      // usually a copy-paste error in a hand-edited file.
      if (!path.points.empty() && (p - path.points.back()).norm() < 1e-9)
        throw TaskFileError(table.where(r, cx) + ": point repeats the previous one");
      path.points.push_back(p);
    }
    if (path.points.size() < 2)
      throw TaskFileError(source + ": a path needs at least 2 points, found " +
                          std::to_string(path.points.size()));
  } catch (const util::CsvError& e) {
    throw TaskFileError(e.what());
  }
  path.closed = path.points.size() > 2 && (path.points.front() - path.points.back()).norm() < 1e-6;
  path.name = std::filesystem::path(source).stem().string();
  return path;
}

std::string read_text_file(const std::string& file, const char* what) {
  // A FIFO or a device (a command naming /dev/zero) would block or never end the read.
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw TaskFileError(file + ": cannot open " + std::string(what) + " file");
  if (!std::filesystem::is_regular_file(file, ec))
    throw TaskFileError(file + ": not a regular file (a " + std::string(what) + " file must be)");
  if (std::filesystem::file_size(file, ec) > (64u << 20))
    throw TaskFileError(file + ": larger than 64 MiB, not a " + std::string(what) + " file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw TaskFileError(file + ": cannot open " + what + " file");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

Path load_path(const std::string& file) { return parse_path(read_text_file(file, "path"), file); }

Projection project(const Path& path, const Eigen::Vector2d& p) {
  return project_within(path, p, -std::numeric_limits<double>::infinity(),
                        std::numeric_limits<double>::infinity());
}

namespace {
// Segment i (from arc_m, length len_m) clipped to [from_m, to_m]: replaces `best` if clearly
// closer (by more than tie_m; segments come in arc order, so ties keep the first).
void consider_segment(const Path& path, size_t i, double arc_m, double len_m,
                      const Eigen::Vector2d& p, double from_m, double to_m, double tie_m,
                      Projection& best) {
  if (arc_m + len_m < from_m || arc_m > to_m || len_m <= 0.0) return;
  const Eigen::Vector2d& a = path.points[i];
  const Eigen::Vector2d ab = path.points[i + 1] - a;
  const double lo = std::max(0.0, (from_m - arc_m) / len_m);
  const double hi = std::min(1.0, (to_m - arc_m) / len_m);
  const double u = std::clamp((p - a).dot(ab) / (len_m * len_m), lo, hi);
  const Eigen::Vector2d q = a + u * ab;
  const double d = (p - q).norm();
  if (d < best.distance_m - tie_m) {
    best.distance_m = d;
    best.closest = q;
    best.segment = i;
    best.arc_m = arc_m + u * len_m;
  }
}

Projection none() {
  Projection p;
  p.distance_m = std::numeric_limits<double>::infinity();
  return p;
}
}  // namespace

Projection project_within(const Path& path, const Eigen::Vector2d& p, double from_m, double to_m,
                          double tie_m) {
  Projection best = none();
  double arc = 0.0;
  for (size_t i = 0; i + 1 < path.points.size(); ++i) {
    const double len = (path.points[i + 1] - path.points[i]).norm();
    consider_segment(path, i, arc, len, p, from_m, to_m, tie_m, best);
    arc += len;
  }
  return best;
}

std::vector<double> segment_start_arcs(const Path& path) {
  std::vector<double> arcs;
  double arc = 0.0;
  for (size_t i = 0; i + 1 < path.points.size(); ++i) {
    arcs.push_back(arc);
    arc += (path.points[i + 1] - path.points[i]).norm();
  }
  arcs.push_back(arc);  // the end
  return arcs;
}

Projection project_within(const Path& path, const std::vector<double>& arcs,
                          const Eigen::Vector2d& p, double from_m, double to_m, double tie_m) {
  Projection best = none();
  if (arcs.size() != path.points.size()) return project_within(path, p, from_m, to_m, tie_m);
  // The first segment that ends at or after from_m, then on until one starts after to_m.
  size_t i = static_cast<size_t>(std::lower_bound(arcs.begin() + 1, arcs.end(), from_m) -
                                 (arcs.begin() + 1));
  for (; i + 1 < path.points.size() && arcs[i] <= to_m; ++i)
    consider_segment(path, i, arcs[i], arcs[i + 1] - arcs[i], p, from_m, to_m, tie_m, best);
  return best;
}

Eigen::Vector2d point_at(const Path& path, double arc_m) {
  if (arc_m <= 0.0) return path.points.front();
  for (size_t i = 0; i + 1 < path.points.size(); ++i) {
    const double len = (path.points[i + 1] - path.points[i]).norm();
    if (arc_m <= len) return path.points[i] + (path.points[i + 1] - path.points[i]) * (arc_m / len);
    arc_m -= len;
  }
  return path.points.back();
}

std::pair<Eigen::Vector2d, Eigen::Vector2d> StartLine::ends(double half_length_m) const {
  const Eigen::Vector2d normal(-direction.y(), direction.x());
  return {origin - half_length_m * normal, origin + half_length_m * normal};
}

StartLine start_line(const Path& path) {
  StartLine line;
  line.origin = path.points.front();
  line.direction = (path.points[1] - path.points[0]).normalized();
  return line;
}

}  // namespace ceac::tasks
