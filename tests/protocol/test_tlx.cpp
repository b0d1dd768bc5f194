// The NASA-TLX questionnaire from a scripted terminal (issue 20): ratings, refusals, the 15
// pairwise comparisons and the scores.
#include <gtest/gtest.h>

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "protocol/tlx.hpp"
#include "support.hpp"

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
  TlxRecord ra, rc;
  ra.participant = rc.participant = "P01";
  ra.arm = "prosthesis";
  rc.arm = "natural";
  ra.status = rc.status = "rated";
  ra.response = a;
  rc.response = c;
  rc.reason = "strap, loose";
  const std::string csv = tlx_csv({ra, rc});
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "participant,arm,status,time_utc,mental,physical,temporal,performance,effort,"
            "frustration,weight_mental,weight_physical,weight_temporal,weight_performance,"
            "weight_effort,weight_frustration,raw_score,weighted_score,reason");
  EXPECT_NE(csv.find("P01,natural,rated,,10,20,30,40,50,60,,,,,,,35.0000,,strap; loose\n"),
            std::string::npos)
      << csv;
}

TEST(Tlx, SkipAndQuitEndTheQuestionnaireWithoutAScore) {
  std::istringstream in("50\nSKIP\nparticipant too tired\n");
  std::ostringstream out;
  std::vector<std::string> said;
  auto ask = [&](const std::string& prompt) -> std::optional<std::string> {
    out << prompt;
    std::string line;
    if (!std::getline(in, line)) return std::nullopt;
    return line;
  };
  auto say = [&](const std::string& t) { said.push_back(t); };
  auto o = run_tlx(ask, say, "prosthesis", true);
  EXPECT_EQ(o.end, TlxEnd::kSkipped);
  EXPECT_EQ(o.reason, "participant too tired");
  in.clear();
  in.str("50\n45\n1\nquit\n");
  o = run_tlx(ask, say, "natural", true);
  EXPECT_EQ(o.end, TlxEnd::kQuit);
  in.clear();
  in.str("50\n");
  EXPECT_EQ(run_tlx(ask, say, "natural", false).end, TlxEnd::kNoInput);
}

TEST(Tlx, LogKeepsEveryOutcomeAndSettlesOnRatedOrSkipped) {
  ceac::test::TempDir dir;
  const std::string file = dir.file("tlx.jsonl");
  TlxRecord q, r;
  q.participant = r.participant = "P07";
  q.arm = r.arm = "prosthesis";
  q.status = "quit";
  r.status = "rated";
  r.response.rating = {50, 20, 35, 80, 60, 10};
  r.response.weighted = true;
  r.response.weight = {5, 4, 3, 2, 1, 0};
  {
    TlxLog log(file);
    EXPECT_TRUE(log.records().empty());
    log.append(q);
    EXPECT_EQ(log.settled("P07", "prosthesis"), nullptr);
    log.append(r);
  }
  const TlxLog again(file);
  ASSERT_EQ(again.records().size(), 2u);
  const TlxRecord* s = again.settled("P07", "prosthesis");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->response.weight, r.response.weight);
  EXPECT_DOUBLE_EQ(s->response.weighted_score(), r.response.weighted_score());
  EXPECT_EQ(again.settled("P07", "natural"), nullptr);
  const auto final_rows = tlx_final(again.records());
  ASSERT_EQ(final_rows.size(), 1u);
  EXPECT_EQ(final_rows[0].status, "rated");
  // A rating out of range on disk is refused with file:line, not read as a score.
  ceac::test::write_file(file,
                         R"({"participant":"P07","arm":"natural","status":"rated","rating":)"
                         R"({"mental":33,"physical":0,"temporal":0,"performance":0,"effort":0,)"
                         R"("frustration":0}})"
                         "\n");
  try {
    TlxLog bad(file);
    FAIL() << "accepted a rating of 33";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tlx.jsonl:1: 'rating.mental' = 33"), std::string::npos)
        << e.what();
  }
}
