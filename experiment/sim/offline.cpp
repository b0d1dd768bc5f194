#include "sim/offline.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>

#include "analysis/metrics.hpp"
#include "kinematics/trunk_angle.hpp"
#include "tasks/geometry.hpp"
#include "util/clock.hpp"

namespace ceac::sim {

std::optional<ArmSetup> parse_arm(const std::string& text) {
  if (text == "natural") return ArmSetup{ArmCondition::kNatural, control::Mode::kCeac};
  if (text == "ccc") return ArmSetup{ArmCondition::kProsthesis, control::Mode::kCcc};
  if (text == "ceac") return ArmSetup{ArmCondition::kProsthesis, control::Mode::kCeac};
  return std::nullopt;
}

std::string to_string(const ArmSetup& arm) {
  return arm.arm == ArmCondition::kNatural ? "natural" : control::to_string(arm.law);
}

ElbowFactory sim_elbow_factory(hw::EtwoModelParams model) {
  return [model](double initial_flexion_deg, std::function<int64_t()> clock, unsigned seed) {
    hw::EtwoModelParams p = model;
    p.initial_flexion_deg = initial_flexion_deg;
    p.seed = seed;
    return std::unique_ptr<hw::ElbowInterface>(new hw::SimElbow(p, std::move(clock)));
  };
}

namespace {
// The precision as `ceac analyze` computes it from these rows (filtered, pen-down stretches per
// arc length), so that the trial's summary and the analysis of its file agree. nullopt for a
// trial too short to filter: the caller keeps its raw per-sample mean.
std::optional<double> analysis_precision_mm(const std::vector<TrialRow>& rows,
                                            const std::vector<Eigen::Vector2d>& path_points,
                                            double pen_down_m) {
  analysis::Trial trial;
  trial.source = "simulated trial";
  for (const TrialRow& row : rows) {
    trial.t_s.push_back(row.t_s);
    trial.x_m.push_back(row.pen_m.x());
    trial.y_m.push_back(row.pen_m.y());
    trial.z_m.push_back(row.pen_m.z());
    trial.trunk_deg.push_back(row.trunk_deg);
    trial.shoulder_deg.push_back(row.shoulder_deg);
    trial.elbow_deg.push_back(row.elbow_deg);
    trial.target.push_back(row.target);
  }
  analysis::Path path;
  for (const Eigen::Vector2d& p : path_points) {
    path.x_m.push_back(p.x());
    path.y_m.push_back(p.y());
  }
  analysis::AnalysisConfig cfg;
  cfg.pen_down_max_m = pen_down_m;
  try {
    const double precision_m = analysis::precision_m(analysis::filter_trial(trial, cfg), path, cfg);
    if (std::isfinite(precision_m)) return 1000 * precision_m;
  } catch (const std::invalid_argument&) {  // too few samples, or too low a rate, to filter
  }
  return std::nullopt;
}

// The distance of the pen to the drawing path, as tasks::distance_to_path computes it (the
// minimum over all segments of the same per-segment formula, so the same bits), but visiting
// only the chunks of consecutive segments whose bounding box can hold a closer point: the linear
// scan over ~800 segments per recorded row was a quarter of a prosthesis block's time.
class PathDistance {
 public:
  explicit PathDistance(const tasks::Path& path) : path_(path) {
    const size_t n = path.points.size();
    for (size_t i = 0; i + 1 < n; i += kChunk) {
      Chunk c{i, std::min(i + kChunk, n - 1), path.points[i], path.points[i]};
      for (size_t k = i; k <= c.end; ++k) {
        c.lo = c.lo.cwiseMin(path.points[k]);
        c.hi = c.hi.cwiseMax(path.points[k]);
      }
      chunks_.push_back(c);
    }
  }
  double operator()(const Eigen::Vector2d& p) {
    double best = std::numeric_limits<double>::infinity();
    // Start from the chunk that held the last answer (the pen moves little between rows).
    scan(chunks_[last_], p, best);
    for (size_t c = 0; c < chunks_.size(); ++c) {
      if (c == last_) continue;
      const Chunk& k = chunks_[c];
      const Eigen::Vector2d gap = (k.lo - p).cwiseMax(p - k.hi).cwiseMax(0.0);
      // The box is a lower bound of every segment's distance; the margin covers rounding.
      if (gap.norm() > best + 1e-9) continue;
      if (scan(k, p, best)) last_ = c;
    }
    return best;
  }

