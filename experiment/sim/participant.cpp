#include "sim/participant.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "elbow/elbow_interface.hpp"

namespace ceac::sim {

const char* to_string(Speed speed) {
  return speed == Speed::kSlow ? "SLOW" : speed == Speed::kMedium ? "MEDIUM" : "FAST";
}

std::optional<Speed> parse_speed(const std::string& text) {
  std::string up = text;
  for (auto& c : up) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (up == "SLOW") return Speed::kSlow;
  if (up == "MEDIUM") return Speed::kMedium;
  if (up == "FAST") return Speed::kFast;
  return std::nullopt;
}

Eigen::Vector3d start_point(const TrialSpec& spec) {
  if (spec.kind == TaskKind::kDrawing) {
    if (spec.path.size() < 2)
      throw std::invalid_argument("drawing trial: the path needs >= 2 points");
    return {spec.path[0].x(), spec.path[0].y(), 0.0};
  }
  return {spec.reaching_start.x(), spec.reaching_start.y(), 0.0};
}

namespace {
constexpr double kPi = 3.14159265358979323846;
// The E-TWO's soft ROM as the controller service applies it by default; the user has learnt it.
const hw::ElbowLimits kEtwoSoftRom{};

// Weighted, damped pseudo-inverse: minimises sum w_i qdot_i^2 + |J qdot - v|^2 / mu^2.
template <int N>
Eigen::Matrix<double, N, 3> weighted_pinv(const Eigen::Matrix<double, 3, N>& j,
                                          const Eigen::Matrix<double, N, 1>& w, double mu) {
  const Eigen::Matrix<double, N, 1> winv = w.cwiseInverse();
  const Eigen::Matrix<double, N, 3> wj = winv.asDiagonal() * j.transpose();
  const Eigen::Matrix3d m = j * wj + mu * mu * Eigen::Matrix3d::Identity();
  return wj * m.inverse();
}

// Weighted damped least squares around a preferred motion: minimises
//   |J qdot - v|^2 / mu^2 + sum w_i (qdot_i - prior_i)^2,
// so that the joints the task does not need drift towards the preferred posture (and
// near-dependent joints, e.g. trunk rotation vs. horizontal abduction, do not wander).
template <int N>
Eigen::Matrix<double, N, 1> solve_ik(const Eigen::Matrix<double, 3, N>& j,
                                     const Eigen::Matrix<double, N, 1>& w, double mu,
                                     const Eigen::Vector3d& v,
                                     const Eigen::Matrix<double, N, 1>& prior) {
  return prior + weighted_pinv<N>(j, w, mu) * (v - j * prior);
}

double min_jerk(double tau) { return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau); }
double min_jerk_rate(double tau) { return 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau); }

// World (X right, Y forward, Z up) -> OpenVR (x right, y up, z backward).
const Eigen::Matrix3d kWorldToVr = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();
}  // namespace

Eigen::Quaterniond tracker_orientation(const Body& body, const JointVector& q_rad) {
  return Eigen::Quaterniond(kWorldToVr * body.trunk_rotation(q_rad) * kWorldToVr.transpose());
}

SimulatedParticipant::SimulatedParticipant(ParticipantConfig config)
    : config_(std::move(config)),
      body_(segments_for_stature(config_.stature_m), config_.arm, config_.geometry),
      rng_(config_.seed) {
  if (auto error = control::validate(config_.law_params)) throw std::invalid_argument(*error);
  // A trained user's knowledge of the law, with its per-participant error (drawn once).
  const double e = config_.user.belief_error_sd;
  belief_ = config_.law_params;
  belief_.deadzone_deg *= std::clamp(1.0 + e * gauss(), 0.7, 1.3);
  belief_.gain_per_s *= std::clamp(1.0 + e * gauss(), 0.7, 1.3);
  belief_.cutoff_hz *= std::clamp(1.0 + e * gauss(), 0.7, 1.3);
  q_.setZero();
  q_pref_.setZero();
}

double SimulatedParticipant::prosthesis_start_flexion_deg() const {
  return config_.geometry.natural_elbow_block_deg - config_.geometry.prosthetic_forearm_angle_deg;
}

