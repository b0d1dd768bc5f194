#include "sim/population.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace ceac::sim {

Population hand_set_population() {
  Population p;
  p.medium_m_s = 0.075;
  p.fast_m_s = 0.170;
  p.reach_speed_m_s = 0.30;
  p.elbow_weight = 0.6;
  p.trunk_weight = 10.0;
  p.pen_resolution_m = 0.0;
  p.prosthesis_elbow_weight = 0.6;  // before: the natural plan, the natural elbow's 0.6
  p.correction_elbow_weight = 0.6;  // before: the corrections with the natural elbow's 0.6
  p.elbow_self_motion_deg = 0.0;    // before: none
  return p;
}

DrawnParticipant draw_participant(const Population& pop, std::mt19937_64& rng, int index,
                                  uint64_t seed) {
  std::normal_distribution<double> n(0.0, 1.0);
  // The order of the draws is part of the study's reproducibility (same seed, same people).
  const double stature_m = std::clamp(pop.stature_mean_m + pop.stature_sd_m * n(rng), 1.70, 1.96);
  const double pace = std::clamp(1.0 + pop.pace_sd * n(rng), 0.6, 1.6);
  const double reach = std::clamp(1.0 + pop.reach_sd * n(rng), 0.7, 1.3);
  const double delay_s = std::clamp(pop.delay_mean_s + pop.delay_sd_s * n(rng), 0.08, 0.16);
  const double pen_gain = std::clamp(1.0 + pop.pen_gain_sd * n(rng), 0.7, 1.3);
  const double noise = std::clamp(1.0 + pop.noise_sd * n(rng), 0.6, 1.4);
  // Drawn even when the spread is 0, so that the other draws do not depend on it.
  const double elbow_factor = std::exp(std::clamp(pop.weight_log_sd * n(rng), -1.0, 1.0));
  const double trunk_factor = std::exp(std::clamp(pop.weight_log_sd * n(rng), -1.0, 1.0));
  // The prosthesis plan's factor from a stream of its own (participant and seed): added after
  // the draws above, it leaves every other drawn value, and so the natural arm's trials, as
  // they were.
  std::seed_seq plan_seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                         static_cast<uint32_t>(index), 0x706c616eu};
  std::mt19937_64 plan_rng(plan_seq);
  std::normal_distribution<double> plan_n(0.0, 1.0);  // n's saved value is rng's: not shared
  const double plan_factor = std::exp(std::clamp(pop.weight_log_sd * plan_n(plan_rng), -1.0, 1.0));
  // The correction weight's factor, likewise from a stream of its own.
  std::seed_seq correction_seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                               static_cast<uint32_t>(index), 0x636f7272u};
  std::mt19937_64 correction_rng(correction_seq);
  std::normal_distribution<double> correction_n(0.0, 1.0);
  const double correction_factor =
      std::exp(std::clamp(pop.weight_log_sd * correction_n(correction_rng), -1.0, 1.0));
  // The self-motion's factor, likewise.
  std::seed_seq self_seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                         static_cast<uint32_t>(index), 0x73656c66u};
  std::mt19937_64 self_rng(self_seq);
  std::normal_distribution<double> self_n(0.0, 1.0);
  const double self_factor = std::exp(std::clamp(pop.weight_log_sd * self_n(self_rng), -1.0, 1.0));

  DrawnParticipant d;
  char id[16];
  std::snprintf(id, sizeof id, "SIM%02d", index);
  d.id = id;
  d.pace = pace;
  ParticipantConfig& c = d.config;
  c.stature_m = stature_m;
  c.seed = seed * 100 + static_cast<uint64_t>(index);
  c.user.reach_speed_m_s = pop.reach_speed_m_s * reach;
  c.user.delay_s = delay_s;
  c.user.pen_gain_per_s *= pen_gain;
  c.user.motor_noise_fraction *= noise;
  c.user.weights[kElbow] = pop.elbow_weight * elbow_factor;
  c.user.weights[kTrunkFlexion] = pop.trunk_weight * trunk_factor;
  c.user.pen_resolution_m = pop.pen_resolution_m;
  c.user.prosthesis_plan_weights[kElbow] = pop.prosthesis_elbow_weight * plan_factor;
  // Unset (NaN) stays unset: the natural arm's commands as before the parameter.
  c.user.correction_weights[kElbow] = pop.correction_elbow_weight * correction_factor;
  c.user.elbow_self_motion_deg = pop.elbow_self_motion_deg * self_factor;  // 0 stays 0
  d.speeds.slow_m_s = pop.slow_m_s * pace;
  d.speeds.medium_m_s = pop.medium_m_s * pace;
  d.speeds.fast_m_s = pop.fast_m_s * pace;
  d.user_json =
      nlohmann::json{
          {"pace", pace},
          {"reach_speed_m_s", c.user.reach_speed_m_s},
          {"delay_s", delay_s},
          {"pen_gain_per_s", c.user.pen_gain_per_s},
          {"motor_noise_fraction", c.user.motor_noise_fraction},
          {"elbow_weight", c.user.weights[kElbow]},
          {"trunk_weight", c.user.weights[kTrunkFlexion]},
          {"pen_resolution_m", c.user.pen_resolution_m},
          {"prosthesis_elbow_weight", c.user.prosthesis_plan_weights[kElbow]},
          // null when unset (NaN): the natural weights
          {"correction_elbow_weight", std::isnan(c.user.correction_weights[kElbow])
                                          ? nlohmann::json(nullptr)
                                          : nlohmann::json(c.user.correction_weights[kElbow])},
          {"elbow_self_motion_deg", c.user.elbow_self_motion_deg},
          {"cruise_speeds_m_s", {d.speeds.slow_m_s, d.speeds.medium_m_s, d.speeds.fast_m_s}}}
          .dump();
  return d;
}

}  // namespace ceac::sim