 private:
  static constexpr size_t kChunk = 16;
  struct Chunk {
    size_t begin, end;  // segments [begin, end)
    Eigen::Vector2d lo, hi;
  };
  // consider_segment() of tasks/geometry.cpp over the whole path (window -inf..inf, no tie).
  bool scan(const Chunk& c, const Eigen::Vector2d& p, double& best) const {
    bool improved = false;
    for (size_t i = c.begin; i < c.end; ++i) {
      const Eigen::Vector2d& a = path_.points[i];
      const Eigen::Vector2d ab = path_.points[i + 1] - a;
      const double len = ab.norm();
      if (len <= 0.0) continue;
      const double u = std::clamp((p - a).dot(ab) / (len * len), 0.0, 1.0);
      const Eigen::Vector2d q = a + u * ab;
      const double d = (p - q).norm();
      if (d < best) {
        best = d;
        improved = true;
      }
    }
    return improved;
  }
  const tasks::Path& path_;
  std::vector<Chunk> chunks_;
  size_t last_ = 0;
};

// A stream sampled on the simulation's step grid: due on the first step at or after each of its
// instants (k / rate_hz from the first step), the phase carried from one to the next. Resetting a
// counter on each firing instead (as this loop once did) rounds the period up to whole steps: a
// 90 Hz tracker ran at 66.7 Hz and the 60 Hz mocap at 50 Hz on the 5 ms grid.
class StepGrid {
 public:
  StepGrid(double rate_hz, double dt_s) : period_s_(1.0 / rate_hz), next_s_(dt_s) {
    if (!(rate_hz > 0.0) || !std::isfinite(period_s_))
      throw std::invalid_argument("offline options: a stream rate must be > 0 Hz");
    if (!(dt_s > 0.0) || dt_s > period_s_ + 1e-12)
      throw std::invalid_argument("offline options: dt_s must be > 0 and <= every stream period");
  }
  bool due(double t_s) {
    // Tolerance: t_s is a sum of steps, the instants a product; both are exact to ~1e-12 s.
    if (t_s + 1e-9 < next_s_) return false;
    next_s_ += period_s_;
    return true;
  }