void SimulatedParticipant::start_trial(const TrialSpec& spec) {
  spec_ = spec;
  const StartPosture& s = config_.start;
  JointVector q;
  q << rad(s.trunk_flexion_deg), rad(s.trunk_rotation_deg), rad(s.shoulder_flexion_deg),
      rad(s.shoulder_abduction_deg),
      rad(config_.arm == ArmCondition::kNatural ? s.natural_elbow_deg
                                                : prosthesis_start_flexion_deg());
  auto solved = solve_start_posture(body_, q);
  if (!solved) throw std::invalid_argument("no shoulder flexion puts the pen on the table");
  q_ = *solved;
  q_pref_ = q_;
  plan_q_ = q_;
  pen_lag_m_ = 0.0;
  elbow_flexion_rad_ = q_[kElbow];
  elbow_ext_rad_s_ = 0.0;
  // The participant stands so that the pen rests on the task's start point.
  task_origin_ = body_.pen(q_) - start_point(spec);
  efference_.setZero();
  motor_noise_.setZero();
  sway_rad_ = 0.0;
  self_motion_drive_ = self_motion_rad_ = self_motion_rate_rad_s_ = 0.0;
  t_s_ = 0.0;
  history_.clear();
  phi_ref_belief_ = phi_ref0_belief_ = deg(q_[kTrunkFlexion]);
  intent_deg_s_ = 0.0;
  engaged_ = false;
  declined_direction_ = 0;
  lean_correction_deg_ = 0.0;
  last_request_deg_s_ = 0.0;
  ref_p_ = start_point(spec);
  reach_target_ = 0;
  reach_tau_ = 1.0;
  route_.clear();
  route_s_.clear();
  route_v_.clear();
  s_ref_ = 0.0;
  next_dwell_ = 0;
  dwell_left_s_ = -1.0;

  if (spec.kind != TaskKind::kDrawing) return;
  const UserParams& u = config_.user;
  for (const auto& p : spec.path) route_.emplace_back(p.x(), p.y(), 0.0);
  route_s_.assign(route_.size(), 0.0);
  for (size_t i = 1; i < route_.size(); ++i)
    route_s_[i] = route_s_[i - 1] + (route_[i] - route_[i - 1]).norm();
  // Speed limit per vertex: the instructed speed, slower in curves (v <= sqrt(a R)), zero at the
  // ends and where the user is asked to hold; then feasible accelerations both ways.
  const size_t n = route_.size();
  route_v_.assign(n, spec.speed_m_s);
  auto at = [&](double s) {
    s = std::clamp(s, 0.0, route_s_.back());
    size_t k = std::upper_bound(route_s_.begin(), route_s_.end(), s) - route_s_.begin();
    k = std::clamp<size_t>(k, 1, n - 1);
    const double len = route_s_[k] - route_s_[k - 1];
    const double f = len > 0 ? (s - route_s_[k - 1]) / len : 0.0;
    return Eigen::Vector3d(route_[k - 1] + f * (route_[k] - route_[k - 1]));
  };
  for (size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector3d a = at(route_s_[i] - 0.01), b = route_[i], c = at(route_s_[i] + 0.01);
    const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
    const double area2 = ((b - a).cross(c - a)).norm();
    double radius = area2 > 1e-12 ? ab * bc * ca / (2.0 * area2) : 1e9;
    if ((b - a).dot(c - b) < 0) radius = std::min(radius, 1e-4);  // reversal: stop
    route_v_[i] = std::min(spec.speed_m_s, std::sqrt(u.lateral_accel_m_s2 * radius));
    if (i < spec.dwell_s.size() && spec.dwell_s[i] > 0) route_v_[i] = 0.0;
  }
  route_v_.front() = 0.0;
  route_v_.back() = 0.0;
  for (size_t i = 1; i < n; ++i)
    route_v_[i] = std::min(
        route_v_[i], std::sqrt(route_v_[i - 1] * route_v_[i - 1] +
                               2 * u.longitudinal_accel_m_s2 * (route_s_[i] - route_s_[i - 1])));
  for (size_t i = n - 1; i-- > 0;)
    route_v_[i] = std::min(
        route_v_[i], std::sqrt(route_v_[i + 1] * route_v_[i + 1] +
                               2 * u.longitudinal_accel_m_s2 * (route_s_[i + 1] - route_s_[i])));
  next_dwell_ = 1;
  while (next_dwell_ < n && !(next_dwell_ < spec.dwell_s.size() && spec.dwell_s[next_dwell_] > 0))
    ++next_dwell_;
}

