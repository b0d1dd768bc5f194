// The NASA-TLX questionnaire from a scripted terminal (issue 20): ratings, refusals, the 15
// pairwise comparisons and the scores.
#include <gtest/gtest.h>

#include <sstream>

#include "protocol/tlx.hpp"

using namespace ceac::protocol;

TEST(Tlx, ScriptedRatingsWithRefusalsAndRawScore) {
  std::istringstream in("50\n33\n101\n20\n  35 \n80\nabc\n60\n10\n");
  std::ostringstream out;
  const auto r = ask_tlx(in, out, "prosthesis", false);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->rating, (std::array<int, 6>{50, 20, 35, 80, 60, 10}));
  EXPECT_DOUBLE_EQ(r->raw_score(), 255.0 / 6);
  EXPECT_DOUBLE_EQ(r->weighted_score(), r->raw_score());
  EXPECT_NE(out.str().find("'33' refused"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("'101' refused"), std::string::npos);
  EXPECT_NE(out.str().find("'abc' refused"), std::string::npos);
  const auto j = r->to_json();
  EXPECT_EQ(j["rating"]["temporal"], 35);
  EXPECT_FALSE(j.contains("weighted_score"));
}

TEST(Tlx, PairwiseWeightsSumToFifteenAndWeightTheScore) {
  // Ratings, then 15 answers: always the first of the pair (mental wins 5, physical 4, ...).
  std::string script = "100\n80\n60\n40\n20\n0\n";
  for (int i = 0; i < 15; ++i) script += (i == 3 ? "x\n1\n" : "1\n");
  std::istringstream in(script);
  std::ostringstream out;
  const auto r = ask_tlx(in, out, "natural", true);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->weight, (std::array<int, 6>{5, 4, 3, 2, 1, 0}));
  EXPECT_DOUBLE_EQ(r->weighted_score(), (500 + 320 + 180 + 80 + 20) / 15.0);
  EXPECT_EQ(r->to_json()["weight"]["mental"], 5);
}

TEST(Tlx, InputEndingEarlyGivesNothing) {
  std::istringstream in("50\n50\n");
  std::ostringstream out;
  EXPECT_FALSE(ask_tlx(in, out, "prosthesis", false));
}

TEST(Tlx, ExportAndStatisticsPerCondition) {
  TlxResponse a, b, c;
  a.condition = b.condition = "prosthesis";
  c.condition = "natural";
  a.rating = {50, 50, 50, 50, 50, 50};
  b.rating = {70, 70, 70, 70, 70, 70};
  c.rating = {10, 20, 30, 40, 50, 60};
  const auto stats = tlx_statistics({a, b, c});
  EXPECT_EQ(stats["prosthesis"]["raw_score"]["n"], 2);
  EXPECT_DOUBLE_EQ(stats["prosthesis"]["raw_score"]["mean"].get<double>(), 60.0);
  EXPECT_NEAR(stats["prosthesis"]["mental"]["sd"].get<double>(), 14.142, 1e-3);
  EXPECT_DOUBLE_EQ(stats["natural"]["raw_score"]["mean"].get<double>(), 35.0);
  const std::string csv = tlx_csv({{"P01", a}, {"P01", c}});
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "participant,condition,mental,physical,temporal,performance,effort,frustration,"
            "weight_mental,weight_physical,weight_temporal,weight_performance,weight_effort,"
            "weight_frustration,raw_score,weighted_score");
  EXPECT_NE(csv.find("P01,natural,10,20,30,40,50,60,,,,,,,35.0000,\n"), std::string::npos) << csv;
}
