// Issue 20 from the command line: `ceac simulate study` writes sessions that the analysis reads as
// recorded (exported) ones, plus the validation table; `ceac whatif` re-runs a law on such a
// session's recorded trunk, open loop and through the twin.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "report/report.hpp"
#include "support.hpp"
#include "util/csv.hpp"

using namespace ceac;

namespace {
// One participant, one repetition, `rounds` reaching rounds per arm, seed 4, into `output`.
test::CommandResult one_participant_study(const std::string& output, int rounds) {
  return test::run(test::bin("ceac") +
                   " simulate study --participants 1 --repetitions 1 --seed 4 --rounds " +
                   std::to_string(rounds) + " --output " + output);
}

// One participant, one repetition, one reaching round per arm: 2 x (6 + 1) trials.
std::string small_study(const test::TempDir& dir) {
  const auto r = one_participant_study(dir.file("study"), 1);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("numbers inside the paper's mean"), std::string::npos) << r.output;
  return dir.file("study/sessions/SIM01-sim");
}

double column_value(const util::CsvTable& t, size_t row, const std::string& name) {
  return t.number(row, t.require(name));
}
}  // namespace

TEST(TwinCli, SimulatedStudyIsAnExportedSessionWithItsValidationTable) {
  test::TempDir dir;
  const std::string session = small_study(dir);
  const auto trials = report::read_session(session);  // as `ceac report` reads it
  ASSERT_EQ(trials.size(), 14u);
  EXPECT_EQ(std::count_if(trials.begin(), trials.end(),
                          [](const auto& e) { return e.arm == "prosthesis"; }),
            7);
  const auto table = util::read_csv(dir.file("study/validation.csv"));
  ASSERT_EQ(table.rows.size(), 36u);  // every number of the paper's Results in the issue
  int fitted = 0;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    EXPECT_EQ(column_value(table, r, "n"), 1) << r;  // each number has a simulated value
    // The file marks the fit set the fit's loss uses: natural-arm rows and the prosthesis'
    // elbow rows (the prosthesis plan's), no other prosthesis row.
    if (column_value(table, r, "fitted") == 1) {
      ++fitted;
      if (table.rows[r][table.require("arm")] != "natural") {
        EXPECT_NE(table.rows[r][table.require("metric")].find("elbow"), std::string::npos) << r;
      }
    }
  }
  EXPECT_EQ(fitted, 18);
  // The drawn prosthesis plan is recorded with the other user parameters.
  std::ifstream session_json(session + "/session.json");
  const auto user = nlohmann::json::parse(session_json)["user"];
  EXPECT_GT(user["prosthesis_elbow_weight"].get<double>(), 0.0);
  EXPECT_GT(user["elbow_weight"].get<double>(), 0.0);
  EXPECT_TRUE(user.contains("correction_elbow_weight"));
  EXPECT_TRUE(user.contains("elbow_self_motion_deg"));
  EXPECT_TRUE(user.contains("release_min_excursion_deg"));
  // `ceac report` accepts the session (its metrics for every trial).
  const auto rep = test::run(test::bin("ceac") + " report " + session + " --out " +
                             dir.file("report") + " --no-figures");
  EXPECT_EQ(rep.exit_code, 0) << rep.output;
  EXPECT_TRUE(std::filesystem::exists(dir.file("report/metrics.csv"))) << rep.output;
  // No tlx.csv in a simulated session: no workload section.
  EXPECT_FALSE(nlohmann::json::parse(test::read_file(dir.file("report/stats.json")))
                   .contains("workload_tlx"));
  // A second study into the same directory would leave the first one's sessions beside its own.
  const auto again = one_participant_study(dir.file("study"), 1);
  EXPECT_EQ(again.exit_code, 1) << again.output;
  EXPECT_NE(again.output.find("already holds sessions"), std::string::npos) << again.output;
}