SimulatedParticipant::Reference SimulatedParticipant::reference(double dt,
                                                                const Eigen::Vector3d& pen,
                                                                const TaskCue& cue) {
  const UserParams& u = config_.user;
  Reference r;
  // The reference waits for a lagging pen: the user does not run away from its own trace.
  const double lag =
      (Eigen::Vector2d(ref_p_.x(), ref_p_.y()) - Eigen::Vector2d(pen.x(), pen.y())).norm();
  const double lag3 = (ref_p_ - pen).norm();
  pen_lag_m_ = spec_.kind == TaskKind::kDrawing ? lag : lag3;
  if (spec_.kind == TaskKind::kDrawing) {
    const double g =
        std::clamp(1.0 - (lag - u.lag_tolerance_m) / (u.lag_stop_m - u.lag_tolerance_m), 0.0, 1.0);
    const size_t n = route_.size();
    const double total = route_s_.back();
    double limit = total;
    if (next_dwell_ < n) limit = route_s_[next_dwell_];
    double sdot = std::max(drawing_speed_limit(s_ref_), 0.004) * g;
    if (s_ref_ >= limit - 1e-9 && limit < total) {
      // Holding at a vertex: counts down once the pen has arrived.
      if (dwell_left_s_ < 0) dwell_left_s_ = spec_.dwell_s[next_dwell_];
      if (lag < 2 * u.lag_tolerance_m) dwell_left_s_ -= dt;
      sdot = 0.0;
      if (dwell_left_s_ <= 0) {
        dwell_left_s_ = -1.0;
        ++next_dwell_;
        while (next_dwell_ < n &&
               !(next_dwell_ < spec_.dwell_s.size() && spec_.dwell_s[next_dwell_] > 0))
          ++next_dwell_;
      }
    }
    s_ref_ = std::min(s_ref_ + sdot * dt, limit);
    Eigen::Vector3d tangent;
    r.p = route_point(s_ref_, &tangent);
    r.v = s_ref_ >= limit - 1e-12 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(tangent * sdot);
    r.done = s_ref_ >= total - 1e-9;
  } else {
    if (cue.active_target > 0 && cue.active_target <= static_cast<int>(spec_.targets.size()) &&
        cue.active_target != reach_target_) {
      reach_target_ = cue.active_target;
      reach_from_ = ref_p_;
      reach_tau_ = 0.0;
      const double d = (spec_.targets[reach_target_ - 1] - reach_from_).norm();
      reach_duration_s_ = u.reach_base_s + d / u.reach_speed_m_s;
    }
    if (reach_target_ == 0) {
      r.p = ref_p_;
    } else {
      const double g =
          std::clamp(1.0 - (lag3 - 2 * u.lag_tolerance_m) / (2 * u.lag_stop_m), 0.0, 1.0);
      const double rate = g / reach_duration_s_;
      reach_tau_ = std::min(1.0, reach_tau_ + rate * dt);
      reach_point(reach_tau_, rate, &r.p, &r.v);
    }
    r.done = cue.finished;
  }
  ref_p_ = r.p;
  return r;
}

double SimulatedParticipant::drawing_speed_limit(double s) const {
  const UserParams& u = config_.user;
  const size_t n = route_.size();
  size_t k = std::upper_bound(route_s_.begin(), route_s_.end(), s) - route_s_.begin();
  k = std::clamp<size_t>(k, 1, n - 1);
  // The envelope sqrt(v_i^2 + 2 a |s - s_i|) of the nearby vertex limits (only vertices closer
  // than v^2 / 2a can bind).
  const double a2 = 2.0 * u.longitudinal_accel_m_s2;
  const double reach = spec_.speed_m_s * spec_.speed_m_s / a2;
  double v_lim = spec_.speed_m_s;
  for (size_t i = k; i-- > 0;) {
    const double d = s - route_s_[i];
    v_lim = std::min(v_lim, std::sqrt(route_v_[i] * route_v_[i] + a2 * std::max(d, 0.0)));
    if (d > reach) break;
  }
  for (size_t i = k; i < n; ++i) {
    const double d = route_s_[i] - s;
    v_lim = std::min(v_lim, std::sqrt(route_v_[i] * route_v_[i] + a2 * std::max(d, 0.0)));
    if (d > reach) break;
  }
  return v_lim;
}

Eigen::Vector3d SimulatedParticipant::route_point(double s, Eigen::Vector3d* tangent) const {
  const size_t n = route_.size();
  size_t k = std::upper_bound(route_s_.begin(), route_s_.end(), s) - route_s_.begin();
  k = std::clamp<size_t>(k, 1, n - 1);
  const double len = route_s_[k] - route_s_[k - 1];
  const double f = len > 0 ? std::clamp((s - route_s_[k - 1]) / len, 0.0, 1.0) : 0.0;
  *tangent = len > 0 ? Eigen::Vector3d((route_[k] - route_[k - 1]) / len) : Eigen::Vector3d::Zero();
  return route_[k - 1] + f * (route_[k] - route_[k - 1]);
}

