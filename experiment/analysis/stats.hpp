#pragma once
// Statistics as the paper ran them in SciPy: per condition, repetitions beyond 3 SD of their
// group's mean dropped, then Welch's unequal-variance t-test (scipy.stats.ttest_ind with
// equal_var=False, two-sided), and the paper's significance stars.
#include <string>
#include <vector>

#include "util/csv.hpp"

namespace ceac::analysis {

struct WelchResult {
  double t;   ///< (mean_a - mean_b) / sqrt(var_a/n_a + var_b/n_b); NaN if undefined
  double df;  ///< Welch–Satterthwaite degrees of freedom
  double p;   ///< two-sided p-value
};

/// Sample mean and standard deviation (ddof = 1; NaN for n < 2).
double mean(const std::vector<double>& x);
double stddev(const std::vector<double>& x);

WelchResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);

/// Paired t-test of a[i] vs b[i] (t of the differences, df = n - 1); NaN if n < 2 or the
/// differences do not vary.
WelchResult paired_t_test(const std::vector<double>& a, const std::vector<double>& b);

/// The paper's stars: "***" p <= 0.001, "**" <= 0.01, "*" <= 0.05, else "ns"; "n/a" when no test
/// could run (p NaN: a group with n < 2, or no variance).
std::string stars(double p);

/// The paper's order of a condition value: SLOW, MEDIUM, FAST; large, small (others: 1000).
int paper_rank(const std::string& value);
/// Sorts condition keys into the paper's order (stable: unknown values keep their order).
void sort_paper_order(std::vector<std::vector<std::string>>& keys);
/// A group's name in words for figures and tables: "natural arm", "prosthesis (CEAC)".
std::string group_label(const std::string& group);

/// Keeps the values within `k_sd` sample standard deviations of the mean (one pass).
std::vector<double> exclude_outliers(const std::vector<double>& x, double k_sd = 3.0);

struct GroupComparison {
  std::vector<std::string> by_values;  ///< one per --by column
  std::string groups[2];               ///< the two group names, sorted
  size_t n[2] = {0, 0};                ///< after exclusion
  size_t excluded[2] = {0, 0};         ///< repetitions dropped beyond 3 SD
  double mean[2], sd[2];
  WelchResult test;
  bool paired = false;  ///< per participant: a paired test (every participant in both groups)
};

struct StatsRequest {
  std::string metric;           ///< column holding the values
  std::string group;            ///< column with exactly two values (e.g. arm)
  std::vector<std::string> by;  ///< condition columns (e.g. size, speed)
  double exclusion_sd = 3.0;    ///< outlier rule (paper: 3 SD)
};

/// One comparison per combination of the `by` columns, in the paper's order (SLOW, MEDIUM, FAST;
/// large, small; other values in order of first appearance). Rows with an
/// empty or "nan" metric cell are skipped; other non-numeric cells throw util::CsvError with
/// file:line:column. Throws std::invalid_argument unless `group` has exactly two values.
std::vector<GroupComparison> compare_groups(const util::CsvTable& table, const StatsRequest& req);

/// Per participant: each participant's repetitions averaged per condition and group first, then
/// a paired t-test when every participant has both groups (the paper's within-subject design),
/// else Welch's test on the participants' means. n counts participants. No 3-SD exclusion (one
/// value per participant). Throws like compare_groups.
std::vector<GroupComparison> compare_groups_per_participant(const util::CsvTable& table,
                                                            const StatsRequest& req,
                                                            const std::string& participant);

std::string comparisons_json(const std::vector<GroupComparison>& rows, const StatsRequest& req);
std::string comparisons_table(const std::vector<GroupComparison>& rows, const StatsRequest& req);

}  // namespace ceac::analysis
