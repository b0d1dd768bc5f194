#include "sim/fit.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <stdexcept>

namespace ceac::sim {

NelderMeadResult nelder_mead(const std::function<double(const std::vector<double>&)>& f,
                             const std::vector<double>& x0, const NelderMeadOptions& o) {
  const size_t n = x0.size();
  if (n == 0) throw std::invalid_argument("nelder_mead: no parameters");
  using Point = std::vector<double>;
  NelderMeadResult r;
  // Past the budget a point counts as worst without being evaluated, so the search stops after
  // exactly max_evaluations calls and returns the best point it did evaluate.
  auto eval = [&](const Point& x) {
    if (r.evaluations >= o.max_evaluations) return 1e300;
    ++r.evaluations;
    const double v = f(x);
    return std::isfinite(v) ? v : 1e300;
  };
  std::vector<Point> s(n + 1, x0);
  for (size_t i = 0; i < n; ++i) s[i + 1][i] += o.initial_step;
  std::vector<double> fs(n + 1);
  for (size_t i = 0; i <= n; ++i) fs[i] = eval(s[i]);
  auto combine = [&](const Point& a, const Point& b, double t) {  // a + t (b - a)
    Point p(n);
    for (size_t k = 0; k < n; ++k) p[k] = a[k] + t * (b[k] - a[k]);
    return p;
  };
  std::vector<size_t> order(n + 1);
  while (r.evaluations < o.max_evaluations) {
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return fs[a] < fs[b]; });
    const size_t best = order.front(), worst = order.back(), second = order[n - 1];
    double spread_x = 0;
    for (size_t i = 0; i <= n; ++i)
      for (size_t k = 0; k < n; ++k) spread_x = std::max(spread_x, std::fabs(s[i][k] - s[best][k]));
    if (std::fabs(fs[worst] - fs[best]) <= o.f_tolerance * (std::fabs(fs[best]) + o.f_tolerance) &&
        spread_x <= o.x_tolerance)
      break;
    Point centroid(n, 0.0);
    for (size_t i = 0; i <= n; ++i)
      if (i != worst)
        for (size_t k = 0; k < n; ++k) centroid[k] += s[i][k] / static_cast<double>(n);
    const Point xr = combine(centroid, s[worst], -1.0);
    const double fr = eval(xr);
    if (fr < fs[best]) {
      const Point xe = combine(centroid, s[worst], -2.0);
      const double fe = eval(xe);
      if (fe < fr)
        s[worst] = xe, fs[worst] = fe;
      else
        s[worst] = xr, fs[worst] = fr;
    } else if (fr < fs[second]) {
      s[worst] = xr, fs[worst] = fr;
    } else {
      // Contract towards the better of the worst vertex and its reflection.
      const bool outside = fr < fs[worst];
      const Point xc = combine(centroid, outside ? xr : s[worst], 0.5);
      const double fc = eval(xc);
      if (fc < std::min(fr, fs[worst])) {
        s[worst] = xc, fs[worst] = fc;
      } else {
        for (size_t i = 0; i <= n; ++i)
          if (i != best) {
            s[i] = combine(s[best], s[i], 0.5);
            fs[i] = eval(s[i]);
          }
      }
    }
  }
  const size_t best = static_cast<size_t>(std::min_element(fs.begin(), fs.end()) - fs.begin());
  r.x = s[best];
  r.f = fs[best];
  return r;
}

const std::vector<FitParameter>& fit_parameters() {
  static const std::vector<FitParameter> p = {
      {"medium_m_s", &Population::medium_m_s, 0.04, 0.15, true},
      {"fast_m_s", &Population::fast_m_s, 0.08, 0.35, true},
      {"reach_speed_m_s", &Population::reach_speed_m_s, 0.15, 0.8, true},
      {"elbow_weight", &Population::elbow_weight, 0.2, 10.0, true},
      {"trunk_weight", &Population::trunk_weight, 2.0, 50.0, true},
      {"pen_resolution_m", &Population::pen_resolution_m, 0.0, 0.004, false},
      {"prosthesis_elbow_weight", &Population::prosthesis_elbow_weight, 0.05, 10.0, true},
      {"correction_elbow_weight", &Population::correction_elbow_weight, 0.02, 10.0, true},
      {"elbow_self_motion_deg", &Population::elbow_self_motion_deg, 0.0, 8.0, false},
      {"release_min_excursion_deg", &Population::release_min_excursion_deg, 0.0, 40.0, false},
  };
  return p;
}

