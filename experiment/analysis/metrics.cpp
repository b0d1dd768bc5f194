#include "analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ceac::analysis {

double sampling_rate_hz(const std::vector<double>& t) {
  if (t.size() < 2 || !(t.back() > t.front())) return kNaN;
  return static_cast<double>(t.size() - 1) / (t.back() - t.front());
}

size_t min_samples(const AnalysisConfig& cfg) {
  // padlen = 3 * (order + 1); filtfilt needs strictly more samples.
  return 3 * static_cast<size_t>(cfg.filter_order + 1) + 1;
}

Trial filter_trial(const Trial& raw, const AnalysisConfig& cfg) {
  const double fs = sampling_rate_hz(raw.t_s);
  const double wn = cfg.filter_cutoff_hz / (fs / 2.0);
  if (!(wn < 1.0))
    throw std::invalid_argument(raw.source + ": sampling rate " + format_number(fs) +
                                " Hz is too low for a " + format_number(cfg.filter_cutoff_hz) +
                                " Hz low-pass (needs > " + format_number(2 * cfg.filter_cutoff_hz) +
                                " Hz)");
  const Iir f = butter_lowpass(cfg.filter_order, wn);
  Trial out = raw;
  for (auto member : {&Trial::x_m, &Trial::y_m, &Trial::z_m, &Trial::trunk_deg,
                      &Trial::shoulder_deg, &Trial::elbow_deg})
    out.*member = filtfilt(f, raw.*member);
  return out;
}

std::vector<double> derivative(const std::vector<double>& t, const std::vector<double>& x) {
  const size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  d[0] = (x[1] - x[0]) / (t[1] - t[0]);
  d[n - 1] = (x[n - 1] - x[n - 2]) / (t[n - 1] - t[n - 2]);
  for (size_t i = 1; i + 1 < n; ++i) d[i] = (x[i + 1] - x[i - 1]) / (t[i + 1] - t[i - 1]);
  return d;
}

std::vector<double> tangential_speed(const Trial& trial) {
  const auto vx = derivative(trial.t_s, trial.x_m);
  const auto vy = derivative(trial.t_s, trial.y_m);
  const auto vz = derivative(trial.t_s, trial.z_m);
  std::vector<double> s(vx.size());
  for (size_t i = 0; i < s.size(); ++i)
    s[i] = std::sqrt(vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]);
  return s;
}

double range_of_motion(const std::vector<double>& theta) {
  if (theta.empty()) return kNaN;
  const auto [lo, hi] = std::minmax_element(theta.begin(), theta.end());
  return *hi - *lo;
}

double total_movement(const std::vector<double>& theta) {
  double sum = 0.0;
  for (size_t i = 1; i < theta.size(); ++i) sum += std::fabs(theta[i] - theta[i - 1]);
  return sum;
}

namespace {
double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  const double len2 = dx * dx + dy * dy;
  double u = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  const double ex = ax + u * dx - px, ey = ay + u * dy - py;
  return std::sqrt(ex * ex + ey * ey);
}

/// Uniform grid over the path's segments: nearest-segment queries touch a few cells instead of
/// every segment (a 24-trial session has ~10^5 resampled points against ~10^3 segments).
class SegmentGrid {
 public:
  explicit SegmentGrid(const Path& path) : path_(path) {
    x0_ = *std::min_element(path.x_m.begin(), path.x_m.end());
    y0_ = *std::min_element(path.y_m.begin(), path.y_m.end());
    const double w = *std::max_element(path.x_m.begin(), path.x_m.end()) - x0_;
    const double h = *std::max_element(path.y_m.begin(), path.y_m.end()) - y0_;
    const size_t segments = path.size() - 1;
    // About two segments per cell along the path, and at most 256 cells per side.
    const double extent = std::max(std::max(w, h), 1e-6);
    cell_ = std::max(extent / 256.0, extent / std::max<double>(1.0, std::sqrt(segments) * 2.0));
    nx_ = static_cast<long>(w / cell_) + 1;
    ny_ = static_cast<long>(h / cell_) + 1;
    cells_.assign(static_cast<size_t>(nx_ * ny_), {});
    for (size_t s = 0; s < segments; ++s) {
      const long ix0 = cx(std::min(path.x_m[s], path.x_m[s + 1]));
      const long ix1 = cx(std::max(path.x_m[s], path.x_m[s + 1]));
      const long iy0 = cy(std::min(path.y_m[s], path.y_m[s + 1]));
      const long iy1 = cy(std::max(path.y_m[s], path.y_m[s + 1]));
      for (long ix = ix0; ix <= ix1; ++ix)
        for (long iy = iy0; iy <= iy1; ++iy)
          cells_[static_cast<size_t>(iy * nx_ + ix)].push_back(s);
    }
  }

