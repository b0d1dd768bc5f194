// The fit of the twin's population (issue 20, sim/fit.hpp) on synthetic problems: Nelder-Mead
// finds known minima, the population fit recovers known parameter values within their bounds,
// and the loss counts the fitted rows only.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/fit.hpp"

using namespace ceac;

TEST(SimFit, NelderMeadFindsTheMinimumOfAnIllConditionedQuadratic) {
  int calls = 0;
  auto f = [&](const std::vector<double>& x) {
    ++calls;
    return std::pow(x[0] - 1.5, 2) + 10 * std::pow(x[1] + 0.5, 2) + std::pow(x[2] - 0.2, 2) +
           0.5 * (x[0] - 1.5) * (x[2] - 0.2);
  };
  sim::NelderMeadOptions o;
  o.max_evaluations = 2000;
  o.initial_step = 0.5;
  o.f_tolerance = 1e-14;
  o.x_tolerance = 1e-7;
  const auto r = sim::nelder_mead(f, {0.0, 0.0, 0.0}, o);
  EXPECT_NEAR(r.x[0], 1.5, 1e-4);
  EXPECT_NEAR(r.x[1], -0.5, 1e-4);
  EXPECT_NEAR(r.x[2], 0.2, 1e-4);
  EXPECT_LT(r.f, 1e-8);
  EXPECT_EQ(r.evaluations, calls);
  EXPECT_LT(r.evaluations, 2000);  // it converged, not ran out
}

TEST(SimFit, NelderMeadSolvesRosenbrockAndStopsAtItsBudget) {
  auto rosen = [](const std::vector<double>& x) {
    return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
  };
  sim::NelderMeadOptions o;
  o.max_evaluations = 3000;
  o.initial_step = 0.5;
  o.f_tolerance = 1e-16;
  o.x_tolerance = 1e-9;
  const auto r = sim::nelder_mead(rosen, {-1.2, 1.0}, o);
  EXPECT_NEAR(r.x[0], 1.0, 1e-3);
  EXPECT_NEAR(r.x[1], 1.0, 2e-3);
  int calls = 0;
  auto counted = [&](const std::vector<double>& x) { return ++calls, rosen(x); };
  o.max_evaluations = 10;
  const auto cut = sim::nelder_mead(counted, {-1.2, 1.0}, o);
  EXPECT_EQ(calls, 10);  // the budget is exact, whatever step the search is in
  EXPECT_EQ(cut.evaluations, 10);
  EXPECT_LT(cut.f, rosen({-1.2, 1.0}));  // the best point it evaluated
  EXPECT_THROW(sim::nelder_mead(rosen, {}, o), std::invalid_argument);
}

