#include "sim/tune.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/offline.hpp"

namespace ceac::sim {

namespace {
double trunk_rom(const TrialResult& r) {
  double lo = 1e9, hi = -1e9;
  for (const TrialRow& row : r.rows)
    lo = std::min(lo, row.trunk_deg), hi = std::max(hi, row.trunk_deg);
  return r.rows.empty() ? 0.0 : hi - lo;
}

// a dominates b: no worse in every objective, better in one (all minimised).
bool dominates(const std::vector<double>& a, const std::vector<double>& b) {
  bool better = false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i] > b[i]) return false;
    if (a[i] < b[i]) better = true;
  }
  return better;
}

template <typename F>
void mark_front(std::vector<TuneCandidate>& c, F objectives, bool TuneCandidate::*flag) {
  for (auto& x : c) {
    x.*flag = true;
    for (const auto& y : c)
      if (&x != &y && dominates(objectives(y), objectives(x))) {
        x.*flag = false;
        break;
      }
  }
}
}  // namespace

std::vector<TuneCandidate> tune(const TuneOptions& o) {
  std::vector<control::Parameters> grid;
  for (double z : o.zeta_deg)
    for (double f : o.cutoff_hz)
      for (double g : o.gain_per_s) {
        control::Parameters p;
        p.deadzone_deg = z;
        p.cutoff_hz = f;
        p.gain_per_s = g;
        if (auto e = control::validate(p)) throw std::invalid_argument(*e);
        grid.push_back(p);
      }
  const control::Parameters paper;
  auto same = [](const control::Parameters& a, const control::Parameters& b) {
    return a.deadzone_deg == b.deadzone_deg && a.cutoff_hz == b.cutoff_hz &&
           a.gain_per_s == b.gain_per_s;
  };
  if (std::none_of(grid.begin(), grid.end(), [&](const auto& p) { return same(p, paper); }))
    grid.push_back(paper);
  if (o.drawing_path.size() < 2) throw std::invalid_argument("tune: no drawing path");
  OfflineOptions off;
  off.max_duration_s = o.max_duration_s;
  std::vector<TuneCandidate> out;
  for (const control::Parameters& p : grid) {
    TuneCandidate c;
    c.params = p;
    c.paper = same(p, paper);
    for (int s = 1; s <= o.seeds; ++s) {
      ParticipantConfig cfg;
      cfg.arm = ArmCondition::kProsthesis;
      cfg.law = control::Mode::kCeac;
      cfg.law_params = p;  // the trained user knows these gains (with its belief errors)
      cfg.stature_m = o.stature_m;
      cfg.seed = static_cast<uint64_t>(s);
      {
        SimulatedParticipant participant(cfg);
        TrialSpec spec;
        spec.path = o.drawing_path;
        spec.speed_m_s = o.drawing_speed_m_s;
        const TrialResult r = run_trial(participant, spec, off);
        c.incomplete += !r.completed;
        c.drawing_completion_s += r.completed ? r.completion_time_s : o.max_duration_s;
        c.drawing_precision_mm += r.precision_mm;
        c.drawing_trunk_rom_deg += trunk_rom(r);
      }
      if (!o.reaching_targets.empty()) {
        SimulatedParticipant participant(cfg);
        const TrialResult r = run_trial(participant, reaching_trial(o.reaching_targets), off);
        c.incomplete += !r.completed;
        c.reaching_completion_s += r.completed ? r.completion_time_s : o.max_duration_s;
        c.reaching_trunk_rom_deg += trunk_rom(r);
      }
    }
    const double n = o.seeds;
    c.drawing_completion_s /= n;
    c.drawing_precision_mm /= n;
    c.drawing_trunk_rom_deg /= n;
    c.reaching_completion_s /= n;
    c.reaching_trunk_rom_deg /= n;
    out.push_back(c);
  }
  mark_front(
      out,
      [](const TuneCandidate& c) {
        return std::vector<double>{c.drawing_completion_s, c.drawing_precision_mm,
                                   c.drawing_trunk_rom_deg};
      },
      &TuneCandidate::pareto_drawing);
  if (!o.reaching_targets.empty())
    mark_front(
        out,
        [](const TuneCandidate& c) {
          return std::vector<double>{c.reaching_completion_s, c.reaching_trunk_rom_deg};
        },
        &TuneCandidate::pareto_reaching);
  return out;
}

}  // namespace ceac::sim
