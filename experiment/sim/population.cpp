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
  p.prosthesis_elbow_weight = 0.6;    // before: the natural plan, the natural elbow's 0.6
  p.correction_elbow_weight = 0.6;    // before: the corrections with the natural elbow's 0.6
  p.elbow_self_motion_deg = 0.0;      // before: none
  p.release_min_excursion_deg = 0.0;  // before: every fast enough movement released
  return p;
}

namespace {
/// exp(N(0, log_sd)) clipped at e^+-1, from a stream of its own for (seed, participant, tag).
double own_stream_factor(double log_sd, uint64_t seed, int index, uint32_t tag) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                    static_cast<uint32_t>(index), tag};
  std::mt19937_64 rng(seq);
  std::normal_distribution<double> n(0.0, 1.0);
  return std::exp(std::clamp(log_sd * n(rng), -1.0, 1.0));
}
}  // namespace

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
  // The strategy weights added later (the prosthesis plan, the corrections, the self-motion)
  // each draw from a stream of their own: they leave every draw above, and so the trials of
  // the population before them, as they were.
  const double plan_factor = own_stream_factor(pop.weight_log_sd, seed, index, 0x706c616eu);
  const double correction_factor = own_stream_factor(pop.weight_log_sd, seed, index, 0x636f7272u);
  const double self_factor = own_stream_factor(pop.weight_log_sd, seed, index, 0x73656c66u);
  const double excursion_factor = own_stream_factor(pop.weight_log_sd, seed, index, 0x72657863u);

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
  // 0 stays 0 too: no look-ahead, the prosthesis trials as before the rule.
  c.user.release_min_excursion_deg = pop.release_min_excursion_deg * excursion_factor;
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
          {"release_min_excursion_deg", c.user.release_min_excursion_deg},
          {"cruise_speeds_m_s", {d.speeds.slow_m_s, d.speeds.medium_m_s, d.speeds.fast_m_s}}}
          .dump();
  return d;
}

}  // namespace ceac::sim