// A tester (19 Dec): with --rounds 0 the 16 reaching rows read "nan ± nan | no | **no**" and
// counted as misses. Without a simulated value a number is n/a, outside every count.
TEST(TwinCli, AStudyWithoutReachingLeavesTheReachingRowsOutOfTheCounts) {
  test::TempDir dir;
  const auto r = one_participant_study(dir.file("study"), 0);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto table = util::read_csv(dir.file("study/validation.csv"));
  ASSERT_EQ(table.rows.size(), 36u);
  int reaching = 0;
  for (size_t i = 0; i < table.rows.size(); ++i) {
    if (table.rows[i][table.require("task")] != "reaching") continue;
    ++reaching;
    EXPECT_EQ(column_value(table, i, "n"), 0) << i;
    EXPECT_EQ(table.rows[i][table.require("inside_paper_sd")], "") << i;
    EXPECT_EQ(table.rows[i][table.require("direction_as_paper")], "") << i;
  }
  EXPECT_EQ(reaching, 16);
  EXPECT_NE(r.output.find(" of 20 numbers inside"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("16 numbers have no simulated value"), std::string::npos) << r.output;
  std::ifstream md(dir.file("study/validation.md"));
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| n/a |"), std::string::npos);
  EXPECT_NE(text.find(" of 20 numbers inside"), std::string::npos) << text;
}

// A tester (19 Dec): a report of a drawing-only session written over one with reaching left
// the first one's 13 reaching figures beside the new ones, as if they were theirs.
TEST(TwinCli, AReportOverAnEarlierOneLeavesNoneOfItsFigures) {
  test::TempDir dir;
  const std::string with_reaching = small_study(dir);
  const auto drawing_only = one_participant_study(dir.file("drawing"), 0);
  ASSERT_EQ(drawing_only.exit_code, 0) << drawing_only.output;
  const std::string figures = dir.file("report/figures");
  auto reaching_figures = [&] {
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator(figures))
      n += e.path().filename().string().find("reaching") != std::string::npos;
    return n;
  };
  const auto first =
      test::run(test::bin("ceac") + " report " + with_reaching + " --out " + dir.file("report"));
  ASSERT_EQ(first.exit_code, 0) << first.output;
  ASSERT_GT(reaching_figures(), 0);
  test::write_file(figures + "/mine_reaching.txt", "the user's own file");
  const auto second =
      test::run(test::bin("ceac") + " report " + dir.file("drawing/sessions/SIM01-sim") +
                " --out " + dir.file("report"));
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_EQ(reaching_figures(), 1) << "only the user's file";
  EXPECT_TRUE(std::filesystem::exists(figures + "/mine_reaching.txt"));
}

// A tester (19 Dec): on a session whose trials.csv has its header only, report and whatif
// exited 0 with an empty metrics.csv, "{}" statistics and "0 trials".
TEST(TwinCli, ASessionWithoutTrialsIsAnErrorForReportAndWhatIf) {
  test::TempDir dir;
  const std::string session = small_study(dir);
  const std::string csv = test::read_file(session + "/trials.csv");
  test::write_file(session + "/trials.csv", csv.substr(0, csv.find('\n') + 1));
  for (const std::string& command :
       {" report " + session + " --out " + dir.file("report") + " --no-figures",
        " whatif " + session + " --output " + dir.file("whatif") + " --no-figures"}) {
    const auto r = test::run(test::bin("ceac") + command);
    EXPECT_EQ(r.exit_code, 1) << command << "\n" << r.output;
    EXPECT_NE(r.output.find("lists no trial"), std::string::npos) << r.output;
  }
}