  double distance(double px, double py) const {
    const double fx = std::floor((px - x0_) / cell_), fy = std::floor((py - y0_) / cell_);
    // A query more than a cell outside the grid (a pen far off a small or degenerate path, a
    // trial in other units): the ring search would walk ever larger empty squares, so every
    // segment is tried instead (there are ~10^3 of them).
    if (fx < -1 || fy < -1 || fx > static_cast<double>(nx_) || fy > static_cast<double>(ny_))
      return distance_to_polyline(path_, px, py);
    const long qx = static_cast<long>(fx);
    const long qy = static_cast<long>(fy);
    const long max_ring =
        std::max({std::labs(qx), std::labs(qx - nx_), std::labs(qy), std::labs(qy - ny_)}) + 1;
    double best = std::numeric_limits<double>::infinity();
    for (long r = 0; r <= max_ring; ++r) {
      for (long ix = qx - r; ix <= qx + r; ++ix)
        for (long iy = qy - r; iy <= qy + r; ++iy) {
          if (std::max(std::labs(ix - qx), std::labs(iy - qy)) != r) continue;  // ring only
          if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) continue;
          for (size_t s : cells_[static_cast<size_t>(iy * nx_ + ix)])
            best = std::min(best, segment_distance(px, py, path_.x_m[s], path_.y_m[s],
                                                   path_.x_m[s + 1], path_.y_m[s + 1]));
        }
      // Every unvisited cell lies at least r cells away from the query's cell.
      if (best <= static_cast<double>(r) * cell_) break;
    }
    return best;
  }

 private:
  long cx(double x) const { return std::clamp(static_cast<long>((x - x0_) / cell_), 0L, nx_ - 1); }
  long cy(double y) const { return std::clamp(static_cast<long>((y - y0_) / cell_), 0L, ny_ - 1); }
  const Path& path_;
  double x0_ = 0, y0_ = 0, cell_ = 1;
  long nx_ = 1, ny_ = 1;
  std::vector<std::vector<size_t>> cells_;
};
}  // namespace

double distance_to_polyline(const Path& path, double x, double y) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t s = 0; s + 1 < path.size(); ++s)
    best = std::min(
        best, segment_distance(x, y, path.x_m[s], path.y_m[s], path.x_m[s + 1], path.y_m[s + 1]));
  return best;
}

double precision_m(const Trial& trial, const Path& path, const AnalysisConfig& cfg,
                   size_t* points) {
  const SegmentGrid grid(path);
  double sum = 0.0;
  size_t count = 0;
  const size_t n = trial.size();
  size_t i = 0;
  while (i < n) {
    if (trial.z_m[i] > cfg.pen_down_max_m) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < n && trial.z_m[j] <= cfg.pen_down_max_m) ++j;
    // Stretch [i, j): a point every resample_step_m of arc length, from its first sample on.
    double next = 0.0;  // arc length of the next point to emit
    double travelled = 0.0;
    for (size_t k = i; k + 1 < j; ++k) {
      const double ax = trial.x_m[k], ay = trial.y_m[k];
      const double bx = trial.x_m[k + 1], by = trial.y_m[k + 1];
      const double len = std::hypot(bx - ax, by - ay);
      if (len > 0)
        for (; next < travelled + len; next += cfg.resample_step_m) {
          const double u = (next - travelled) / len;
          sum += grid.distance(ax + u * (bx - ax), ay + u * (by - ay));
          ++count;
        }
      travelled += len;
    }
    if (next <= travelled + 1e-12) {  // a point falling exactly on the stretch's end
      sum += grid.distance(trial.x_m[j - 1], trial.y_m[j - 1]);
      ++count;
    }
    i = j;
  }
  if (points) *points = count;
  return count ? sum / static_cast<double>(count) : kNaN;
}

