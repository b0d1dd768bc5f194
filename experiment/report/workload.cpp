#include "report/workload.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "analysis/stats.hpp"
#include "util/csv.hpp"

namespace ceac::report {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* const kArms[2] = {"natural", "prosthesis"};  // the report's group order (sorted)

struct Measure {
  const char* column;
  const char* label;  // under the bars
};
const Measure kMeasures[] = {{"mental", "mental"},     {"physical", "physical"},
                             {"temporal", "temporal"}, {"performance", "perform."},
                             {"effort", "effort"},     {"frustration", "frustr."},
                             {"raw_score", "raw TLX"}, {"weighted_score", "weighted"}};

std::string num(double v, const char* format = "%.1f") {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

}  // namespace

WorkloadSection report_workload(const std::vector<std::string>& dirs, const ReportOptions& opt,
                                const std::string& shown_format) {
  WorkloadSection w;
  // values[measure][arm]: one per rated questionnaire (participant x condition).
  std::map<std::string, std::vector<double>> values[2];
  std::map<std::string, size_t> not_rated;  // status -> rows
  std::vector<std::string> files;
  for (const auto& d : dirs) {
    const fs::path file = fs::path(d) / "tlx.csv";
    if (!fs::exists(file)) continue;
    w.present = true;
    files.push_back(file.string());
    const auto t = util::read_csv(file.string());
    const size_t arm = t.require("arm"), status = t.require("status");
    for (size_t r = 0; r < t.rows.size(); ++r) {
      const auto& row = t.rows[r];
      if (row[status] != "rated") {
        ++not_rated[row[status]];
        continue;
      }
      int a = row[arm] == kArms[0] ? 0 : row[arm] == kArms[1] ? 1 : -1;
      if (a < 0)
        throw util::CsvError(t.where(r, arm) + ": column 'arm': '" + row[arm] +
                             "' is neither natural nor prosthesis");
      for (const auto& m : kMeasures) {
        const size_t c = t.require(m.column);
        if (row[c].empty()) continue;  // weighted_score without weights
        values[a][m.column].push_back(t.number(r, c));
      }
    }
  }
  if (!w.present) return w;
  const std::string names[2] = {analysis::group_label(kArms[0]), analysis::group_label(kArms[1])};
  json measures = json::object();
  std::vector<BarGroup> groups;
  char line[256];
  w.table =
      "NASA-TLX, natural vs prosthesis: Welch t-test, one value per participant and condition\n";
  std::snprintf(line, sizeof line, "%-15s %3s  %-15s %3s  %-15s %8s %6s %8s\n", "measure", "n",
                "natural", "n", "prosthesis", "t", "df", "p");
  w.table += line;
  for (const auto& m : kMeasures) {
    const auto& a = values[0][m.column];
    const auto& b = values[1][m.column];
    if (a.empty() && b.empty()) continue;  // e.g. no weights asked
    const auto test = analysis::welch_t_test(a, b);
    const double mean[2] = {analysis::mean(a), analysis::mean(b)};
    const double sd[2] = {analysis::stddev(a), analysis::stddev(b)};
    const std::string stars = analysis::stars(test.p);
    json j = {{"t", test.t}, {"df", test.df}, {"p", test.p}, {"stars", stars}};
    for (int i = 0; i < 2; ++i)
      j[kArms[i]] = {{"n", i == 0 ? a.size() : b.size()}, {"mean", mean[i]}, {"sd", sd[i]}};
    measures[m.column] = j;
    BarGroup g;
    g.label = m.label;
    for (int i = 0; i < 2; ++i) g.mean[i] = mean[i], g.sd[i] = sd[i];
    g.stars = stars;
    g.sublabel = "n " + std::to_string(a.size()) + "/" + std::to_string(b.size());
    groups.push_back(g);
    std::snprintf(line, sizeof line, "%-15s %3zu  %6s ± %-6s %3zu  %6s ± %-6s %8s %6s %8s %s\n",
                  m.column, a.size(), num(mean[0]).c_str(), num(sd[0]).c_str(), b.size(),
                  num(mean[1]).c_str(), num(sd[1]).c_str(), num(test.t, "%.3f").c_str(),
                  num(test.df).c_str(), num(test.p, "%.4f").c_str(), stars.c_str());
    w.table += line;
  }
  size_t skipped = 0;
  for (const auto& [status, n] : not_rated) skipped += n;
  if (skipped) {
    std::string counts;
    for (const auto& [status, n] : not_rated)
      counts += (counts.empty() ? "" : ", ") + std::to_string(n) + " " + status;
    w.table += "not rated (no score, left out): " + counts + "\n";
  }
  w.stats = {{"test",
              "Welch t-test natural vs prosthesis, two-sided; one value per participant and "
              "condition (no 3-SD exclusion); n/a: no test possible (a group with n < 2, or "
              "no variance)"},
             {"files", files},
             {"not_rated", not_rated},
             {"measures", measures}};
  std::string figure;
  if (opt.figures && !groups.empty()) {
    figure = "figures/workload_tlx";
    plot_bars((fs::path(opt.out_dir) / figure).string(), opt.style, "NASA-TLX workload (mean ± SD)",
              "rating (0-100)", names, groups);
    figure += "." + shown_format;
  }
  w.html =
      "<h2>Workload (NASA-TLX)</h2>\n<p>Per subscale and overall (raw TLX = mean of the six "
      "ratings; weighted = sum(weight &times; rating) / 15 where the weights were asked), "
      "one questionnaire per participant and arm condition (tlx.csv of each session). "
      "Welch t-test natural vs prosthesis; n/a where no test can run.</p>\n";
  if (!figure.empty())
    w.html += "<figure><img src=\"" + figure +
              "\"><figcaption>NASA-TLX per subscale and overall, natural arm vs prosthesis, mean "
              "&plusmn; SD; under each pair n natural / prosthesis</figcaption></figure>\n";
  if (groups.empty()) w.html += "<p>No questionnaire was rated.</p>\n";
  std::string escaped;
  for (char c : w.table) {
    if (c == '<')
      escaped += "&lt;";
    else if (c == '>')
      escaped += "&gt;";
    else if (c == '&')
      escaped += "&amp;";
    else
      escaped += c;
  }
  w.html += "<pre>" + escaped + "</pre>\n";
  return w;
}

}  // namespace ceac::report