void SimulatedParticipant::reach_point(double tau, double rate, Eigen::Vector3d* p,
                                       Eigen::Vector3d* v) const {
  const Eigen::Vector3d goal = spec_.targets[reach_target_ - 1];
  const double s = min_jerk(tau), sd = min_jerk_rate(tau) * rate;
  const double lift = (goal - reach_from_).norm() > 0.03 ? config_.user.reach_lift_m : 0.0;
  *p = reach_from_ + s * (goal - reach_from_) + Eigen::Vector3d(0, 0, lift * 4 * s * (1 - s));
  *v = sd * (goal - reach_from_) + Eigen::Vector3d(0, 0, lift * 4 * (1 - 2 * s) * sd);
}

JointVector SimulatedParticipant::plan_velocity(const JointVector& plan_q,
                                                const Eigen::Vector3d& v_ref,
                                                const Eigen::Vector3d& aim) const {
  const UserParams& u = config_.user;
  const JointVector w_plan = u.plan_weights().cwiseProduct(limit_weights(plan_q, true));
  const Eigen::Vector3d plan_pen = body_.pen(plan_q) - task_origin_;
  const Eigen::Vector3d plan_v = v_ref + u.pen_gain_per_s * (aim - plan_pen);
  const JointVector plan_posture =
      -u.posture_gain_per_s * u.posture_emphasis.cwiseProduct(plan_q - q_pref_);
  JointVector plan_qdot =
      solve_ik<kJointCount>(jacobian(plan_q), w_plan, u.damping_m, plan_v, plan_posture);
  for (int i = 0; i < kJointCount; ++i) {
    const double m = rad(i == kElbow ? u.max_elbow_request_deg_s : u.max_speed_deg_s[i]);
    plan_qdot[i] = std::clamp(plan_qdot[i], -m, m);
  }
  return plan_qdot;
}

void SimulatedParticipant::advance_plan(JointVector* plan_q, const JointVector& plan_qdot,
                                        double dt) const {
  *plan_q += plan_qdot * dt;
  // The plan respects the same ranges as the body: the user's joint limits, the E-TWO's soft ROM.
  for (int i = 0; i < kJointCount; ++i)
    (*plan_q)[i] = i == kElbow ? std::clamp((*plan_q)[i], rad(kEtwoSoftRom.min_flexion_deg),
                                            rad(kEtwoSoftRom.max_flexion_deg))
                               : std::clamp((*plan_q)[i], rad(config_.limits.min_deg[i]),
                                            rad(config_.limits.max_deg[i]));
}

double SimulatedParticipant::planned_excursion_deg(int direction, double end_deg_s,
                                                   double cap_deg) const {
  const UserParams& u = config_.user;
  // The user runs its plan ahead along the reference it expects: the path at the instructed
  // speed, no waiting for a lagging pen (drawing), the cued transport (reaching). A coarser step
  // than the trial's (the look-ahead is a judgement, not the movement).
  constexpr double kStep_s = 0.01;
  const bool drawing = spec_.kind == TaskKind::kDrawing;
  if (!drawing && reach_target_ == 0) return 0.0;
  double limit = 0.0;
  if (drawing) {
    limit = route_s_.back();
    if (next_dwell_ < route_.size()) limit = route_s_[next_dwell_];
  }
  JointVector q = plan_q_;
  const double start_rad = q[kElbow];
  double s = s_ref_, tau = reach_tau_;
  const double rate = drawing ? 0.0 : 1.0 / reach_duration_s_;
  const int steps = static_cast<int>(std::ceil(u.release_lookahead_s / kStep_s));
  for (int step = 0; step < steps; ++step) {
    Eigen::Vector3d p, v;
    if (drawing) {
      if (s >= limit - 1e-9) break;  // the path ends, or the user is to hold there
      const double sdot = std::max(drawing_speed_limit(s), 0.004);
      s = std::min(s + sdot * kStep_s, limit);
      Eigen::Vector3d tangent;
      p = route_point(s, &tangent) - Eigen::Vector3d(0, 0, u.press_depth_m);
      v = s >= limit - 1e-12 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(tangent * sdot);
    } else {
      tau = std::min(1.0, tau + rate * kStep_s);
      reach_point(tau, rate, &p, &v);
    }
    const JointVector qdot = plan_velocity(q, v, p);
    advance_plan(&q, qdot, kStep_s);
    if (std::fabs(deg(q[kElbow] - start_rad)) >= cap_deg) break;
    if (-deg(qdot[kElbow]) * direction < end_deg_s) break;  // slowed down or reversed: its end
  }
  return std::fabs(deg(q[kElbow] - start_rad));
}

