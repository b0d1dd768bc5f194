#include "tasks/reaching.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include "util/csv.hpp"

namespace ceac::tasks {

Layout parse_layout(const std::string& csv_text, const std::string& source) {
  Layout layout;
  try {
    const util::CsvTable table = util::parse_csv(csv_text, source);
    const size_t c_id = table.require("target"), c_x = table.require("x"), c_y = table.require("y"),
                 c_depth = table.require("depth_m");
    const auto c_radius = table.find("radius_m");
    std::set<int> seen;
    for (size_t r = 0; r < table.rows.size(); ++r) {
      Target t;
      const double id = table.number(r, c_id);
      if (id != static_cast<int>(id) || id < 1)
        throw TaskFileError(table.where(r, c_id) + ": target id must be a positive integer");
      t.id = static_cast<int>(id);
      if (!seen.insert(t.id).second)
        throw TaskFileError(table.where(r, c_id) + ": target " + std::to_string(t.id) +
                            " listed twice");
      t.screen_m = {table.number(r, c_x), table.number(r, c_y)};
      t.depth_m = table.number(r, c_depth);
      if (t.depth_m < 0)
        throw TaskFileError(table.where(r, c_depth) + ": depth must be >= 0 (m above the screen)");
      if (c_radius) {
        t.radius_m = table.number(r, *c_radius);
        if (t.radius_m <= 0)
          throw TaskFileError(table.where(r, *c_radius) + ": radius must be > 0");
      }
      layout.targets.push_back(t);
    }
  } catch (const util::CsvError& e) {
    throw TaskFileError(e.what());
  }
  if (layout.targets.empty()) throw TaskFileError(source + ": layout has no targets");
  layout.name = std::filesystem::path(source).stem().string();
  return layout;
}

Layout load_layout(const std::string& file) {
  return parse_layout(read_text_file(file, "layout"), file);
}

ReachingRound::ReachingRound(const Layout& layout, ReachingConfig config)
    : layout_(layout), config_(config) {}

void ReachingRound::start(int64_t t_ns) {
  started_ = true;
  index_ = 0;
  inside_ = false;
  start_ns_ = now_ns_ = t_ns;
}

int ReachingRound::active_target() const {
  return started_ && !finished() ? layout_.targets[index_].id : 0;
}

double ReachingRound::dwell_remaining_s() const {
  if (!inside_) return config_.dwell_s;
  return std::max(0.0, config_.dwell_s - (now_ns_ - enter_ns_) * 1e-9);
}

ReachingEvent ReachingRound::update(int64_t t_ns, const Eigen::Vector3d& pen) {
  if (!started_ || finished()) return ReachingEvent::kNone;
  now_ns_ = t_ns;
  distance_m_ = (pen - layout_.targets[index_].centre_m()).norm();
  const bool inside = distance_m_ <= config_.sphere_radius_m;
  if (inside && !inside_) {
    inside_ = true;
    enter_ns_ = t_ns;
    // An entry can complete a zero-length dwell at once (dwell_s = 0): fall through.
    if (config_.dwell_s > 0) return ReachingEvent::kEntered;
  }
  if (!inside && inside_) {
    inside_ = false;  // leaving resets the countdown
    return ReachingEvent::kLeft;
  }
  if (inside_ && (t_ns - enter_ns_) * 1e-9 >= config_.dwell_s) {
    contact_last_ns_ = enter_ns_;
    inside_ = false;
    ++index_;
    if (!finished()) distance_m_ = (pen - layout_.targets[index_].centre_m()).norm();
    return finished() ? ReachingEvent::kFinished : ReachingEvent::kAcquired;
  }
  return ReachingEvent::kNone;
}

}  // namespace ceac::tasks