double drawing_completion_time_s(const Trial& trial, const Path& path, const AnalysisConfig& cfg) {
  const double sx = path.x_m[0], sy = path.y_m[0];
  // Start line: through the path's start, perpendicular to its initial direction.
  double ux = 0, uy = 0;
  for (size_t k = 1; k < path.size(); ++k) {
    const double d = std::hypot(path.x_m[k] - sx, path.y_m[k] - sy);
    if (d >= 0.005 || k + 1 == path.size()) {
      if (d > 0) {
        ux = (path.x_m[k] - sx) / d;
        uy = (path.y_m[k] - sy) / d;
      }
      break;
    }
  }
  const size_t n = trial.size();
  size_t start = n;
  for (size_t i = 0; i < n; ++i)
    if ((trial.x_m[i] - sx) * ux + (trial.y_m[i] - sy) * uy > cfg.start_line_margin_m) {
      start = i;
      break;
    }
  if (start == n) return kNaN;
  // Final return: after the last pen-down sample away from the start, the first immobility on
  // the surface at the start (a pen slowing in the air above the line has not returned to it).
  auto down = [&](size_t i) { return trial.z_m[i] <= cfg.pen_down_max_m; };
  auto near_start = [&](size_t i) {
    return std::hypot(trial.x_m[i] - sx, trial.y_m[i] - sy) <= cfg.return_radius_m;
  };
  size_t last_away = n;
  for (size_t i = n; i-- > start;)
    if (down(i) && !near_start(i)) {
      last_away = i;
      break;
    }
  if (last_away == n || last_away + 1 >= n) return kNaN;
  // Immobility, as the task server's detector reads it: from a slow sample on, the pen stays down
  // within still_radius_m of it for still_s, or until the recording stops (a task server stops
  // it once the pen is still). The end is its first sample. Positions, not speeds, after the
  // first sample: the filtered speed of a pen at rest is noise.
  const auto speed = tangential_speed(trial);
  auto in_zone = [&](size_t i) { return down(i) && near_start(i); };
  size_t run = n;
  for (size_t i = last_away + 1; i < n; ++i) {
    if (run != n && (!in_zone(i) || std::hypot(trial.x_m[i] - trial.x_m[run],
                                               trial.y_m[i] - trial.y_m[run]) > cfg.still_radius_m))
      run = n;
    if (run == n && in_zone(i) && speed[i] < cfg.still_speed_m_s) run = i;
    if (run != n && (trial.t_s[i] - trial.t_s[run] >= cfg.still_s - 1e-9 || i + 1 == n))
      return trial.t_s[run] - trial.t_s[start];
  }
  return kNaN;
}

namespace {
/// First contiguous run of samples cued on `target`: [begin, end), and the time the phase ends
/// (the next cue, or the last sample if the recording stops during the phase).
bool find_run(const Trial& trial, int target, size_t& begin, size_t& end, double& end_time) {
  const size_t n = trial.size();
  begin = n;
  for (size_t i = 0; i < n; ++i)
    if (trial.target[i] == target) {
      begin = i;
      break;
    }
  if (begin == n) return false;
  end = begin;
  while (end < n && trial.target[end] == target) ++end;
  end_time = end < n ? trial.t_s[end] : trial.t_s[n - 1];
  return true;
}
}  // namespace

