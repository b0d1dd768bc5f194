#pragma once
// The NASA-TLX of `ceac report` (issue 20): every exported session's tlx.csv (ceac export, from
// the session's tlx.jsonl), natural vs prosthesis per subscale and overall: n, mean ± SD, Welch's
// t-test (one value per participant and condition, so no 3-SD exclusion), and one bar figure.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "report/report.hpp"

namespace ceac::report {

struct WorkloadSection {
  bool present = false;  ///< some session has a tlx.csv
  nlohmann::json stats;  ///< stats.json "workload_tlx"
  std::string html;      ///< the page's section (figure, table)
  std::string table;     ///< the statistics as text
};

/// Reads <dir>/tlx.csv of every session that has one; writes figures/workload_tlx.<format> (if
/// `options.figures` and something was rated). `shown_format` is the one the page shows. Throws
/// util::CsvError naming file:line:column on a malformed tlx.csv.
WorkloadSection report_workload(const std::vector<std::string>& session_dirs,
                                const ReportOptions& options, const std::string& shown_format);

}  // namespace ceac::report
