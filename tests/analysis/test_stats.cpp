// Welch's t-test against independently computed values, the stars, the 3-SD exclusion.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/stats.hpp"
#include "reference_data.hpp"

using namespace ceac::analysis;

TEST(Welch, MatchesScipyTtestIndUnequalVariance) {
  const auto r = welch_t_test({1, 2, 3, 4, 5}, {2, 4, 6, 8, 10});
  EXPECT_NEAR(r.t, -1.8973665961010275, 1e-14);
  EXPECT_NEAR(r.df, 5.882352941176471, 1e-12);
  EXPECT_NEAR(r.p, ref::welch_doc_p, 1e-12);
  const auto u =
      welch_t_test({20.1, 22.3, 19.8, 25.0, 21.7, 23.9, 18.4}, {26.5, 27.9, 24.1, 30.2, 25.8});
  EXPECT_NEAR(u.t, ref::welch_uneven_t, 1e-12);
  EXPECT_NEAR(u.df, ref::welch_uneven_df, 1e-10);
  EXPECT_NEAR(u.p, ref::welch_uneven_p, 1e-12);
}

TEST(Welch, SymmetricAndUndefinedCases) {
  const auto a = welch_t_test({2, 4, 6, 8, 10}, {1, 2, 3, 4, 5});
  EXPECT_NEAR(a.t, 1.8973665961010275, 1e-14);
  EXPECT_NEAR(a.p, ref::welch_doc_p, 1e-12);
  EXPECT_TRUE(std::isnan(welch_t_test({1}, {1, 2}).p));
  EXPECT_TRUE(std::isnan(welch_t_test({1, 1}, {2, 2}).p));
}

TEST(Stars, PaperThresholds) {
  EXPECT_EQ(stars(0.001), "***");
  EXPECT_EQ(stars(0.0011), "**");
  EXPECT_EQ(stars(0.01), "**");
  EXPECT_EQ(stars(0.05), "*");
  EXPECT_EQ(stars(0.0501), "ns");
}

TEST(Exclusion, DropsBeyondThreeSd) {
  std::vector<double> x(20, 1.0);
  for (size_t i = 0; i < x.size(); ++i) x[i] += 0.01 * static_cast<double>(i % 5);
  x.push_back(10.0);
  EXPECT_EQ(exclude_outliers(x).size(), 20u);
  EXPECT_EQ(exclude_outliers({1, 2, 3, 4, 100}).size(), 5u);  // 100 is within 3 SD of n = 5
}

TEST(CompareGroups, PerConditionSortedGroupsSkippingEmptyCells) {
  const auto table = ceac::util::parse_csv(
      "participant,arm,speed,time\n"
      "P1,prosthesis,SLOW,2\nP1,prosthesis,SLOW,4\nP1,prosthesis,SLOW,6\nP1,prosthesis,SLOW,8\n"
      "P1,prosthesis,SLOW,10\nP1,natural,SLOW,1\nP1,natural,SLOW,2\nP1,natural,SLOW,3\n"
      "P1,natural,SLOW,4\nP1,natural,SLOW,5\nP1,natural,FAST,1\nP1,natural,FAST,\n"
      "P1,natural,FAST,2\nP1,prosthesis,FAST,3\nP1,prosthesis,FAST,4\n",
      "m.csv");
  StatsRequest req{"time", "arm", {"speed"}};
  const auto rows = compare_groups(table, req);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].by_values[0], "SLOW");
  EXPECT_EQ(rows[0].groups[0], "natural");
  EXPECT_NEAR(rows[0].test.t, -1.8973665961010275, 1e-14);
  EXPECT_EQ(rows[1].n[0], 2u);  // the empty cell is skipped
  const auto json = comparisons_json(rows, req);
  EXPECT_NE(json.find("\"speed\": \"SLOW\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"groups\": [\"natural\", \"prosthesis\"]"), std::string::npos);
  EXPECT_NE(json.find("\"stars\": \"ns\""), std::string::npos);
  const auto bad = ceac::util::parse_csv("arm,time\na,1\nb,x\n", "bad.csv");
  EXPECT_THROW(compare_groups(bad, {"time", "arm", {}}), ceac::util::CsvError);
  const auto three = ceac::util::parse_csv("arm,time\na,1\nb,2\nc,3\n", "3.csv");
  EXPECT_THROW(compare_groups(three, {"time", "arm", {}}), std::invalid_argument);
}