std::vector<Phase> reaching_phases(const Trial& trial, const AnalysisConfig& cfg) {
  std::vector<Phase> phases;
  for (int target = cfg.first_phase_target; target <= cfg.last_target; ++target) {
    size_t begin, end;
    double end_time;
    if (!find_run(trial, target, begin, end, end_time)) continue;
    size_t kept = begin;
    while (kept < end && trial.t_s[kept] < end_time - cfg.hold_s) ++kept;
    if (kept == begin) continue;  // shorter than the hold (a recording cut short): no transport
    phases.push_back({target, begin, kept});
  }
  return phases;
}

double path_length_ratio(const Trial& t, const Phase& p) {
  if (p.end < p.begin + 2) return kNaN;
  double length = 0.0;
  for (size_t i = p.begin; i + 1 < p.end; ++i)
    length +=
        std::sqrt(std::pow(t.x_m[i + 1] - t.x_m[i], 2) + std::pow(t.y_m[i + 1] - t.y_m[i], 2) +
                  std::pow(t.z_m[i + 1] - t.z_m[i], 2));
  const size_t a = p.begin, b = p.end - 1;
  const double chord =
      std::sqrt(std::pow(t.x_m[b] - t.x_m[a], 2) + std::pow(t.y_m[b] - t.y_m[a], 2) +
                std::pow(t.z_m[b] - t.z_m[a], 2));
  return chord > 0 ? length / chord : kNaN;
}

double reaching_completion_time_s(const Trial& trial, const AnalysisConfig& cfg) {
  size_t first = trial.size();
  for (size_t i = 0; i < trial.size(); ++i)
    if (trial.target[i] >= 1) {
      first = i;
      break;
    }
  size_t begin, end;
  double end_time;
  if (first == trial.size() || !find_run(trial, cfg.last_target, begin, end, end_time)) return kNaN;
  // The round ends with the hold on the final target; a recording that stops before a hold fits
  // into that phase did not finish.
  if (end_time - trial.t_s[begin] < cfg.hold_s) return kNaN;
  return end_time - cfg.hold_s - trial.t_s[first];
}

std::vector<std::string> sampling_warnings(const Trial& trial, double gap_factor) {
  std::vector<std::string> out;
  const size_t n = trial.t_s.size();
  if (n < 3) return out;
  std::vector<double> dt(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) dt[i] = trial.t_s[i + 1] - trial.t_s[i];
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  size_t gaps = 0;
  for (size_t i = 0; i < dt.size(); ++i)
    if (dt[i] > gap_factor * median) {
      if (++gaps <= 5)
        out.push_back("gap of " + format_number(dt[i]) +
                      " s after t = " + format_number(trial.t_s[i]) + " s (sampling interval " +
                      format_number(median) + " s): the filter and SPARC assume even sampling");
    }
  if (gaps > 5) out.push_back(std::to_string(gaps - 5) + " more gaps");
  return out;
}

namespace {
void joint_metrics(const Trial& f, Metrics& m) {
  m.rom_deg = {range_of_motion(f.trunk_deg), range_of_motion(f.shoulder_deg),
               range_of_motion(f.elbow_deg)};
  m.total_movement_deg = {total_movement(f.trunk_deg), total_movement(f.shoulder_deg),
                          total_movement(f.elbow_deg)};
}

void common_metrics(const Trial& f, const AnalysisConfig& cfg, Metrics& m) {
  m.samples = f.size();
  m.sampling_rate_hz = sampling_rate_hz(f.t_s);
  m.warnings = sampling_warnings(f);
  const auto speed = tangential_speed(f);
  // A pen that never moves has no smoothness: the spectrum of its (numerically zero) speed is
  // rounding noise. 0.1 mm/s is far below any drawing or reaching movement.
  constexpr double kStillSpeed_m_s = 1e-4;
  const bool moved =
      !speed.empty() && *std::max_element(speed.begin(), speed.end()) >= kStillSpeed_m_s;
  m.sparc = moved ? sparc(speed, m.sampling_rate_hz, cfg.sparc) : kNaN;
  m.sparc_paper = moved ? sparc_paper(speed, m.sampling_rate_hz, cfg.sparc_paper) : kNaN;
  joint_metrics(f, m);
}
}  // namespace