double fit_loss(const std::vector<ValidationRow>& rows) {
  double loss = 0.0;
  for (const ValidationRow& r : rows) {
    if (!r.paper.fitted) continue;
    if (r.n == 0 || !std::isfinite(r.sim_mean)) {
      loss += 100.0;
      continue;
    }
    const double z = (r.sim_mean - r.paper.mean) / r.paper.sd;
    loss += z * z;
  }
  return loss;
}

namespace {
// The search runs in unit coordinates: 0 = lower bound, 1 = upper (log scale where asked).
double to_unit(const FitParameter& p, double v) {
  if (p.log_scale)
    return (std::log(v) - std::log(p.lower)) / (std::log(p.upper) - std::log(p.lower));
  return (v - p.lower) / (p.upper - p.lower);
}
double from_unit(const FitParameter& p, double u) {
  u = std::clamp(u, 0.0, 1.0);
  // Clamped again: exp(log(upper)) may round above the bound.
  const double v = p.log_scale
                       ? std::exp(std::log(p.lower) + u * (std::log(p.upper) - std::log(p.lower)))
                       : p.lower + u * (p.upper - p.lower);
  return std::clamp(v, p.lower, p.upper);
}
}  // namespace

FitResult fit_population(const Population& start, const std::vector<FitParameter>& parameters,
                         const std::function<double(const Population&)>& loss_of,
                         const NelderMeadOptions& options,
                         const std::function<void(const FitEvaluation&)>& on_evaluation) {
  for (const FitParameter& p : parameters) {
    const double v = start.*p.field;
    if (!(v >= p.lower && v <= p.upper) || (p.log_scale && !(p.lower > 0)))
      throw std::invalid_argument("fit: " + p.name + " starts outside its bounds");
  }
  FitResult result;
  result.population = start;
  auto population_at = [&](const std::vector<double>& u) {
    Population pop = start;
    for (size_t i = 0; i < parameters.size(); ++i)
      pop.*parameters[i].field = from_unit(parameters[i], u[i]);
    return pop;
  };
  auto objective = [&](const std::vector<double>& u) {
    const Population pop = population_at(u);
    FitEvaluation e;
    for (const FitParameter& p : parameters) e.values.push_back(pop.*p.field);
    e.loss = loss_of(pop);
    if (result.history.empty()) result.start_loss = e.loss;
    result.history.push_back(e);
    if (on_evaluation) on_evaluation(e);
    return e.loss;
  };
  std::vector<double> u0;
  u0.reserve(parameters.size());
  for (const FitParameter& p : parameters) u0.push_back(to_unit(p, start.*p.field));
  const NelderMeadResult nm = nelder_mead(objective, u0, options);
  result.population = population_at(nm.x);
  result.loss = nm.f;
  return result;
}

std::vector<ArmCondition> fit_set_arms() {
  std::vector<ArmCondition> arms{ArmCondition::kNatural};
  for (const PaperNumber& p : paper_numbers())
    if (p.fitted && p.arm == "prosthesis") {
      arms.push_back(ArmCondition::kProsthesis);
      break;
    }
  return arms;
}

std::vector<ValidationRow> fit_set_rows(const Population& population, const StudyOptions& options) {
  StudyOptions o = options;
  o.arms = fit_set_arms();
  std::filesystem::remove_all(std::filesystem::path(o.output) / "sessions");
  return validate(run_study(population, o).session_dirs);
}

}  // namespace ceac::sim
