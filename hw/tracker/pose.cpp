#include "tracker/pose.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "kinematics/trunk_angle.hpp"
#include "util/clock.hpp"
#include "util/csv.hpp"

namespace ceac::hw {

const char* to_string(Rejection r) {
  switch (r) {
    case Rejection::kUnparsable:
      return "rejected_unparsable";
    case Rejection::kNonFinite:
      return "rejected_non_finite";
    case Rejection::kDegenerateQuaternion:
      return "rejected_degenerate_quaternion";
    case Rejection::kTimeBackwards:
      return "rejected_time_backwards";
    case Rejection::kJump:
      return "rejected_jump";
    case Rejection::kDuplicate:
      return "rejected_duplicate";
    case Rejection::kTimeJump:
      return "rejected_time_jump";
    case Rejection::kBadIndex:
      return "rejected_index";
    case Rejection::kStale:
      return "rejected_stale";
    case Rejection::kSender:
      return "rejected_sender";
    case Rejection::kTooManyRows:
      return "rejected_datagram_rows";
    case Rejection::kOtherSender:
      return "rejected_other_sender";
  }
  return "rejected_other";
}

std::vector<std::string> split_rows(const std::string& datagram) {
  std::vector<std::string> rows;
  size_t start = 0;
  while (start <= datagram.size()) {
    size_t end = datagram.find('\n', start);
    if (end == std::string::npos) end = datagram.size();
    std::string row = datagram.substr(start, end - start);
    if (!row.empty() && row.back() == '\r') row.pop_back();
    if (!row.empty()) rows.push_back(std::move(row));
    start = end + 1;
  }
  return rows;
}

namespace {
// The index as the sender's counter: decimal digits only, below 2^64. strtod would read -4e18,
// 2^64 or 1e300 as a number that the cast then turns into anything (it used to become 0).
std::optional<uint64_t> parse_index(const std::string& c) {
  if (c.empty() || c.size() > 20) return std::nullopt;
  for (char ch : c)
    if (ch < '0' || ch > '9') return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(c.c_str(), &end, 10);
  if (errno == ERANGE || end != c.c_str() + c.size()) return std::nullopt;
  return static_cast<uint64_t>(v);
}
}  // namespace

util::Expected<PoseSample> parse_pose_row(const std::string& row, Rejection* kind) {
  if (kind) *kind = Rejection::kUnparsable;
  if (row.size() > 512)  // no legitimate row is this long
    return util::error_status("row of " + std::to_string(row.size()) + " characters (at most 512)");
  const auto cells = util::split_csv_line(row);
  if (cells.size() != 9)
    return util::error_status(std::to_string(cells.size()) + " fields, expected 9");
  double v[9];
  for (int i = 0; i < 9; ++i) {
    // strtod accepts "nan"/"inf": parse leniently here so that non-finite values are counted as
    // their own kind of rejection, not as garbage.
    const std::string& c = cells[i];
    if (c.empty()) return util::error_status("field " + std::to_string(i + 1) + " is empty");
    char* end = nullptr;
    v[i] = std::strtod(c.c_str(), &end);
    if (end != c.c_str() + c.size())
      return util::error_status("field " + std::to_string(i + 1) + " '" + c + "' is not a number");
  }
  const auto index = parse_index(cells[0]);
  if (!index) {
    if (kind) *kind = Rejection::kBadIndex;
    return util::error_status("index '" + cells[0] + "' is not an integer in [0, 2^64)");
  }
  PoseSample s;
  s.index = *index;
  s.device_time_s = v[1];
  s.position_m = {v[2], v[3], v[4]};
  s.q_wxyz = {v[5], v[6], v[7], v[8]};
  return s;
}

AgeEstimator::Estimate AgeEstimator::observe(double device_time_s, int64_t arrival_mono_ns,
                                             int64_t now_mono_ns) {
  const double arrival_s = util::ns_to_s(arrival_mono_ns);
  const double offset_s = arrival_s - device_time_s;
  const double since_arrival_s = util::ns_to_s(now_mono_ns - arrival_mono_ns);
  const double floor_s = have_min_ ? min_offset_s_ + drift_ * (arrival_s - min_at_s_) : 0.0;
  if (have_min_ && max_early_s_ > 0.0 && offset_s < floor_s - max_early_s_) {
    // No datagram arrives faster than the fastest the link has been: a row this far ahead is a
    // wild time stamp, or the first of a sender clock that stepped forward.
    const bool agrees = early_count_ > 0 && std::fabs(offset_s - early_offset_s_) <= max_early_s_;
    early_count_ = agrees ? early_count_ + 1 : 1;
    early_offset_s_ = offset_s;
    if (early_count_ < confirm_) return {0.0, true};
  }
  early_count_ = 0;
  if (!have_min_ || offset_s < floor_s) {
    have_min_ = true;
    min_offset_s_ = offset_s;
    min_at_s_ = arrival_s;
    return {since_arrival_s, false};
  }
  return {offset_s - floor_s + since_arrival_s, false};
}

bool PoseValidator::far(const PoseSample& a, const PoseSample& b) const {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) d2 += std::pow(a.position_m[i] - b.position_m[i], 2);
  double dot = 0;
  for (int i = 0; i < 4; ++i) dot += a.q_wxyz[i] * b.q_wxyz[i];
  const double angle_deg = 2.0 * std::acos(std::fmin(1.0, std::fabs(dot))) * 180.0 / M_PI;
  double max_deg = config_.max_jump_deg;
  if (config_.max_rate_deg_s > 0.0) {
    // 3 deg of slack: the tracker's noise and time-stamp jitter on a fast but real movement.
    constexpr double kRateSlackDeg = 3.0;
    const double dt_s = std::fabs(a.device_time_s - b.device_time_s);
    max_deg = std::fmin(max_deg, kRateSlackDeg + config_.max_rate_deg_s * dt_s);
  }
  return std::sqrt(d2) > config_.max_jump_m || angle_deg > max_deg;
}

