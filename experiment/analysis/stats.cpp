#include "analysis/stats.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#include "analysis/metrics.hpp"

namespace ceac::analysis {

double mean(const std::vector<double>& x) {
  if (x.empty()) return kNaN;
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double stddev(const std::vector<double>& x) {
  if (x.size() < 2) return kNaN;
  const double m = mean(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

WelchResult welch_t_test(const std::vector<double>& a_in, const std::vector<double>& b_in) {
  WelchResult r{kNaN, kNaN, kNaN};
  if (a_in.size() < 2 || b_in.size() < 2) return r;
  // t and df do not depend on the unit: scale both groups to |x| <= 1 first, so that squared
  // variances neither underflow (values ~1e-90) nor overflow (~1e200).
  double scale = 0.0;
  for (const auto* g : {&a_in, &b_in})
    for (double v : *g) scale = std::max(scale, std::fabs(v));
  if (!(scale > 0) || !std::isfinite(scale)) scale = 1.0;
  std::vector<double> a(a_in), b(b_in);
  for (double& v : a) v /= scale;
  for (double& v : b) v /= scale;
  const double va = std::pow(stddev(a), 2) / static_cast<double>(a.size());
  const double vb = std::pow(stddev(b), 2) / static_cast<double>(b.size());
  const double se2 = va + vb;
  // No variance in either group: no test (SciPy would give t = +-inf, p = 0 if the means differ).
  if (!(se2 > 0) || !std::isfinite(se2)) return r;
  r.t = (mean(a) - mean(b)) / std::sqrt(se2);
  // Welch-Satterthwaite, written with the share of each group's variance (no fourth powers).
  const double ka = va / se2, kb = vb / se2;
  r.df = 1.0 / (ka * ka / static_cast<double>(a.size() - 1) +
                kb * kb / static_cast<double>(b.size() - 1));
  try {
    const boost::math::students_t dist(r.df);
    r.p = 2.0 * boost::math::cdf(boost::math::complement(dist, std::fabs(r.t)));
    r.p = std::min(r.p, 1.0);
  } catch (const std::exception&) {
    r.p = kNaN;  // a degenerate df: reported as null, never an abort of the whole comparison
  }
  return r;
}

WelchResult paired_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  WelchResult r{kNaN, kNaN, kNaN};
  if (a.size() != b.size() || a.size() < 2) return r;
  std::vector<double> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  const double sd = stddev(d);
  if (!(sd > 0) || !std::isfinite(sd)) return r;
  r.t = mean(d) / (sd / std::sqrt(static_cast<double>(d.size())));
  r.df = static_cast<double>(d.size() - 1);
  const boost::math::students_t dist(r.df);
  r.p = std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(dist, std::fabs(r.t))));
  return r;
}

std::string stars(double p) {
  if (std::isnan(p)) return "n/a";  // no test could run (n < 2 in a group, no variance)
  if (p <= 0.001) return "***";
  if (p <= 0.01) return "**";
  if (p <= 0.05) return "*";
  return "ns";
}

std::vector<double> exclude_outliers(const std::vector<double>& x, double k_sd) {
  const double m = mean(x), s = stddev(x);
  if (std::isnan(s)) return x;
  std::vector<double> kept;
  for (double v : x)
    if (std::fabs(v - m) <= k_sd * s) kept.push_back(v);
  return kept;
}

int paper_rank(const std::string& value) {
  static const std::map<std::string, int> rank = {
      {"SLOW", 0}, {"MEDIUM", 1}, {"FAST", 2}, {"large", 0}, {"small", 1}};
  const auto it = rank.find(value);
  return it == rank.end() ? 1000 : it->second;
}

void sort_paper_order(std::vector<std::vector<std::string>>& keys) {
  // Stable: values the paper does not order keep their order of first appearance.
  std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
      const int ra = paper_rank(a[i]), rb = paper_rank(b[i]);
      if (ra != rb) return ra < rb;
      if (ra == 1000 && a[i] != b[i]) return false;  // unknown words: keep their order
    }
    return false;
  });
}