TEST(SimFit, PopulationFitRecoversKnownParametersOfASyntheticModel) {
  // A synthetic "study": each parameter shows up in an observable, as in the real table
  // (speeds -> completion times, resolution -> precision, weights -> ROM); the paper's numbers
  // are the observables of a known population.
  sim::Population truth;
  truth.medium_m_s = 0.062;
  truth.fast_m_s = 0.21;
  truth.reach_speed_m_s = 0.41;
  truth.elbow_weight = 2.4;
  truth.trunk_weight = 6.0;
  truth.pen_resolution_m = 0.0012;
  truth.prosthesis_elbow_weight = 0.9;
  truth.correction_elbow_weight = 0.3;
  truth.elbow_self_motion_deg = 1.7;
  truth.release_min_excursion_deg = 12.0;
  auto observe = [](const sim::Population& p) {
    return std::vector<double>{1.5 / p.medium_m_s,
                               1.5 / p.fast_m_s + 0.2 / p.medium_m_s,
                               9 * 2 + 3.0 / p.reach_speed_m_s,
                               60 / std::sqrt(p.elbow_weight) + 2 * p.trunk_weight,
                               40 / std::sqrt(p.trunk_weight),
                               0.4 + 600 * p.pen_resolution_m,
                               50 / std::sqrt(p.prosthesis_elbow_weight),
                               30 / std::sqrt(p.correction_elbow_weight) + p.elbow_weight,
                               50 + 20 * p.elbow_self_motion_deg,
                               30 + 2 * p.release_min_excursion_deg};
  };
  const auto target = observe(truth);
  auto loss = [&](const sim::Population& p) {
    const auto o = observe(p);
    double l = 0;
    for (size_t i = 0; i < o.size(); ++i) l += std::pow((o[i] - target[i]) / (0.1 * target[i]), 2);
    return l;
  };
  sim::NelderMeadOptions o;
  o.max_evaluations = 3000;
  o.f_tolerance = 1e-14;
  o.x_tolerance = 1e-8;
  int seen = 0;
  sim::Population start = sim::hand_set_population();  // far from the truth
  // Not on its bound: the simplex's first step there can leave the clamped region flat (as the
  // real run H starts at 10 deg).
  start.release_min_excursion_deg = 4.0;
  const auto fit = sim::fit_population(start, sim::fit_parameters(), loss, o,
                                       [&](const sim::FitEvaluation&) { ++seen; });
  EXPECT_GT(fit.start_loss, 10.0);
  EXPECT_LT(fit.loss, 1e-6);
  EXPECT_EQ(seen, static_cast<int>(fit.history.size()));
  EXPECT_NEAR(fit.population.medium_m_s, truth.medium_m_s, 1e-3 * truth.medium_m_s);
  EXPECT_NEAR(fit.population.fast_m_s, truth.fast_m_s, 1e-3 * truth.fast_m_s);
  EXPECT_NEAR(fit.population.reach_speed_m_s, truth.reach_speed_m_s, 1e-3);
  EXPECT_NEAR(fit.population.elbow_weight, truth.elbow_weight, 1e-2);
  EXPECT_NEAR(fit.population.trunk_weight, truth.trunk_weight, 1e-2);
  EXPECT_NEAR(fit.population.pen_resolution_m, truth.pen_resolution_m, 1e-5);
  EXPECT_NEAR(fit.population.prosthesis_elbow_weight, truth.prosthesis_elbow_weight, 1e-2);
  EXPECT_NEAR(fit.population.correction_elbow_weight, truth.correction_elbow_weight, 1e-2);
  EXPECT_NEAR(fit.population.elbow_self_motion_deg, truth.elbow_self_motion_deg, 1e-2);
  EXPECT_NEAR(fit.population.release_min_excursion_deg, truth.release_min_excursion_deg, 1e-2);
  // What the fit does not search is left as it was.
  EXPECT_EQ(fit.population.pace_sd, start.pace_sd);
  EXPECT_EQ(fit.population.slow_m_s, start.slow_m_s);
}

TEST(SimFit, PopulationFitKeepsValuesWithinTheirBounds) {
  // The optimum of this loss lies beyond the upper bound of every parameter.
  auto loss = [](const sim::Population& p) { return -p.elbow_weight - 1000 * p.pen_resolution_m; };
  const std::vector<sim::FitParameter> params = {sim::fit_parameters()[3],
                                                 sim::fit_parameters()[5]};
  sim::NelderMeadOptions o;
  o.max_evaluations = 200;
  const auto fit = sim::fit_population(sim::Population{}, params, loss, o);
  for (const auto& e : fit.history) {
    EXPECT_LE(e.values[0], params[0].upper);
    EXPECT_GE(e.values[0], params[0].lower);
    EXPECT_LE(e.values[1], params[1].upper);
    EXPECT_GE(e.values[1], params[1].lower);
  }
  EXPECT_NEAR(fit.population.elbow_weight, params[0].upper, 1e-9);
  EXPECT_NEAR(fit.population.pen_resolution_m, params[1].upper, 1e-12);
  sim::Population outside;
  outside.elbow_weight = 100;
  EXPECT_THROW(sim::fit_population(outside, params, loss, o), std::invalid_argument);
}

TEST(SimFit, LossCountsTheFittedRowsOnly) {
  std::vector<sim::ValidationRow> rows;
  for (const auto& p : sim::paper_numbers()) {
    sim::ValidationRow r;
    r.paper = p;
    r.n = 4;
    // Fitted rows 1 SD high, held-out rows far off: only the first count.
    r.sim_mean = p.fitted ? p.mean + p.sd : p.mean + 50 * p.sd;
    rows.push_back(r);
  }
  int fitted = 0;
  for (const auto& r : rows) fitted += r.paper.fitted;
  EXPECT_EQ(fitted, 18);
  EXPECT_NEAR(sim::fit_loss(rows), fitted, 1e-9);
  // The fitted prosthesis rows are its elbow rows (the prosthesis plan's): 5 of them, the
  // prosthesis' times, precision, trunk and smoothness rows are all held out.
  int prosthesis_fitted = 0;
  for (const auto& r : rows) {
    if (r.paper.fitted && r.paper.arm == "prosthesis") {
      ++prosthesis_fitted;
      EXPECT_NE(r.paper.metric.find("elbow"), std::string::npos) << r.paper.metric;
    }
  }
  EXPECT_EQ(prosthesis_fitted, 5);
  // So the fit simulates both arms.
  EXPECT_EQ(sim::fit_set_arms().size(), 2u);
  // A fitted row without a simulated value is penalised, not skipped.
  for (auto& r : rows)
    if (r.paper.fitted) {
      r.n = 0;
      r.sim_mean = std::nan("");
      break;
    }
  EXPECT_NEAR(sim::fit_loss(rows), fitted - 1 + 100, 1e-9);
}