 private:
  double period_s_, next_s_;
};

// What the controller loop of the prosthesis does before every write (the service's limiter:
// clamp, soft ROM with its braking margin).
double limit_command(double omega, const hw::ElbowReading& r, const hw::ElbowLimits& l) {
  return hw::limited_velocity(omega, r.flexion_deg, l);
}
}  // namespace

TrialResult run_trial(SimulatedParticipant& participant, const TrialSpec& spec,
                      const OfflineOptions& opt, const ElbowFactory& factory) {
  participant.start_trial(spec);
  const ParticipantConfig& cfg = participant.config();
  const bool prosthesis = cfg.arm == ArmCondition::kProsthesis;
  TrialResult result;

  int64_t now_ns = 0;
  std::unique_ptr<hw::ElbowInterface> elbow;
  hw::ElbowReading reading;
  reading.flexion_deg = participant.prosthesis_start_flexion_deg();
  const unsigned elbow_seed = static_cast<unsigned>(cfg.seed * 2654435761u + 17u);
  if (prosthesis) {
    const ElbowFactory& make = factory ? factory : sim_elbow_factory();
    elbow = make(
        participant.prosthesis_start_flexion_deg(), [&now_ns] { return now_ns; }, elbow_seed);
    if (auto s = elbow->configure(); !s)
      throw std::runtime_error(s.context("elbow configure").message());
    if (auto s = elbow->activate(); !s)
      throw std::runtime_error(s.context("elbow activate").message());
    if (auto s = elbow->read(reading); !s)
      throw std::runtime_error(s.context("elbow read at start").message());
  }
  control::TrunkController controller(cfg.law_params, cfg.law);
  kinematics::TrunkAngleEstimator estimator;
  std::mt19937_64 rng(cfg.seed ^ 0x9e3779b97f4a7c15ull);
  std::normal_distribution<double> normal(0.0, 1.0);

  ElbowFeedback feedback{reading.flexion_deg, 0.0, true};
  TaskCue cue;
  control::Output ctrl;
  double omega = 0.0;
  // Both streams start on the first step; see StepGrid for why the phase is carried.
  StepGrid tracker_grid(opt.tracker_rate_hz, opt.dt_s), mocap_grid(opt.mocap_rate_hz, opt.dt_s);
  double last_tracker_t = std::nan("");
  // The task as the task server runs it: its own detector and reaching round, fed with the pen
  // as the motion capture reports it, at the mocap rate.
  tasks::Path task_path;
  tasks::Layout layout;
  std::unique_ptr<tasks::DrawingTrialDetector> detector;
  std::unique_ptr<tasks::ReachingRound> round;
  std::unique_ptr<PathDistance> path_distance;
  if (spec.kind == TaskKind::kDrawing) {
    task_path.name = "simulated";
    task_path.points = spec.path;
    task_path.closed = (spec.path.front() - spec.path.back()).norm() < 1e-9;
    detector = std::make_unique<tasks::DrawingTrialDetector>(task_path, opt.drawing);
    path_distance = std::make_unique<PathDistance>(task_path);
  } else {
    layout.name = "simulated";
    for (size_t i = 0; i < spec.targets.size(); ++i) {
      tasks::Target target;
      target.id = static_cast<int>(i + 1);
      target.screen_m = spec.targets[i].head<2>();
      target.depth_m = spec.targets[i].z();
      layout.targets.push_back(target);
    }
    round = std::make_unique<tasks::ReachingRound>(layout, opt.reaching);
  }
  double last_elbow = std::nan(""), active_s = 0;
  size_t pen_down = 0, rows_drawing = 0;
  double err_sum = 0;

  for (double t = 0; t < opt.max_duration_s;) {
    const StepOutput out = participant.step(opt.dt_s, feedback, cue);
    t = out.t_s;
    now_ns = util::s_to_ns(t);
    if (prosthesis) {
      if (tracker_grid.due(t)) {
        // The tracker: its orientation with a little noise about the flexion axis.
        const Eigen::Quaterniond noisy =
            Eigen::AngleAxisd(rad(opt.tracker_noise_deg * normal(rng)), Eigen::Vector3d::UnitX()) *
            out.tracker_to_world;
        if (!estimator.calibrated()) estimator.calibrate(noisy);
        const auto phi = estimator.flexion_deg(noisy);
        const double dt_ctrl = std::isnan(last_tracker_t) ? 0.0 : t - last_tracker_t;
        last_tracker_t = t;
        if (phi) ctrl = controller.update(*phi, dt_ctrl);
        omega = limit_command(ctrl.omega_deg_s, reading, opt.limits);
        // A failed write leaves the model stopped (the backend's rule); the read below says so.
        (void)elbow->write(omega);
      }
      if (elbow->read(reading).ok()) {
        // At the soft stop the service's limiter holds the last write; keep the stop honest.
        omega = limit_command(omega, reading, opt.limits);
        if (omega == 0.0) (void)elbow->write(0.0);
        feedback = {reading.flexion_deg, reading.extension_velocity_deg_s, true};
      }
      if (ctrl.outside_deadzone && omega != 0.0) active_s += opt.dt_s;
    }
    const double elbow_true = out.q_deg[kElbow];
    if (!std::isnan(last_elbow)) result.elbow_excursion_deg += std::fabs(elbow_true - last_elbow);
    last_elbow = elbow_true;

    // The task, on each motion-capture frame.
    bool finished = false;
    const bool mocap_frame = mocap_grid.due(t);
    if (mocap_frame) {
      if (detector) {
        const bool down = out.pen_m.z() <= opt.pen_down_m;
        if (detector->update(now_ns, out.pen_m.head<2>(), down) == tasks::DrawingEvent::kFinished) {
          finished = result.completed = true;
          result.completion_time_s = detector->completion_s();
        }
      } else {
        if (!round->started() && t >= opt.reach_first_cue_s) round->start(now_ns);
        if (round->started()) {
          const tasks::ReachingEvent e = round->update(now_ns, out.pen_m);
          if (e == tasks::ReachingEvent::kAcquired || e == tasks::ReachingEvent::kFinished)
            ++result.targets_acquired;
          if (e == tasks::ReachingEvent::kFinished) {
            finished = result.completed = cue.finished = true;
            result.completion_time_s = round->completion_s();
          }
          if (!round->finished()) cue.active_target = round->active_target();
        }
      }
    }

    if (mocap_frame || finished) {
      TrialRow row;
      row.t_s = t;
      row.pen_m = out.pen_m;
      row.trunk_deg = out.trunk_deg;
      row.shoulder_deg = out.shoulder_deg;
      row.elbow_deg = out.elbow_deg;
      row.target = spec.kind == TaskKind::kReaching ? cue.active_target : 0;
      row.phi_deg = ctrl.phi_deg;
      row.phi_ref_deg = ctrl.phi_ref_deg;
      row.omega_deg_s = omega;
      row.elbow_active = prosthesis && ctrl.outside_deadzone && omega != 0.0;
      row.reference_m = out.reference_m;
      row.request_deg_s = out.user_elbow_request_deg_s;
      result.rows.push_back(row);
      if (spec.kind == TaskKind::kDrawing) {
        ++rows_drawing;
        if (out.pen_m.z() <= opt.pen_down_m) {
          ++pen_down;
          const double e = cfg.reference_code
                               ? tasks::distance_to_path(task_path, out.pen_m.head<2>())
                               : (*path_distance)(out.pen_m.head<2>());
          err_sum += e;
          result.max_error_mm = std::max(result.max_error_mm, 1000 * e);
        }
      }
    }
    if (finished) break;
  }
  if (elbow) elbow->deactivate();
  result.duration_s = result.rows.empty() ? 0.0 : result.rows.back().t_s;
  result.elbow_active_fraction = result.duration_s > 0 ? active_s / result.duration_s : 0.0;
  if (pen_down > 0)  // drawing only
    result.precision_mm = analysis_precision_mm(result.rows, spec.path, opt.pen_down_m)
                              .value_or(1000 * err_sum / static_cast<double>(pen_down));
  if (rows_drawing > 0) result.pen_down_fraction = double(pen_down) / double(rows_drawing);
  return result;
}

void write_trial_csv(const std::string& file, const TrialResult& trial) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file + ": cannot write the trial file");
  out << "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target,phi_deg,phi_ref_deg,"
         "omega_deg_s,elbow_active,ref_x,ref_y,ref_z,request_deg_s\n";
  char line[512];
  for (const TrialRow& r : trial.rows) {
    std::snprintf(line, sizeof line,
                  "%.4f,%.5f,%.5f,%.5f,%.3f,%.3f,%.3f,%d,%.3f,%.3f,%.3f,%d,%.5f,%.5f,%.5f,%.2f\n",
                  r.t_s, r.pen_m.x(), r.pen_m.y(), r.pen_m.z(), r.trunk_deg, r.shoulder_deg,
                  r.elbow_deg, r.target, r.phi_deg, r.phi_ref_deg, r.omega_deg_s,
                  r.elbow_active ? 1 : 0, r.reference_m.x(), r.reference_m.y(), r.reference_m.z(),
                  r.request_deg_s);
    out << line;
  }
  if (!out) throw std::runtime_error(file + ": write failed");
}

