#pragma once
// The simulated study's population (issue 20, docs/simulation.md "Population"): the
// distributions the participants' user parameters are drawn from, once per participant and the
// same for both arms and every condition. The centres marked *fitted* were chosen by
// `ceac simulate fit` on the fitted rows of the validation table (sim/fit.hpp): the natural
// arm's, and for the prosthesis plan the prosthesis arm's elbow rows; the rest are set a priori.
#include <cstdint>
#include <random>
#include <string>

#include "sim/participant.hpp"

namespace ceac::sim {

struct Population {
  // Fitted (2026-12-18, docs/simulation.md "Fitted vs held out"): the lowest loss of three
  // `ceac simulate fit --participants 12 --repetitions 2 --rounds 1 --seed 2` runs, the restart
  //   --max-evaluations 100 --start medium_m_s=0.07976 --start fast_m_s=0.1883
  //   --start reach_speed_m_s=0.4835 --start elbow_weight=3.834 --start trunk_weight=10
  //   --start pen_resolution_m=0.001155
  // (loss 14.8 over the 13 fitted rows; from hand_set_population(): 65.5). The fit's participants
  // (seed 2) are not the study's (seed 1).
  double medium_m_s = 0.08167;      ///< fitted: cruise speed for the instruction MEDIUM (m/s)
  double fast_m_s = 0.2298;         ///< fitted: cruise speed for FAST (m/s)
  double reach_speed_m_s = 0.4898;  ///< fitted: reaching transport speed (m/s)
  /// fitted: natural elbow's effort weight (UserParams::weights) for the transport; run C's 3.453,
  /// refitted with the correction weight in run F (below).
  double elbow_weight = 3.652;
  double trunk_weight = 9.927;         ///< fitted: trunk flexion's effort weight
  double pen_resolution_m = 0.001193;  ///< fitted: pen errors below this are not corrected (m)
  /// fitted: the elbow's effort weight in the prosthesis arm's motor plan
  /// (UserParams::prosthesis_plan_weights), the person's own strategy for that arm. Run D: the
  /// six centres above held, `--free prosthesis_elbow_weight --max-evaluations 30` from 3.453
  /// (the natural elbow's: the plan before), loss 27.3 -> 21.7 over the 18 fitted rows (the
  /// prosthesis elbow rows' part 12.4 -> 6.9; the natural part 14.8, unchanged).
  double prosthesis_elbow_weight = 1.142;
  /// fitted: the natural elbow's effort weight for the fast feedback corrections
  /// (UserParams::correction_weights; the transport keeps elbow_weight; NaN = unset, the
  /// corrections resolved with the natural weights). Run F: the other centres held at the values
  /// above, `--free elbow_weight --free correction_elbow_weight --max-evaluations 40` from 3.453 /
  /// 3.453, loss 21.755 -> 21.603 over the 18 fitted rows (a gain within the loss' noise between
  /// neighbouring points, ~0.1: docs/simulation.md).
  double correction_elbow_weight = 1.123;
  /// The natural elbow's self-motion in the arm's null space (UserParams::elbow_self_motion_deg,
  /// sd in deg; its correlation time the UserParams default, 0.15 s). 0 = none, as before it.
  /// Run G (docs/simulation.md; free with elbow_weight, from 1 deg, 40 evaluations): the fit
  /// went to 0 (it lengthened the natural reaching time), so 0 it stays.
  double elbow_self_motion_deg = 0.0;
  /// The elbow excursion worth a release with the prosthesis (UserParams::
  /// release_min_excursion_deg, deg: shorter planned elbow movements are compensated). 0 = no
  /// such rule, as before it. Run H (docs/simulation.md; free with prosthesis_elbow_weight, from
  /// 10 deg / 1.142, 40 evaluations): best 12.8 deg / 1.098, loss 21.106, a gain over run F's
  /// 21.603 below the 0.5 fixed before the run, and the small path's elbow range did not move:
  /// rejected, so 0 it stays.
  double release_min_excursion_deg = 0.0;
  // Set a priori (not fitted).
  double slow_m_s = 0.040;       ///< cruise speed for SLOW (no natural SLOW time in the table)
  double stature_mean_m = 1.83;  ///< N(mean, sd) within the paper's 1.70-1.96 m
  double stature_sd_m = 0.07;
  double pace_sd = 0.25;       ///< own pace for the instructed speeds: x N(1, sd) in 0.6-1.6
  double reach_sd = 0.10;      ///< reaching speed x N(1, sd) in 0.7-1.3
  double delay_mean_s = 0.12;  ///< visuomotor delay N(mean, sd) in 0.08-0.16 s
  double delay_sd_s = 0.015;
  double pen_gain_sd = 0.10;  ///< pen gain x N(1, sd) in 0.7-1.3
  double noise_sd = 0.15;     ///< motor noise x N(1, sd) in 0.6-1.4
  /// Movement strategy: the elbow and trunk weights, the prosthesis plan's elbow weight and the
  /// correction elbow weight x exp(N(0, sd)) each (the elbow's self-motion and the release's
  /// excursion threshold likewise) (clipped at
  /// +-1), set before the fit, not on the SDs: people differ most in how they share a movement out.
  double weight_log_sd = 0.3;
};

/// The population with the values set by hand before the fit (UserParams, SpeedTable of issue
/// 4: MEDIUM 7.5, FAST 17 cm/s, transport 0.30 m/s, weights 0.6 / 10, perfect vision): where
/// `ceac simulate fit` starts, so that it re-derives Population's defaults.
Population hand_set_population();

/// One participant as drawn.
struct DrawnParticipant {
  std::string id;  ///< SIM01, SIM02, ...
  ParticipantConfig config;
  SpeedTable speeds;
  double pace = 1.0;
  std::string user_json;  ///< the drawn parameters, recorded in session.json
};

/// Draws participant `index` (1-based) from the population. The draws of participant i come
/// from `rng` in order, so the same seed gives the same participants; its trial seeds are
/// seed * 100 + index.
DrawnParticipant draw_participant(const Population& population, std::mt19937_64& rng, int index,
                                  uint64_t seed);

}  // namespace ceac::sim