Metrics analyze_drawing(const Trial& raw, const Path& path, const AnalysisConfig& cfg,
                        Trial* filtered) {
  Trial f = filter_trial(raw, cfg);
  Metrics m;
  m.task = "drawing";
  common_metrics(f, cfg, m);
  m.completion_time_s = drawing_completion_time_s(f, path, cfg);
  m.precision_mm = precision_m(f, path, cfg, &m.precision_points) * 1000.0;
  if (filtered) *filtered = std::move(f);
  return m;
}

Metrics analyze_reaching(const Trial& raw, const AnalysisConfig& cfg, Trial* filtered) {
  Trial f = filter_trial(raw, cfg);
  Metrics m;
  m.task = "reaching";
  common_metrics(f, cfg, m);
  m.completion_time_s = reaching_completion_time_s(f, cfg);
  const auto phases = reaching_phases(f, cfg);
  const auto vs = derivative(f.t_s, f.shoulder_deg);
  const auto ve = derivative(f.t_s, f.elbow_deg);
  double plr_sum = 0, sjvi_sum = 0;
  size_t plr_n = 0, sjvi_n = 0;
  for (const auto& p : phases) {
    const double plr = path_length_ratio(f, p);
    if (!std::isnan(plr)) {
      plr_sum += plr;
      ++plr_n;
    }
    if (p.end > p.begin) {
      size_t both = 0;
      for (size_t i = p.begin; i < p.end; ++i)
        if (std::fabs(vs[i]) >= cfg.active_velocity_deg_s &&
            std::fabs(ve[i]) >= cfg.active_velocity_deg_s)
          ++both;
      sjvi_sum += static_cast<double>(both) / static_cast<double>(p.end - p.begin);
      ++sjvi_n;
    }
  }
  m.phases = phases.size();
  m.path_length_ratio = plr_n ? plr_sum / static_cast<double>(plr_n) : kNaN;
  m.sjvi = sjvi_n ? sjvi_sum / static_cast<double>(sjvi_n) : kNaN;
  if (filtered) *filtered = std::move(f);
  return m;
}

std::string format_number(double v, const char* nan_text) {
  if (!std::isfinite(v)) return nan_text;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string to_json(const Metrics& m) {
  auto joints = [](const JointValues& j) {
    return "{\"trunk\": " + format_number(j.trunk) +
           ", \"shoulder\": " + format_number(j.shoulder) +
           ", \"elbow\": " + format_number(j.elbow) + "}";
  };
  std::string s = "{\"task\": \"" + m.task + "\", \"samples\": " + std::to_string(m.samples) +
                  ", \"sampling_rate_hz\": " + format_number(m.sampling_rate_hz) +
                  ", \"completion_time_s\": " + format_number(m.completion_time_s) +
                  ", \"sparc\": " + format_number(m.sparc) +
                  ", \"sparc_paper\": " + format_number(m.sparc_paper);
  if (m.task == "drawing")
    s += ", \"precision_mm\": " + format_number(m.precision_mm) +
         ", \"precision_points\": " + std::to_string(m.precision_points);
  else
    s += ", \"path_length_ratio\": " + format_number(m.path_length_ratio) +
         ", \"sjvi\": " + format_number(m.sjvi) + ", \"phases\": " + std::to_string(m.phases);
  s += ", \"rom_deg\": " + joints(m.rom_deg) +
       ", \"total_movement_deg\": " + joints(m.total_movement_deg);
  if (!m.warnings.empty()) {
    s += ", \"warnings\": [";
    for (size_t i = 0; i < m.warnings.size(); ++i)
      s += std::string(i ? ", " : "") + json_string(m.warnings[i]);
    s += "]";
  }
  s += "}";
  return s;
}

}  // namespace ceac::analysis