TrialSpec line_trial(double length_m, double speed_m_s, double hold_s) {
  TrialSpec spec;
  spec.kind = TaskKind::kDrawing;
  spec.path = {{0.0, 0.0}, {0.0, length_m}, {0.0, 0.0}};
  spec.dwell_s = {0.0, hold_s, 0.0};
  spec.speed_m_s = speed_m_s;
  return spec;
}

std::vector<Eigen::Vector3d> default_reaching_targets() {
  // The paper's layout (fig. 2 D): depths 5, 0, 0, 15, 10, 20, 15, 20, 0 cm in cue order; the
  // screen positions as in experiment/layouts/reaching_main.csv.
  return {{-0.20, -0.10, 0.05}, {0.00, 0.12, 0.00},  {0.22, -0.08, 0.00},
          {-0.10, 0.05, 0.15},  {0.12, 0.14, 0.10},  {0.20, 0.05, 0.20},
          {-0.22, 0.12, 0.15},  {0.02, -0.12, 0.20}, {-0.05, -0.02, 0.00}};
}

TrialSpec reaching_trial(std::vector<Eigen::Vector3d> targets) {
  TrialSpec spec;
  spec.kind = TaskKind::kReaching;
  spec.targets = std::move(targets);
  spec.reaching_start = {0.0, -0.20};
  return spec;
}

