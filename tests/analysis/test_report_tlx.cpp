// Issue 20: `ceac report` shows the NASA-TLX of exported sessions (their tlx.csv): one figure
// (workload_tlx, per subscale and overall, natural vs prosthesis) in every requested format, and
// Welch's test natural vs prosthesis with n, n/a where no test can run, unrated rows left out.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "analysis/stats.hpp"
#include "report/report.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* kHeader =
    "participant,arm,status,time_utc,mental,physical,temporal,performance,effort,frustration,"
    "weight_mental,weight_physical,weight_temporal,weight_performance,weight_effort,"
    "weight_frustration,raw_score,weighted_score,reason\n";

// An exported session without trials, with the given tlx.csv rows.
std::string session(const ceac::test::TempDir& root, const std::string& id,
                    const std::string& tlx_rows) {
  const fs::path d = root.path() / id;
  fs::create_directories(d);
  ceac::test::write_file((d / "session.json").string(), "{\"session_id\": \"" + id + "\"}\n");
  ceac::test::write_file((d / "trials.csv").string(),
                         "trial_id,participant,arm,task,size,speed,repetition,path\n");
  if (!tlx_rows.empty()) ceac::test::write_file((d / "tlx.csv").string(), kHeader + tlx_rows);
  return d.string();
}

std::string row(const std::string& p, const std::string& arm, int base) {
  // Ratings base, base+5, ... base+25: raw score base + 12.5.
  std::string r = p + "," + arm + ",rated,2026-12-17T21:00:00.000Z";
  for (int i = 0; i < 6; ++i) r += "," + std::to_string(base + 5 * i);
  r += ",,,,,,," + std::to_string(base + 12.5) + ",,\n";
  return r;
}

}  // namespace

TEST(ReportTlx, FigureAndWelchStatisticsOfTheOverallScore) {
  ceac::test::TempDir root;
  const std::vector<std::string> dirs = {
      session(root, "P01-paper", row("P01", "natural", 10) + row("P01", "prosthesis", 40)),
      session(root, "P02-paper", row("P02", "natural", 20) + row("P02", "prosthesis", 55)),
      session(root, "P03-paper",
              row("P03", "natural", 15) +
                  "P03,prosthesis,skipped,2026-12-17T21:00:00.000Z,,,,,,,,,,,,,,,tired\n")};
  ceac::report::ReportOptions options;
  options.out_dir = root.file("report");
  options.style.formats = {"png", "svg"};
  EXPECT_EQ(ceac::report::make_report(dirs, options, nullptr), 0u);
  for (const char* f : {"figures/workload_tlx.png", "figures/workload_tlx.svg"}) {
    const fs::path p = fs::path(options.out_dir) / f;
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_GT(fs::file_size(p), 1000u) << p;
  }
  const json stats = json::parse(ceac::test::read_file(root.file("report/stats.json")));
  ASSERT_TRUE(stats.contains("workload_tlx")) << stats.dump(2);
  const json& raw = stats["workload_tlx"]["measures"]["raw_score"];
  EXPECT_EQ(raw["natural"]["n"], 3);
  EXPECT_EQ(raw["prosthesis"]["n"], 2);  // the skipped questionnaire is no score
  EXPECT_DOUBLE_EQ(raw["natural"]["mean"].get<double>(), 12.5 + 15);
  EXPECT_DOUBLE_EQ(raw["prosthesis"]["mean"].get<double>(), 12.5 + 47.5);
  const auto welch = ceac::analysis::welch_t_test({22.5, 32.5, 27.5}, {52.5, 67.5});
  EXPECT_NEAR(raw["t"].get<double>(), welch.t, 1e-9);
  EXPECT_NEAR(raw["p"].get<double>(), welch.p, 1e-9);
  EXPECT_EQ(raw["stars"], ceac::analysis::stars(welch.p));
  EXPECT_EQ(stats["workload_tlx"]["not_rated"]["skipped"], 1);
  EXPECT_FALSE(stats["workload_tlx"]["measures"].contains("weighted_score"));  // none asked
  const std::string html = ceac::test::read_file(root.file("report/index.html"));
  EXPECT_NE(html.find("Workload (NASA-TLX)"), std::string::npos);
  EXPECT_NE(html.find("figures/workload_tlx.png"), std::string::npos);
  EXPECT_NE(html.find("1 skipped"), std::string::npos);
}

TEST(ReportTlx, OneParticipantIsNotATest) {
  ceac::test::TempDir root;
  const std::vector<std::string> dirs = {
      session(root, "P01-paper", row("P01", "natural", 10) + row("P01", "prosthesis", 40))};
  ceac::report::ReportOptions options;
  options.out_dir = root.file("report");
  ceac::report::make_report(dirs, options, nullptr);
  const json stats = json::parse(ceac::test::read_file(root.file("report/stats.json")));
  const json& raw = stats["workload_tlx"]["measures"]["raw_score"];
  EXPECT_EQ(raw["stars"], "n/a");
  EXPECT_TRUE(raw["p"].is_null());
  EXPECT_EQ(raw["natural"]["n"], 1);
  EXPECT_TRUE(fs::exists(root.file("report/figures/workload_tlx.png")));
}

// These sessions have questionnaires and no trial; one with neither has nothing to report (it
// was an empty report, exit 0). A session with trials and no tlx.csv: TwinCli.SimulatedStudy*.
TEST(ReportTlx, ASessionWithoutTrialsOrTlxIsNothingToReport) {
  ceac::test::TempDir root;
  ceac::report::ReportOptions options;
  options.out_dir = root.file("report");
  try {
    ceac::report::make_report({session(root, "P01-paper", "")}, options, nullptr);
    ADD_FAILURE() << "an empty session was reported";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nothing to report"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(root.file("report/stats.json")));
}