TEST(SimPopulation, TheProsthesisPlanIsDrawnPerParticipantWithoutChangingTheOtherDraws) {
  auto draw = [](const sim::Population& pop) {
    std::mt19937_64 rng(5);
    std::vector<sim::DrawnParticipant> out;
    for (int i = 1; i <= 4; ++i) out.push_back(sim::draw_participant(pop, rng, i, 5));
    return out;
  };
  sim::Population a, b;
  b.prosthesis_elbow_weight = 4 * a.prosthesis_elbow_weight;
  const auto da = draw(a), db = draw(b);
  for (size_t i = 0; i < da.size(); ++i) {
    const sim::UserParams &ua = da[i].config.user, &ub = db[i].config.user;
    // Every other drawn value as it was: the natural arm's trials cannot change.
    EXPECT_EQ(da[i].config.stature_m, db[i].config.stature_m);
    EXPECT_EQ(ua.weights, ub.weights);
    EXPECT_EQ(ua.delay_s, ub.delay_s);
    EXPECT_EQ(da[i].speeds.fast_m_s, db[i].speeds.fast_m_s);
    // The plan's elbow weight scales with its centre, its per-participant factor within e^+-1.
    const double wa = ua.prosthesis_plan_weights[sim::kElbow];
    EXPECT_NEAR(ub.prosthesis_plan_weights[sim::kElbow], 4 * wa, 1e-12 * wa);
    EXPECT_GE(wa, a.prosthesis_elbow_weight * std::exp(-1.0));
    EXPECT_LE(wa, a.prosthesis_elbow_weight * std::exp(1.0));
    // Only the elbow of the plan is the person's own; the plan's other joints are natural.
    EXPECT_TRUE(std::isnan(ua.prosthesis_plan_weights[sim::kTrunkFlexion]));
    EXPECT_NE(da[i].user_json.find("\"prosthesis_elbow_weight\""), std::string::npos);
  }
  // People differ in it (the spread), and not in lockstep with the natural elbow.
  EXPECT_NE(da[0].config.user.prosthesis_plan_weights[sim::kElbow],
            da[1].config.user.prosthesis_plan_weights[sim::kElbow]);
  sim::Population none = a;
  none.weight_log_sd = 0.0;
  EXPECT_EQ(draw(none)[2].config.user.prosthesis_plan_weights[sim::kElbow],
            a.prosthesis_elbow_weight);
}

TEST(SimPopulation, TheCorrectionWeightIsDrawnPerParticipantWithoutChangingTheOtherDraws) {
  auto draw = [](const sim::Population& pop) {
    std::mt19937_64 rng(5);
    std::vector<sim::DrawnParticipant> out;
    for (int i = 1; i <= 4; ++i) out.push_back(sim::draw_participant(pop, rng, i, 5));
    return out;
  };
  sim::Population unset, a, b;
  unset.correction_elbow_weight = std::numeric_limits<double>::quiet_NaN();  // as before
  a.correction_elbow_weight = 0.5;
  b.correction_elbow_weight = 2.0;
  const auto du = draw(unset), da = draw(a), db = draw(b);
  for (size_t i = 0; i < da.size(); ++i) {
    const sim::UserParams &uu = du[i].config.user, &ua = da[i].config.user, &ub = db[i].config.user;
    // Unset stays unset: the natural commands of before.
    EXPECT_FALSE(uu.has_correction_weights());
    EXPECT_NE(du[i].user_json.find("\"correction_elbow_weight\":null"), std::string::npos);
    // Every other drawn value as it was (its factor has a stream of its own).
    EXPECT_EQ(uu.weights, ua.weights);
    EXPECT_EQ(uu.prosthesis_plan_weights[sim::kElbow], ua.prosthesis_plan_weights[sim::kElbow]);
    EXPECT_EQ(du[i].config.stature_m, da[i].config.stature_m);
    EXPECT_EQ(du[i].speeds.fast_m_s, da[i].speeds.fast_m_s);
    // The elbow's correction weight scales with its centre, its factor within e^+-1; the other
    // joints correct with their natural weights.
    const double wa = ua.correction_weights[sim::kElbow];
    EXPECT_NEAR(ub.correction_weights[sim::kElbow], 4 * wa, 1e-12 * wa);
    EXPECT_GE(wa, 0.5 * std::exp(-1.0));
    EXPECT_LE(wa, 0.5 * std::exp(1.0));
    EXPECT_TRUE(std::isnan(ua.correction_weights[sim::kShoulderFlexion]));
    EXPECT_NE(da[i].user_json.find("\"correction_elbow_weight\":"), std::string::npos);
  }
  EXPECT_NE(da[0].config.user.correction_weights[sim::kElbow],
            da[1].config.user.correction_weights[sim::kElbow]);
  // Not in lockstep with the transport's elbow weight.
  EXPECT_NE(
      da[0].config.user.correction_weights[sim::kElbow] / da[0].config.user.weights[sim::kElbow],
      da[1].config.user.correction_weights[sim::kElbow] / da[1].config.user.weights[sim::kElbow]);
}

