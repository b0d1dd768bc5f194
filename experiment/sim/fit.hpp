#pragma once
// The fit of the simulated population's parameters (issue 20; `ceac simulate fit`,
// docs/simulation.md "Fitted vs held out"): a Nelder-Mead search over a few population centres
// minimising the sum of squared z-scores (simulated mean - paper mean) / paper SD over the
// validation table's *fitted* rows only (PaperNumber::fitted: the natural arm's, and the
// prosthesis arm's elbow rows). Nothing is set per condition: every parameter is a property of
// the person, the same for every task and condition (the prosthesis plan's weight: the same for
// every task and condition of the prosthesis arm).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/population.hpp"
#include "sim/study.hpp"
#include "sim/validation.hpp"

namespace ceac::sim {

struct NelderMeadOptions {
  int max_evaluations = 60;
  double initial_step = 0.15;  ///< simplex edge, in the search's (unit) coordinates
  double f_tolerance = 1e-4;   ///< stop when the simplex's values agree to this (relative) ...
  double x_tolerance = 1e-4;   ///< ... and its vertices to this (absolute)
};
struct NelderMeadResult {
  std::vector<double> x;
  double f = 0.0;
  int evaluations = 0;
};
/// Minimises f from x0 (the standard coefficients: reflection 1, expansion 2, contraction 0.5,
/// shrink 0.5). Deterministic; calls f at most max_evaluations times. Throws
/// std::invalid_argument for an empty x0.
NelderMeadResult nelder_mead(const std::function<double(const std::vector<double>&)>& f,
                             const std::vector<double>& x0, const NelderMeadOptions& options = {});

/// A population centre the fit may move, within [lower, upper] (searched in log scale if
/// log_scale: weights and speeds are ratios).
struct FitParameter {
  std::string name;
  double Population::*field;
  double lower, upper;
  bool log_scale;
};
/// The free parameters of the fit (docs/simulation.md): MEDIUM and FAST cruise speeds, the
/// reaching transport speed, the natural elbow's and the trunk's effort weights, the pen's
/// visual resolution, the prosthesis plan's elbow weight, the natural elbow's weight for the
/// fast corrections and its self-motion, the release's excursion threshold.
const std::vector<FitParameter>& fit_parameters();

/// Sum over the fitted rows of ((sim mean - paper mean) / paper SD)^2; a fitted row without a
/// simulated value counts 100.
double fit_loss(const std::vector<ValidationRow>& rows);

struct FitEvaluation {
  std::vector<double> values;  ///< in the order of the parameters
  double loss = 0.0;
};
struct FitResult {
  Population population;  ///< the start with the best values found
  double start_loss = 0.0, loss = 0.0;
  std::vector<FitEvaluation> history;
};
/// Searches `parameters` of `start` to minimise `loss_of` (any function of the population: the
/// study's loss below, or a synthetic one in the tests). Values are kept within the bounds.
FitResult fit_population(const Population& start, const std::vector<FitParameter>& parameters,
                         const std::function<double(const Population&)>& loss_of,
                         const NelderMeadOptions& options = {},
                         const std::function<void(const FitEvaluation&)>& on_evaluation = {});

/// The arms the fitted rows need: the natural arm, and the prosthesis if a fitted row is its.
std::vector<ArmCondition> fit_set_arms();

/// What one evaluation of the real fit runs: `options.participants` drawn from the population
/// (the study's seed scheme) perform the protocol with fit_set_arms() (options.arms ignored),
/// their sessions are written to `options.output` (replaced), and the table is computed as
/// `ceac simulate study` computes it. Returns the rows (fit_loss of them is the loss).
std::vector<ValidationRow> fit_set_rows(const Population& population, const StudyOptions& options);

}  // namespace ceac::sim