JointVector SimulatedParticipant::limit_weights(const JointVector& q, bool prosthesis_elbow) const {
  JointVector w = JointVector::Ones();
  for (int i = 0; i < kJointCount; ++i) {
    double lo = config_.limits.min_deg[i], hi = config_.limits.max_deg[i];
    if (i == kElbow && prosthesis_elbow) {
      lo = kEtwoSoftRom.min_flexion_deg;
      hi = kEtwoSoftRom.max_flexion_deg;
    }
    const double d = std::min(deg(q[i]) - lo, hi - deg(q[i]));
    const double m = config_.user.limit_margin_deg;
    if (d < m) w[i] = 1.0 + 30.0 * std::pow(1.0 - std::max(d, 0.0) / m, 2);
  }
  return w;
}

JointVector SimulatedParticipant::natural_command(const JointVector& q, const Eigen::Vector3d& v,
                                                  const Eigen::Vector3d& v_correction) {
  const UserParams& u = config_.user;
  const auto j = jacobian(q);
  const JointVector limits = limit_weights(q, false);
  const JointVector w = u.weights.cwiseProduct(limits);
  const JointVector posture = -u.posture_gain_per_s * u.posture_emphasis.cwiseProduct(q - q_pref_);
  // Unset: one velocity, one solution (the same bits as before the parameter existed).
  JointVector cmd;
  if (!u.has_correction_weights()) {
    cmd = solve_ik<kJointCount>(j, w, u.damping_m, v, posture);
  } else {
    // The transport with the posture preferences and `weights`; the correction on top, resolved
    // with its own weights (a least-effort correction, no posture pull of its own).
    const JointVector wc = u.resolved_correction_weights().cwiseProduct(limits);
    cmd = solve_ik<kJointCount>(j, w, u.damping_m, v - v_correction, posture) +
          weighted_pinv<kJointCount>(j, wc, u.damping_m) * v_correction;
  }
  if (u.elbow_self_motion_deg > 0.0) {
    // The elbow's self-motion, projected into the (weighted) null space: the other joints move
    // so that the pen stays (but for the damping's residual, which the pen loop corrects).
    JointVector e = JointVector::Zero();
    e[kElbow] = self_motion_rate_rad_s_;
    cmd += e - weighted_pinv<kJointCount>(j, w, u.damping_m) * (j * e);
  }
  return cmd;
}