std::vector<Eigen::Vector2d> square_path(double side, double step) {
  // Closed square, start at the middle of the near side, drawn counter-clockwise.
  std::vector<Eigen::Vector2d> corners = {{0, -side / 2},         {side / 2, -side / 2},
                                          {side / 2, side / 2},   {-side / 2, side / 2},
                                          {-side / 2, -side / 2}, {0, -side / 2}};
  std::vector<Eigen::Vector2d> out{corners[0]};
  for (size_t i = 1; i < corners.size(); ++i) {
    const Eigen::Vector2d a = corners[i - 1], b = corners[i];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int k = 1; k <= n; ++k) out.push_back(a + (b - a) * (double(k) / n));
  }
  return out;
}

namespace {
void fill_line_metrics(const TrialResult& r, double length, double& trunk_min, double& trunk_b,
                       double& overshoot, double& reach, double& hold_err_m, double& lift_mm) {
  const double trunk0 = r.rows.empty() ? 0.0 : r.rows.front().trunk_deg;
  trunk_min = 0;
  reach = 0;
  lift_mm = 0;
  double sum_b = 0, sum_err = 0;
  int n_b = 0;
  for (const TrialRow& row : r.rows) {
    trunk_min = std::min(trunk_min, row.trunk_deg - trunk0);
    reach = std::max(reach, row.pen_m.y());
    lift_mm = std::max(lift_mm, 1000 * row.pen_m.z());
    if (row.reference_m.y() >= length - 1e-6) {  // the hold at the far end
      sum_b += row.trunk_deg - trunk0;
      sum_err += (row.pen_m - Eigen::Vector3d(0, length, 0)).norm();
      ++n_b;
    }
  }
  trunk_b = n_b ? sum_b / n_b : 0.0;
  hold_err_m = n_b ? sum_err / n_b : 1.0;
  overshoot = std::max(0.0, reach - length);
}
}  // namespace

LineMetrics line_demo(const ParticipantConfig& base, const ArmSetup& arm, double speed,
                      double length, double b_prime, const OfflineOptions& options) {
  ParticipantConfig config = base;
  config.arm = arm.arm;
  config.law = arm.law;
  LineMetrics m;
  m.arm = to_string(arm);
  m.b_prime_m = b_prime;
  {
    SimulatedParticipant p(config);
    m.line = run_trial(p, line_trial(length, speed), options);
  }
  double hold_err = 0, unused = 0, unused2 = 0;
  fill_line_metrics(m.line, length, m.trunk_min_rel_start_deg, m.trunk_at_b_rel_start_deg,
                    m.overshoot_at_b_m, unused, hold_err, m.max_pen_lift_mm);
  m.elbow_active_fraction = m.line.elbow_active_fraction;
  {
    SimulatedParticipant p(config);
    m.extended = run_trial(p, line_trial(b_prime, speed), options);
  }
  double tmin, tb, over, lift;
  fill_line_metrics(m.extended, b_prime, tmin, tb, over, m.reach_m, hold_err, lift);
  (void)unused2;
  m.reached_b_prime = hold_err < 0.01;
  return m;
}

}  // namespace ceac::sim