std::optional<Rejection> PoseValidator::check(PoseSample& s, int64_t now_mono_ns) {
  if (now_mono_ns == 0) now_mono_ns = s.arrival_mono_ns;
  if (!std::isfinite(s.device_time_s)) return Rejection::kNonFinite;
  for (double x : s.position_m)
    if (!std::isfinite(x)) return Rejection::kNonFinite;
  for (double x : s.q_wxyz)
    if (!std::isfinite(x)) return Rejection::kNonFinite;
  const auto q = kinematics::normalised_quaternion(s.q_wxyz[0], s.q_wxyz[1], s.q_wxyz[2],
                                                   s.q_wxyz[3], config_.quaternion_norm_tolerance);
  if (!q) return Rejection::kDegenerateQuaternion;
  s.q_wxyz = {q->w(), q->x(), q->y(), q->z()};
  // Accepted as the stream's newest row; still refused if it is too old to act on (a stall of
  // this process or a burst of datagrams queued on a link that was down).
  // A row stamped ahead of the sender's clock (AgeEstimator) is refused before it can become the
  // base: it would make the live rows after it look old, or backwards, and its claimed time gap
  // would widen the rate check for its own pose.
  auto accept = [&]() -> std::optional<Rejection> {
    if (config_.max_age_s > 0) {
      const auto estimate = age_.observe(s.device_time_s, s.arrival_mono_ns, now_mono_ns);
      if (estimate.early) return Rejection::kTimeJump;
      last_age_s_ = estimate.age_s;
    }
    last_ = s;
    have_last_ = true;
    clock_candidates_ = 0;
    have_pose_candidate_ = false;
    if (config_.max_age_s > 0 && last_age_s_ > config_.max_age_s) return Rejection::kStale;
    return std::nullopt;
  };
  if (!have_last_) return accept();

  const double dt = s.device_time_s - last_.device_time_s;
  if (dt == 0.0) return Rejection::kDuplicate;
  if (dt < 0.0 || dt > config_.max_time_gap_s) {
    // A clock reset or jump, or one bad time stamp, or a replay. Consecutive samples that agree
    // with each other on a new time base become it, but only once the current base has gone
    // quiet: a sender whose clock was reset no longer sends on the old base, while replayed old
    // rows arrive between the live ones. A lone outlier never becomes the base.
    const double step = s.device_time_s - clock_candidate_.device_time_s;
    const bool consistent = clock_candidates_ > 0 && step > 0.0 && step <= config_.max_time_gap_s &&
                            !far(s, clock_candidate_);
    clock_candidates_ = consistent ? clock_candidates_ + 1 : 1;
    clock_candidate_ = s;
    const bool base_quiet =
        util::ns_to_s(s.arrival_mono_ns - last_.arrival_mono_ns) >= config_.rebase_silence_s;
    if (clock_candidates_ >= config_.rebase_samples && base_quiet) {
      age_.reset();  // the offset of the old base means nothing on the new one
      return accept();
    }
    return dt < 0.0 ? Rejection::kTimeBackwards : Rejection::kTimeJump;
  }
  if (clock_candidates_ > 0) {
    // Rows behind the base, and now one past it that keeps their pace (its device time has
    // advanced from theirs as its arrival has): the sender's clock was set back by less than
    // the silence the rebase waits for, and the stream has caught up with the old base. Its
    // offset to our clock is a new one; judged by the old minimum every later row would look
    // stale. Replayed old rows interleaved with the live ones never keep the live pace.
    const double device_step_s = s.device_time_s - clock_candidate_.device_time_s;
    const double arrival_step_s =
        util::ns_to_s(s.arrival_mono_ns - clock_candidate_.arrival_mono_ns);
    if (device_step_s > 0.0 && std::fabs(device_step_s - arrival_step_s) <= config_.max_early_s &&
        !far(s, clock_candidate_))
      age_.reset();
  }
  clock_candidates_ = 0;

  if (far(s, last_)) {
    if (have_pose_candidate_ && !far(s, pose_candidate_)) {
      if (s.device_time_s - pose_candidate_since_s_ >= config_.relocalisation_holdoff_s)
        return accept();
    } else {
      pose_candidate_since_s_ = s.device_time_s;
    }
    have_pose_candidate_ = true;
    pose_candidate_ = s;
    return Rejection::kJump;
  }
  return accept();
}

}  // namespace ceac::hw