std::string group_label(const std::string& group) {
  if (group == "natural") return "natural arm";
  if (group == "prosthesis") return "prosthesis (CEAC)";
  return group;
}

std::vector<GroupComparison> compare_groups(const util::CsvTable& table, const StatsRequest& req) {
  const size_t metric = table.require(req.metric);
  const size_t group = table.require(req.group);
  std::vector<size_t> by;
  for (const auto& c : req.by) by.push_back(table.require(c));
  std::set<std::string> group_names;
  for (const auto& row : table.rows) group_names.insert(row[group]);
  if (group_names.size() != 2) {
    std::string have;
    for (const auto& g : group_names) have += (have.empty() ? "" : ", ") + g;
    throw std::invalid_argument(table.source + ": column '" + req.group +
                                "' must hold exactly two groups, has " +
                                std::to_string(group_names.size()) + " (" + have + ")");
  }
  const std::string names[2] = {*group_names.begin(), *group_names.rbegin()};
  std::vector<std::vector<std::string>> order;
  std::map<std::vector<std::string>, std::vector<double>[2]> values;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    const std::string& cell = row[metric];
    std::string lower(cell);
    std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
    if (cell.empty() || lower == "nan" || lower == "null") continue;  // metric not applicable
    const double v = table.number(r, metric);
    std::vector<std::string> key;
    key.reserve(by.size());
    for (size_t c : by) key.push_back(row[c]);
    if (!values.count(key)) order.push_back(key);
    values[key][row[group] == names[0] ? 0 : 1].push_back(v);
  }
  sort_paper_order(order);
  std::vector<GroupComparison> out;
  for (const auto& key : order) {
    GroupComparison g;
    g.by_values = key;
    std::vector<double> kept[2];
    for (int i = 0; i < 2; ++i) {
      g.groups[i] = names[i];
      kept[i] = exclude_outliers(values[key][i], req.exclusion_sd);
      g.n[i] = kept[i].size();
      g.excluded[i] = values[key][i].size() - kept[i].size();
      g.mean[i] = mean(kept[i]);
      g.sd[i] = stddev(kept[i]);
    }
    g.test = welch_t_test(kept[0], kept[1]);
    out.push_back(g);
  }
  return out;
}

std::string comparisons_json(const std::vector<GroupComparison>& rows, const StatsRequest& req) {
  std::string s = "[";
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto& g = rows[r];
    s += r ? ",\n {" : "\n {";
    for (size_t i = 0; i < req.by.size(); ++i)
      s += json_string(req.by[i]) + ": " + json_string(g.by_values[i]) + ", ";
    s += "\"metric\": " + json_string(req.metric) + ", ";
    s += "\"groups\": [" + json_string(g.groups[0]) + ", " + json_string(g.groups[1]) + "], ";
    s += "\"n\": [" + std::to_string(g.n[0]) + ", " + std::to_string(g.n[1]) + "], ";
    s += "\"excluded\": [" + std::to_string(g.excluded[0]) + ", " + std::to_string(g.excluded[1]) +
         "], ";
    s += "\"mean\": [" + format_number(g.mean[0]) + ", " + format_number(g.mean[1]) + "], ";
    s += "\"sd\": [" + format_number(g.sd[0]) + ", " + format_number(g.sd[1]) + "], ";
    s += "\"t\": " + format_number(g.test.t) + ", \"df\": " + format_number(g.test.df) +
         ", \"p\": " + format_number(g.test.p) + ", \"stars\": " + json_string(stars(g.test.p)) +
         ", \"test\": " + json_string(g.paired ? "paired" : "welch") + "}";
  }
  return s + (rows.empty() ? "]" : "\n]");
}