JointVector SimulatedParticipant::prosthesis_command(
    double dt, const JointVector& q, double elbow_ext_obs_rad_s, const Eigen::Vector3d& v,
    const Eigen::Vector3d& v_intended, const Eigen::Vector3d& aim, double phi_est_deg) {
  const UserParams& u = config_.user;
  const auto j = jacobian(q);
  // 1. Plan as if the elbow were free: an internal, noise-free arm follows the reference with the
  //    natural arm's posture preferences and the plan's effort weights (the motor plan: the
  //    natural arm's unless the person has a strategy of its own for the prosthesis arm,
  //    UserParams::prosthesis_plan_weights). The wanted elbow
  //    speed is the plan's, plus a pull towards the plan's elbow angle (position-level, so that
  //    the elbow comes back with the pen on the return instead of being left where the reach put
  //    it, the shoulder and trunk then doing the return alone).
  const JointVector plan_qdot = plan_velocity(plan_q_, v_intended, aim);
  advance_plan(&plan_q_, plan_qdot, dt);
  const double plan_error_deg = deg(q[kElbow] - plan_q_[kElbow]);  // + = needs extension
  const double want_deg_s = -deg(plan_qdot[kElbow]) + u.plan_pull_per_s * plan_error_deg;
  intent_deg_s_ += (want_deg_s - intent_deg_s_) * (1.0 - std::exp(-dt / u.intent_smoothing_s));
  // Whether a release is worth it is decided on the plan's elbow speed: slow elbow motions, and
  //    offsets from the plan, are left to the shoulder and trunk (compensation) as long as they
  //    keep the pen on the reference; an elbow far off the plan while the pen falls behind (the
  //    posture no longer suits the path) is brought back.
  const bool recover = std::fabs(plan_error_deg) > u.plan_tolerance_deg &&
                       pen_lag_m_ > 0.5 * (u.lag_tolerance_m + u.lag_stop_m);
  const double intended_deg_s = recover ? want_deg_s
                                : v_intended.norm() < u.min_release_pen_speed_m_s
                                    ? 0.0
                                    : -deg(plan_qdot[kElbow]);
  const bool can_drive = config_.law != control::Mode::kLocked;
  // With CEAC a steady elbow speed r needs the trunk to keep moving at (zeta + r / lambda) / tau
  // (the reference chases it): slow elbow motions cost a lot of trunk per degree of elbow, so the
  // user drives the elbow only when that cost is below release_trunk_per_elbow (the paper: at
  // 1.5 cm/s the task became compensatory). With CCC a held lean drives the elbow at no such cost.
  double engage = u.engage_deg_s;
  if (config_.law == control::Mode::kCeac) {
    const double k = u.release_trunk_per_elbow * belief_.tau_s() - 1.0 / belief_.gain_per_s;
    engage = std::max(engage, k > 0 ? belief_.deadzone_deg / k : 1e9);
  }
  bool release = !engaged_ && std::fabs(intended_deg_s) > engage &&
                 std::fabs(intent_deg_s_) > engage && can_drive;
  if (u.release_min_excursion_deg > 0.0) {
    // Short elbow movements are not worth a release, however fast: judged once per movement
    // (the plan looked ahead), a declined one is compensated until the plan's elbow slows down
    // or turns (the end of the movement the look-ahead measured). Recovery is never declined.
    const double end_deg_s = 0.5 * engage;
    if (declined_direction_ != 0 && -deg(plan_qdot[kElbow]) * declined_direction_ < end_deg_s)
      declined_direction_ = 0;
    if (release && !recover) {
      const int direction = intended_deg_s > 0 ? 1 : -1;
      if (declined_direction_ != direction &&
          planned_excursion_deg(direction, end_deg_s, u.release_min_excursion_deg) <
              u.release_min_excursion_deg)
        declined_direction_ = direction;
      release = declined_direction_ != direction;
    }
  }
  if (release) engaged_ = true;
  if (engaged_ && std::fabs(intent_deg_s_) < 0.5 * engage) engaged_ = false;
  // Back at the end of the path, the pen there, the user catches the elbow and holds: bringing
  // the elbow on to where the plan has it would lift the pen off the line.
  if (path_finished_) engaged_ = false;
  const double request =
      engaged_ ? std::clamp(intent_deg_s_, -u.max_elbow_request_deg_s, u.max_elbow_request_deg_s)
               : 0.0;
  last_request_deg_s_ = request;

  // 2. Its belief of the controller's reference.
  if (config_.law == control::Mode::kCeac) {
    const double alpha = 1.0 - std::exp(-dt / belief_.tau_s());
    const double next = phi_ref_belief_ + alpha * (phi_est_deg - phi_ref_belief_);
    phi_ref_belief_ = std::max(next, std::min(phi_ref_belief_, phi_ref0_belief_));
  } else {
    phi_ref_belief_ = phi_ref0_belief_;
  }
  // 3. Release: lean ahead of the reference by zeta + request / lambda (corrected by what it
  //    sees the elbow do). Catch: the smallest trunk move that puts it back inside the deadzone.
  const double zeta = belief_.deadzone_deg, lambda = std::max(belief_.gain_per_s, 1e-3);
  const double rel = phi_est_deg - phi_ref_belief_;
  double lean;
  if (engaged_) {
    const double seen = deg(elbow_ext_obs_rad_s);
    lean_correction_deg_ += u.elbow_feedback_per_s * (request - seen) / lambda * dt;
    lean_correction_deg_ = std::clamp(lean_correction_deg_, -4.0, 4.0);
    lean = (request > 0 ? 1.0 : -1.0) * (zeta + std::fabs(request) / lambda) + lean_correction_deg_;
  } else {
    lean_correction_deg_ *= std::exp(-dt / 0.5);
    lean = std::clamp(rel, -u.catch_margin * zeta, u.catch_margin * zeta);
  }
  double phi_target = phi_ref_belief_ + lean;
  // CEAC: the freeze makes backward bending unnecessary, and a trained user does not bend back
  // behind its start posture (it finishes with the shoulder). With CCC it has no other way.
  if (config_.law == control::Mode::kCeac)
    phi_target = std::max(phi_target, phi_ref0_belief_ - u.catch_margin * zeta);
  double phidot_deg_s = u.trunk_gain_per_s * (phi_target - phi_est_deg);
  if (!engaged_) {
    // Not driving the elbow: the trunk still helps the pen (compensation), but slower than the
    // no-effect speed 2 pi f_c zeta it knows does not move the elbow.
    Eigen::Matrix<double, 3, 4> j4;
    j4 << j.col(kTrunkFlexion), j.col(kTrunkRotation), j.col(kShoulderFlexion),
        j.col(kShoulderAbduction);
    const Eigen::Vector4d w4(u.weights[kTrunkFlexion], u.weights[kTrunkRotation],
                             u.weights[kShoulderFlexion], u.weights[kShoulderAbduction]);
    const Eigen::Vector3d v4 = v + u.elbow_compensation * j.col(kElbow) * elbow_ext_obs_rad_s;
    const double slow = u.slow_trunk_fraction * 2.0 * kPi * belief_.cutoff_hz * zeta;
    phidot_deg_s += std::clamp(deg((weighted_pinv<4>(j4, w4, u.damping_m) * v4)[0]), -slow, slow);
  }
  phidot_deg_s =
      std::clamp(phidot_deg_s, -u.max_speed_deg_s[kTrunkFlexion], u.max_speed_deg_s[kTrunkFlexion]);
  // 4. The shoulder and trunk rotation put the pen where it should be, given what the trunk and
  //    the (observed) elbow are doing.
  Eigen::Matrix3d jr;
  jr << j.col(kTrunkRotation), j.col(kShoulderFlexion), j.col(kShoulderAbduction);
  const Eigen::Vector3d rest_v = v - j.col(kTrunkFlexion) * rad(phidot_deg_s) +
                                 u.elbow_compensation * j.col(kElbow) * elbow_ext_obs_rad_s;
  const JointVector lw = limit_weights(q, true);
  const Eigen::Vector3d wr(u.weights[kTrunkRotation] * lw[kTrunkRotation],
                           u.weights[kShoulderFlexion] * lw[kShoulderFlexion],
                           u.weights[kShoulderAbduction] * lw[kShoulderAbduction]);
  const Eigen::Vector3d prior =
      -u.posture_gain_per_s *
      Eigen::Vector3d(
          u.posture_emphasis[kTrunkRotation] * (q[kTrunkRotation] - q_pref_[kTrunkRotation]),
          u.posture_emphasis[kShoulderFlexion] * (q[kShoulderFlexion] - q_pref_[kShoulderFlexion]),
          u.posture_emphasis[kShoulderAbduction] *
              (q[kShoulderAbduction] - q_pref_[kShoulderAbduction]));
  const Eigen::Vector3d rest = solve_ik<3>(jr, wr, u.damping_m, rest_v, prior);
  JointVector cmd;
  cmd << rad(phidot_deg_s), rest[0], rest[1], rest[2], 0.0;
  return cmd;
}