TEST(TwinCli, WhatIfReproducesTheRecordedLawAndDiffersForAnother) {
  test::TempDir dir;
  const std::string session = small_study(dir);
  auto whatif = [&](const std::string& args, const std::string& out) {
    const auto r = test::run(test::bin("ceac") + " whatif " + session + " " + args +
                             " --no-figures --output " + dir.file(out));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return util::read_csv(dir.file(out + "/whatif.csv"));
  };
  const auto same = whatif("--controller ceac", "same");
  const auto ccc = whatif("--controller ccc --gain 6", "ccc");
  ASSERT_EQ(same.rows.size(), 14u);
  const size_t id = same.require("trial_id"), arm = same.require("arm");
  int prosthesis = 0;
  for (size_t r = 0; r < same.rows.size(); ++r) {
    if (same.rows[r][arm] != "prosthesis") continue;
    ++prosthesis;
    SCOPED_TRACE(same.rows[r][id]);
    EXPECT_EQ(same.rows[r][same.require("trunk_source")], "phi_deg");
    // The simulated session records the controller's status: the twin never loses its input.
    EXPECT_EQ(same.rows[r][same.require("dropout_model")], "recorded");
    EXPECT_EQ(column_value(same, r, "dropout_rows"), 0);
    // The recorded law on its own recorded input gives back (nearly) the recorded elbow: the
    // E-TWO's lag and noise and the 100 Hz rows vs the 90 Hz controller are the difference.
    const double rms_same = column_value(same, r, "rms_difference_deg");
    EXPECT_LT(rms_same, 3.0);
    // Another law on the same trunk does not.
    EXPECT_GT(column_value(ccc, r, "rms_difference_deg"), rms_same + 1.0);
  }
  EXPECT_EQ(prosthesis, 7);
}