std::string comparisons_table(const std::vector<GroupComparison>& rows, const StatsRequest& req) {
  // No comparison at all (e.g. a metric no trial has): say so, with no anonymous "A" / "B" header.
  if (rows.empty()) return req.metric + ": no values to compare\n";
  std::string s;
  char buf[512];
  std::string head;
  for (const auto& b : req.by) head += b + " ";
  if (!rows.empty()) {
    std::snprintf(
        buf, sizeof buf, "%s: %s vs %s (%s)\n", req.metric.c_str(), rows[0].groups[0].c_str(),
        rows[0].groups[1].c_str(),
        rows[0].paired ? "per participant, paired t-test" : "Welch t-test, 3-SD exclusion");
    s += buf;
  }
  // The columns carry the groups' names (natural, prosthesis), not "A" / "B".
  const std::string col_a = "mean±sd (n) " + (rows.empty() ? "A" : rows[0].groups[0]);
  const std::string col_b = "mean±sd (n) " + (rows.empty() ? "B" : rows[0].groups[1]);
  std::snprintf(buf, sizeof buf, "%-24s %24s %24s %8s %8s %10s %4s\n",
                head.empty() ? "(all)" : head.c_str(), col_a.c_str(), col_b.c_str(), "t", "df", "p",
                "");
  s += buf;
  for (const auto& g : rows) {
    std::string key;
    for (const auto& v : g.by_values) key += v + " ";
    if (key.empty()) key = "(all)";
    auto cell = [](double m, double sd, size_t n) {
      char b[64];
      std::snprintf(b, sizeof b, "%.4g±%.3g (%zu)", m, sd, n);
      return std::string(b);
    };
    std::snprintf(buf, sizeof buf, "%-24s %24s %24s %8.3f %8.2f %10.4g %4s\n", key.c_str(),
                  cell(g.mean[0], g.sd[0], g.n[0]).c_str(),
                  cell(g.mean[1], g.sd[1], g.n[1]).c_str(), g.test.t, g.test.df, g.test.p,
                  stars(g.test.p).c_str());
    s += buf;
  }
  return s;
}

std::vector<GroupComparison> compare_groups_per_participant(const util::CsvTable& table,
                                                            const StatsRequest& req,
                                                            const std::string& participant) {
  const size_t metric = table.require(req.metric);
  const size_t group = table.require(req.group);
  const size_t who = table.require(participant);
  std::vector<size_t> by;
  for (const auto& c : req.by) by.push_back(table.require(c));
  std::set<std::string> group_names;
  for (const auto& row : table.rows) group_names.insert(row[group]);
  if (group_names.size() != 2)
    throw std::invalid_argument(table.source + ": column '" + req.group +
                                "' must hold exactly two groups, has " +
                                std::to_string(group_names.size()));
  const std::string names[2] = {*group_names.begin(), *group_names.rbegin()};
  std::vector<std::vector<std::string>> order;
  // condition -> participant -> the two groups' repetitions
  std::map<std::vector<std::string>, std::map<std::string, std::vector<double>[2]>> values;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    std::string lower(row[metric]);
    std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
    if (lower.empty() || lower == "nan" || lower == "null") continue;
    const double v = table.number(r, metric);
    std::vector<std::string> key;
    key.reserve(by.size());
    for (size_t c : by) key.push_back(row[c]);
    if (!values.count(key)) order.push_back(key);
    values[key][row[who]][row[group] == names[0] ? 0 : 1].push_back(v);
  }
  sort_paper_order(order);
  std::vector<GroupComparison> out;
  for (const auto& key : order) {
    GroupComparison g;
    g.by_values = key;
    std::vector<double> means[2], paired[2];
    for (const auto& [person, reps] : values[key]) {
      for (int i = 0; i < 2; ++i)
        if (!reps[i].empty()) means[i].push_back(mean(reps[i]));
      if (!reps[0].empty() && !reps[1].empty())
        for (int i = 0; i < 2; ++i) paired[i].push_back(mean(reps[i]));
    }
    for (int i = 0; i < 2; ++i) {
      g.groups[i] = names[i];
      g.n[i] = means[i].size();  // participants, not trials
      g.mean[i] = mean(means[i]);
      g.sd[i] = stddev(means[i]);
    }
    // Within-participant design (every participant in both groups): paired; else Welch on the
    // participants' means.
    g.paired = paired[0].size() == means[0].size() && paired[1].size() == means[1].size();
    g.test = g.paired ? paired_t_test(paired[0], paired[1]) : welch_t_test(means[0], means[1]);
    out.push_back(g);
  }
  return out;
}

}  // namespace ceac::analysis
