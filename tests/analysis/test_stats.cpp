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