TEST(SimPopulation, TheElbowSelfMotionIsDrawnPerParticipantWithoutChangingTheOtherDraws) {
  auto draw = [](const sim::Population& pop) {
    std::mt19937_64 rng(5);
    std::vector<sim::DrawnParticipant> out;
    for (int i = 1; i <= 4; ++i) out.push_back(sim::draw_participant(pop, rng, i, 5));
    return out;
  };
  sim::Population none, a;
  none.elbow_self_motion_deg = 0.0;
  a.elbow_self_motion_deg = 2.0;
  const auto dn = draw(none), da = draw(a);
  for (size_t i = 0; i < da.size(); ++i) {
    const sim::UserParams &un = dn[i].config.user, &ua = da[i].config.user;
    EXPECT_EQ(un.elbow_self_motion_deg, 0.0);  // none stays none: the trials of before
    EXPECT_EQ(un.weights, ua.weights);
    EXPECT_EQ(un.correction_weights[sim::kElbow], ua.correction_weights[sim::kElbow]);
    EXPECT_EQ(un.prosthesis_plan_weights[sim::kElbow], ua.prosthesis_plan_weights[sim::kElbow]);
    EXPECT_EQ(dn[i].speeds.fast_m_s, da[i].speeds.fast_m_s);
    EXPECT_GE(ua.elbow_self_motion_deg, 2.0 * std::exp(-1.0));
    EXPECT_LE(ua.elbow_self_motion_deg, 2.0 * std::exp(1.0));
    EXPECT_NE(da[i].user_json.find("\"elbow_self_motion_deg\":"), std::string::npos);
  }
  EXPECT_NE(da[0].config.user.elbow_self_motion_deg, da[1].config.user.elbow_self_motion_deg);
}

TEST(SimPopulation, TheReleaseExcursionIsDrawnPerParticipantWithoutChangingTheOtherDraws) {
  auto draw = [](const sim::Population& pop) {
    std::mt19937_64 rng(5);
    std::vector<sim::DrawnParticipant> out;
    for (int i = 1; i <= 4; ++i) out.push_back(sim::draw_participant(pop, rng, i, 5));
    return out;
  };
  sim::Population none, a;
  none.release_min_excursion_deg = 0.0;
  a.release_min_excursion_deg = 10.0;
  const auto dn = draw(none), da = draw(a);
  for (size_t i = 0; i < da.size(); ++i) {
    const sim::UserParams &un = dn[i].config.user, &ua = da[i].config.user;
    EXPECT_EQ(un.release_min_excursion_deg, 0.0);  // none stays none: the trials of before
    EXPECT_EQ(un.weights, ua.weights);
    EXPECT_EQ(un.correction_weights[sim::kElbow], ua.correction_weights[sim::kElbow]);
    EXPECT_EQ(un.prosthesis_plan_weights[sim::kElbow], ua.prosthesis_plan_weights[sim::kElbow]);
    EXPECT_EQ(un.elbow_self_motion_deg, ua.elbow_self_motion_deg);
    EXPECT_EQ(dn[i].config.stature_m, da[i].config.stature_m);
    EXPECT_EQ(dn[i].speeds.fast_m_s, da[i].speeds.fast_m_s);
    EXPECT_GE(ua.release_min_excursion_deg, 10.0 * std::exp(-1.0));
    EXPECT_LE(ua.release_min_excursion_deg, 10.0 * std::exp(1.0));
    EXPECT_NE(da[i].user_json.find("\"release_min_excursion_deg\":"), std::string::npos);
  }
  EXPECT_NE(da[0].config.user.release_min_excursion_deg,
            da[1].config.user.release_min_excursion_deg);
}