StepOutput SimulatedParticipant::step(double dt, const ElbowFeedback& elbow, const TaskCue& cue) {
  const UserParams& u = config_.user;
  const bool prosthesis = config_.arm == ArmCondition::kProsthesis;
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 1e-3;
  if (prosthesis && elbow.valid) {
    elbow_flexion_rad_ = rad(elbow.flexion_deg);
    elbow_ext_rad_s_ = rad(elbow.extension_velocity_deg_s);
  }
  auto body_q = [&] {
    JointVector qb = q_;
    qb[kTrunkFlexion] += sway_rad_;
    if (prosthesis) qb[kElbow] = elbow_flexion_rad_;
    return qb;
  };
  history_.push_back({t_s_, body_q(), efference_, elbow_ext_rad_s_});
  while (history_.size() > 2 && history_[1].t_s <= t_s_ - u.delay_s) history_.pop_front();
  const Sample& seen = history_.front();  // newest sample at least delay_s old (or the oldest)

  // What the user believes now: delayed perception, own joints advanced by the efference copy,
  // the prosthesis extrapolated with its seen velocity.
  JointVector q_est = seen.q + (efference_ - seen.efference);
  if (prosthesis)
    q_est[kElbow] =
        seen.q[kElbow] - u.elbow_extrapolation * seen.elbow_ext_rad_s * (t_s_ - seen.t_s);
  const Eigen::Vector3d pen_est = body_.pen(q_est) - task_origin_;

  const Reference ref = reference(dt, pen_est, cue);
  path_finished_ =
      spec_.kind == TaskKind::kDrawing && ref.done && pen_lag_m_ < config_.user.lag_tolerance_m;
  // Drawing: the user presses the pen slightly into the surface (skin and straps give way), so
  // that small errors do not lift it.
  const Eigen::Vector3d aim =
      ref.p - Eigen::Vector3d(0, 0, spec_.kind == TaskKind::kDrawing ? u.press_depth_m : 0.0);
  Eigen::Vector3d error = aim - pen_est;
  if (u.pen_resolution_m > 0.0) {
    // Only what the eye resolves is corrected; drawing: along the surface (the height is felt
    // through the contact), reaching: in space.
    const bool drawing = spec_.kind == TaskKind::kDrawing;
    const double e = drawing ? std::hypot(error.x(), error.y()) : error.norm();
    const double visible = e > u.pen_resolution_m ? (e - u.pen_resolution_m) / e : 0.0;
    error.x() *= visible;
    error.y() *= visible;
    if (!drawing) error.z() *= visible;
  }
  Eigen::Vector3d v_correction = u.pen_gain_per_s * error;  // the feedback part
  Eigen::Vector3d v_des = ref.v + v_correction;
  if (v_des.norm() > u.max_pen_speed_m_s) {
    const double scale = u.max_pen_speed_m_s / v_des.norm();
    v_des *= scale;
    v_correction *= scale;
  }

  if (!prosthesis && u.elbow_self_motion_deg > 0.0) {
    // Two first-order stages (each correlation time c): a smooth offset of sd
    // elbow_self_motion_deg (the second stage of two equal ones has half the first's variance).
    const double c = std::max(u.elbow_self_motion_corr_s, 1e-3);
    const double as = std::exp(-dt / c);
    self_motion_drive_ = as * self_motion_drive_ + std::sqrt(1.0 - as * as) * gauss();
    const double next = as * self_motion_rad_ + (1.0 - as) * std::sqrt(2.0) *
                                                    rad(u.elbow_self_motion_deg) *
                                                    self_motion_drive_;
    self_motion_rate_rad_s_ = (next - self_motion_rad_) / dt;
    self_motion_rad_ = next;
  }
  JointVector cmd = prosthesis ? prosthesis_command(dt, q_est, seen.elbow_ext_rad_s, v_des, ref.v,
                                                    aim, deg(q_est[kTrunkFlexion]))
                               : natural_command(q_est, v_des, v_correction);
  for (int i = 0; i < kJointCount; ++i) {
    const double m = rad(u.max_speed_deg_s[i]);
    cmd[i] = std::clamp(cmd[i], -m, m);
  }
  if (prosthesis) cmd[kElbow] = 0.0;

  // Signal-dependent motor noise (band-limited), then integrate within the joint ranges.
  const double a = std::exp(-dt / u.motor_noise_corr_s), b = std::sqrt(1.0 - a * a);
  JointVector qdot;
  for (int i = 0; i < kJointCount; ++i) {
    motor_noise_[i] = a * motor_noise_[i] + b * gauss();
    qdot[i] = cmd[i] * (1.0 + u.motor_noise_fraction * motor_noise_[i]) +
              (prosthesis && i == kElbow ? 0.0 : rad(u.motor_noise_floor_deg_s) * motor_noise_[i]);
  }
  efference_ += cmd * dt;
  q_ += qdot * dt;
  for (int i = 0; i < kJointCount; ++i)
    q_[i] = std::clamp(q_[i], rad(config_.limits.min_deg[i]), rad(config_.limits.max_deg[i]));
  const double as = std::exp(-dt / u.sway_corr_s);
  sway_rad_ = as * sway_rad_ + std::sqrt(1.0 - as * as) * rad(u.sway_sd_deg) * gauss();
  t_s_ += dt;

  StepOutput out;
  out.t_s = t_s_;
  const JointVector qb = body_q();
  out.q_deg = qb * (180.0 / kPi);
  out.trunk_flexion_deg = out.q_deg[kTrunkFlexion];
  out.tracker_to_world = tracker_orientation(body_, qb);
  out.pen_true_m = body_.pen(qb) - task_origin_;
  constexpr double kMocapPenSd = 0.0003, kMocapAngleSd = 0.3;
  out.pen_m = out.pen_true_m + Eigen::Vector3d(gauss(), gauss(), gauss()) * kMocapPenSd;
  out.pen_m.z() = std::max(out.pen_m.z(), 0.0);  // the surface: the tip cannot go through it
  out.trunk_deg = out.q_deg[kTrunkFlexion] + kMocapAngleSd * gauss();
  out.shoulder_deg = out.q_deg[kShoulderFlexion] + kMocapAngleSd * gauss();
  out.elbow_deg = out.q_deg[kElbow] + kMocapAngleSd * gauss();
  out.reference_m = ref.p;
  out.user_elbow_request_deg_s = last_request_deg_s_;
  out.reference_done = ref.done;
  return out;
}

}  // namespace ceac::sim
