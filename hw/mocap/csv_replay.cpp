#include "mocap/csv_replay.hpp"

#include <sstream>
#include <thread>

#include "util/clock.hpp"
#include "util/csv.hpp"

namespace ceac::hw::mocap {

CsvReplaySource::CsvReplaySource(const std::string& file, CsvReplayOptions options)
    : options_(options) {
  const util::CsvTable t = util::read_csv(file);
  const size_t ct = t.require("t_s"), cx = t.require("pen_x"), cy = t.require("pen_y"),
               cz = t.require("pen_z");
  const auto cv = t.find("pen_valid"), ctr = t.find("trunk_deg"), csh = t.find("shoulder_deg"),
             cel = t.find("elbow_deg");
  for (size_t r = 0; r < t.rows.size(); ++r) {
    Row row;
    row.t_s = t.number(r, ct);
    if (!rows_.empty() && row.t_s < rows_.back().t_s)
      throw util::CsvError(t.where(r, ct) + ": t_s goes backwards");
    row.sample.pen_m = {t.number(r, cx), t.number(r, cy), t.number(r, cz)};
    row.sample.pen_valid = cv ? t.number(r, *cv) != 0.0 : true;
    if (ctr) row.sample.trunk_deg = t.number(r, *ctr);
    if (csh) row.sample.shoulder_deg = t.number(r, *csh);
    if (cel) row.sample.elbow_deg = t.number(r, *cel);
    rows_.push_back(row);
  }
  if (rows_.empty()) throw util::CsvError(file + ": no frames");
  // Looped, a file whose rows share one t_s has no timing: every lap would go out at once,
  // forever, flooding the DDS domain. No rate is invented for it (a constant t_s column is a
  // broken export, e.g. a wrong column or unit): the researcher is told which file.
  if (options_.loop && !(rows_.back().t_s > rows_.front().t_s)) {
    std::ostringstream what;
    what << file << ": --loop needs rows that span time, but t_s is " << rows_.front().t_s
         << " in all " << rows_.size()
         << " rows (a span of 0 s would replay the file without pause)";
    throw util::CsvError(what.str());
  }
}

std::optional<MocapSample> CsvReplaySource::next(double timeout_s) {
  if (index_ >= rows_.size()) {
    if (!options_.loop) return std::nullopt;
    index_ = 0;
    // Time goes on: the next lap starts one mean row period after the last row. Rebasing each
    // lap on the wall clock made the times jump back at the wrap, and a pacer that scales them
    // (ceac-mocap --speed 2) then let half a lap out at once.
    const double span_s = rows_.back().t_s - rows_.front().t_s;
    lap_offset_s_ += span_s + span_s / static_cast<double>(rows_.size() - 1);
  }
  const Row& row = rows_[index_];
  if (base_mono_ns_ == 0) {
    base_mono_ns_ = util::monotonic_ns();
    base_wall_ns_ = util::wall_ns();
    base_t_s_ = row.t_s;
  }
  const int64_t offset_ns = util::s_to_ns(row.t_s - base_t_s_ + lap_offset_s_);
  if (options_.realtime) {
    const int64_t wait_ns = base_mono_ns_ + offset_ns - util::monotonic_ns();
    if (wait_ns > util::s_to_ns(timeout_s)) {
      std::this_thread::sleep_for(std::chrono::nanoseconds(util::s_to_ns(timeout_s)));
      return std::nullopt;
    }
    if (wait_ns > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait_ns));
  }
  MocapSample s = row.sample;
  s.frame = frame_++;
  s.sample_time_ns = base_wall_ns_ + offset_ns;
  ++index_;
  return s;
}

}  // namespace ceac::hw::mocap