// The squared variances under- or overflowed for tiny or huge values (df = 0/0, and Boost threw,
// aborting the whole `ceac stats`); t, df and p do not depend on the unit.
TEST(Welch, IndependentOfTheUnit) {
  const auto ref = welch_t_test({1, 2, 3}, {2, 4, 6});
  for (double unit : {1e-90, 1e-200, 1e200, 1e300}) {
    const auto r = welch_t_test({1 * unit, 2 * unit, 3 * unit}, {2 * unit, 4 * unit, 6 * unit});
    EXPECT_NEAR(r.t, ref.t, 1e-12 * std::fabs(ref.t)) << unit;
    EXPECT_NEAR(r.df, ref.df, 1e-12 * ref.df) << unit;
    EXPECT_NEAR(r.p, ref.p, 1e-12) << unit;
  }
}

// Issue 19: "n/a" where no test can run, the paper's condition order, groups by name, and the
// per-participant analysis (repetitions averaged within a participant, paired test).
TEST(CompareGroups, NotApplicableAndThePapersOrder) {
  EXPECT_EQ(stars(std::nan("")), "n/a");
  const auto table = ceac::util::parse_csv(
      "participant,arm,size,speed,time\n"
      "P1,natural,small,FAST,1\nP1,prosthesis,small,FAST,2\n"
      "P1,natural,large,MEDIUM,1\nP1,prosthesis,large,MEDIUM,2\n"
      "P1,natural,large,SLOW,1\nP1,prosthesis,large,SLOW,2\n"
      "P1,natural,small,SLOW,1\nP1,prosthesis,small,SLOW,2\n",
      "m.csv");
  StatsRequest req{"time", "arm", {"size", "speed"}};
  const auto rows = compare_groups(table, req);
  ASSERT_EQ(rows.size(), 4u);
  std::vector<std::string> order;
  order.reserve(rows.size());
  for (const auto& r : rows) order.push_back(r.by_values[0] + " " + r.by_values[1]);
  EXPECT_EQ(order,
            (std::vector<std::string>{"large SLOW", "large MEDIUM", "small SLOW", "small FAST"}));
  EXPECT_EQ(rows[0].n[0], 1u);
  EXPECT_EQ(stars(rows[0].test.p), "n/a");  // n = 1: no test
  EXPECT_NE(comparisons_json(rows, req).find("\"stars\": \"n/a\""), std::string::npos);
  const auto text = comparisons_table(rows, req);
  EXPECT_NE(text.find("mean±sd (n) natural"), std::string::npos) << text;
  EXPECT_NE(text.find("mean±sd (n) prosthesis"), std::string::npos) << text;
  EXPECT_EQ(text.find("(n) A"), std::string::npos) << text;
}

TEST(CompareGroups, PerParticipantAveragesRepetitionsAndPairs) {
  // Three participants, two repetitions per arm: prosthesis slower by 1, 2, 3 s on average.
  const auto table = ceac::util::parse_csv(
      "participant,arm,time\n"
      "P1,natural,10\nP1,natural,12\nP1,prosthesis,12\nP1,prosthesis,12\n"
      "P2,natural,20\nP2,natural,20\nP2,prosthesis,21\nP2,prosthesis,23\n"
      "P3,natural,30\nP3,natural,32\nP3,prosthesis,34\nP3,prosthesis,34\n",
      "m.csv");
  StatsRequest req{"time", "arm", {}};
  const auto rows = compare_groups_per_participant(table, req, "participant");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(rows[0].paired);
  EXPECT_EQ(rows[0].n[0], 3u);                  // participants
  EXPECT_DOUBLE_EQ(rows[0].mean[0], 62.0 / 3);  // participants' means 11, 20, 31
  EXPECT_DOUBLE_EQ(rows[0].mean[1], 68.0 / 3);  // 12, 22, 34
  // Differences natural - prosthesis: -1, -2, -3: mean -2, sd 1, t = -2 / (1 / sqrt 3).
  EXPECT_NEAR(rows[0].test.t, -2.0 * std::sqrt(3.0), 1e-12);
  EXPECT_DOUBLE_EQ(rows[0].test.df, 2.0);
  // df = 2: two-sided p = 1 - |t| / sqrt(2 + t^2) (scipy.stats.ttest_rel gives the same).
  EXPECT_NEAR(rows[0].test.p, 1 - 2 * std::sqrt(3.0) / std::sqrt(14.0), 1e-12);
  EXPECT_NE(comparisons_json(rows, req).find("\"test\": \"paired\""), std::string::npos);
  // Pooled, the paper's way: six values per arm, Welch.
  EXPECT_FALSE(compare_groups(table, req)[0].paired);
  EXPECT_EQ(compare_groups(table, req)[0].n[0], 6u);
}