TEST(TwinCli, WhatIfClosedLoopRunsEachGoalThroughTheTwin) {
  test::TempDir dir;
  const std::string session = small_study(dir);
  const auto r = test::run(test::bin("ceac") + " whatif " + session +
                           " --controller ceac --gain 4 --closed-loop --output " + dir.file("cl"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto t = util::read_csv(dir.file("cl/whatif.csv"));
  ASSERT_EQ(t.rows.size(), 14u);
  for (size_t row = 0; row < t.rows.size(); ++row) {
    SCOPED_TRACE(t.rows[row][t.require("trial_id")]);
    EXPECT_GT(column_value(t, row, "closed_completion_s"), 3.0);
    EXPECT_GT(column_value(t, row, "recorded_completion_s"), 3.0);
  }
  EXPECT_TRUE(std::filesystem::exists(dir.file("cl/figures/prosthesis_drawing_large_FAST_1.png")));
  // Bad input is refused by name.
  const auto bad = test::run(test::bin("ceac") + " whatif " + session + " --controller pid");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("--controller"), std::string::npos) << bad.output;
}

TEST(TwinCli, TuneReportsAParetoFrontWithThePapersGainsMarked) {
  test::TempDir dir;
  const auto r =
      test::run(test::bin("ceac") +
                " tune --zeta 1,2,1 --fc 0.1 --gain 3,6 --seeds 1 --no-reaching --output " +
                dir.file("tune"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto t = util::read_csv(dir.file("tune/tune.csv"));
  // The grid holds the paper's gains: nothing added; zeta 1 given twice is one candidate.
  ASSERT_EQ(t.rows.size(), 4u);
  int paper = 0, front = 0;
  std::vector<std::array<double, 3>> objectives;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    paper += column_value(t, i, "paper") == 1;
    front += column_value(t, i, "pareto_drawing") == 1;
    objectives.push_back({column_value(t, i, "drawing_completion_s"),
                          column_value(t, i, "drawing_precision_mm"),
                          column_value(t, i, "drawing_trunk_rom_deg")});
    EXPECT_GT(objectives.back()[0], 3.0);
  }
  EXPECT_EQ(paper, 1);
  EXPECT_GE(front, 1);
  // --no-reaching: its columns are empty, not 0.000 that reads as a measured zero (a tester).
  for (const auto& row : t.rows) {
    EXPECT_EQ(row[t.require("reaching_completion_s")], "");
    EXPECT_EQ(row[t.require("reaching_trunk_rom_deg")], "");
  }
  // The front is what the table says: a row is on it iff no other row dominates it.
  for (size_t i = 0; i < objectives.size(); ++i) {
    bool dominated = false;
    for (size_t j = 0; j < objectives.size(); ++j) {
      if (i == j) continue;
      bool no_worse = true, better = false;
      for (int k = 0; k < 3; ++k) {
        no_worse = no_worse && objectives[j][k] <= objectives[i][k];
        better = better || objectives[j][k] < objectives[i][k];
      }
      dominated = dominated || (no_worse && better);
    }
    EXPECT_EQ(column_value(t, i, "pareto_drawing") == 1, !dominated) << i;
  }
  EXPECT_TRUE(std::filesystem::exists(dir.file("tune/pareto_drawing.png")));
  for (const std::string flag : {"--zeta -1", "--gain 1e308", "--fc nan", "--zeta 2,inf"}) {
    const auto bad = test::run(test::bin("ceac") + " tune " + flag + " --output " + dir.file("x"));
    EXPECT_EQ(bad.exit_code, 105) << flag << "\n" << bad.output;  // CLI11's ValidationError
    EXPECT_NE(bad.output.find(flag.substr(0, flag.find(' ')) + ": value '"), std::string::npos)
        << bad.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("x")));
}

TEST(TwinCli, FitWritesItsResultAndStudyRefusesAnUnknownParameter) {
  test::TempDir dir;
  // One evaluation of one participant: the tool's outputs, not the fit's quality (SimFit.*).
  const auto r =
      test::run(test::bin("ceac") + " simulate fit --participants 1 --max-evaluations 1 --output " +
                dir.file("fit"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir.file("fit/fit.json"));
  const auto fit = nlohmann::json::parse(in);
  EXPECT_EQ(fit["evaluations"], 1);
  EXPECT_EQ(fit["parameters"].size(), 10u);
  EXPECT_EQ(fit["parameters"]["elbow_weight"]["start"], 0.6);  // the hand-set values
  EXPECT_EQ(fit["parameters"]["prosthesis_elbow_weight"]["start"], 0.6);
  EXPECT_EQ(fit["parameters"]["correction_elbow_weight"]["start"], 0.6);
  EXPECT_EQ(fit["parameters"]["elbow_self_motion_deg"]["start"], 0.0);
  EXPECT_EQ(fit["parameters"]["release_min_excursion_deg"]["start"], 0.0);
  ASSERT_EQ(fit["fitted_rows"].size(), 18u);  // natural 13, prosthesis elbow 5
  double loss = 0;
  for (const auto& row : fit["fitted_rows"]) {
    const double z = (row["sim_mean"].get<double>() - row["paper_mean"].get<double>()) /
                     row["paper_sd"].get<double>();
    loss += z * z;
  }
  EXPECT_NEAR(fit["fitted_loss"].get<double>(), loss, 1e-6 * loss);
  EXPECT_EQ(util::read_csv(dir.file("fit/fit_history.csv")).rows.size(), 1u);

  const auto bad = test::run(test::bin("ceac") + " simulate study --participants 1 --set nope=1" +
                             " --output " + dir.file("study"));
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("nope=1"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("elbow_self_motion_deg"), std::string::npos) << "lists the names";
  // A tester (19 Dec): -1000 (an SD) ran as 0 while session.json recorded it; "abc" said only
  // "stod"; inf wrote NaN pens. Refused by name before anything runs.
  for (const std::string value : {"-1000", "abc", "inf", "nan", "3x", "1e9"}) {
    const auto r =
        test::run(test::bin("ceac") +
                  " simulate study --participants 1 --set elbow_self_motion_deg=" + value +
                  " --output " + dir.file("study_" + value));
    EXPECT_EQ(r.exit_code, 1) << value << "\n" << r.output;
    EXPECT_NE(r.output.find("elbow_self_motion_deg must be a number >= 0"), std::string::npos)
        << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.file("study_" + value + "/sessions"))) << value;
  }
}
