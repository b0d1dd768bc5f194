// `ceac simulate`, the front-end a person looks at: the real executable. The line demonstration's
// printed figures are the library's (same seed, same result in-process and from the command
// line), every trial is written in the analysis trial format, runs are reproducible by seed, and
// bad input is refused by name.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "figure_checks.hpp"
#include "sim/offline.hpp"
#include "support.hpp"

using namespace ceac;
using nlohmann::json;

namespace {
// The last line of a command's output (the JSON summary).
json last_json_line(const std::string& output) {
  const size_t end = output.find_last_not_of('\n');
  const size_t start = output.rfind('\n', end);
  return json::parse(output.substr(start == std::string::npos ? 0 : start + 1));
}

const char* kTrialHeader = "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target";
}  // namespace

TEST(SimulateCli, LineDemonstrationPrintsTheLibrarysFigures) {
  test::TempDir dir;
  const auto r = test::run(test::bin("ceac") + " simulate line --output " + dir.file("line"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("overshoot_B_mm"), std::string::npos) << r.output;  // the table
  const json j = last_json_line(r.output);
  ASSERT_EQ(j["arms"].size(), 3u);
  const char* arms[] = {"natural", "ccc", "ceac"};
  for (size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(arms[i]);
    const json& a = j["arms"][i];
    EXPECT_EQ(a["arm"], arms[i]);
    const sim::LineMetrics m = sim::line_demo(sim::ParticipantConfig{}, *sim::parse_arm(arms[i]));
    EXPECT_NEAR(a["trunk_min_rel_start_deg"].get<double>(), m.trunk_min_rel_start_deg, 1e-3);
    EXPECT_NEAR(a["trunk_at_b_rel_start_deg"].get<double>(), m.trunk_at_b_rel_start_deg, 1e-3);
    EXPECT_NEAR(a["overshoot_at_b_m"].get<double>(), m.overshoot_at_b_m, 1e-4);
    EXPECT_NEAR(a["reach_m"].get<double>(), m.reach_m, 1e-4);
    EXPECT_EQ(a["reached_b_prime"].get<bool>(), m.reached_b_prime);
    for (const char* key : {"line_file", "extended_file"}) {
      const std::string text = test::read_file(a[key].get<std::string>());
      EXPECT_EQ(text.rfind(kTrialHeader, 0), 0u) << key;
      EXPECT_GT(std::count(text.begin(), text.end(), '\n'), 300) << key;  // > 3 s at 100 Hz
    }
  }
}

TEST(SimulateCli, SameSeedSameTrialFileOtherSeedOther) {
  test::TempDir dir;
  const std::string path = test::source("experiment/paths/experimental_small.csv");
  auto simulate = [&](int seed, const std::string& out) {
    const auto r =
        test::run(test::bin("ceac") + " simulate drawing --arm ceac --speed FAST --path " + path +
                  " --seed " + std::to_string(seed) + " --output " + out);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const json j = last_json_line(r.output);
    EXPECT_TRUE(j["completed"].get<bool>());
    return test::read_file(j["file"].get<std::string>());
  };
  const std::string a = simulate(5, dir.file("a")), b = simulate(5, dir.file("b"));
  const std::string c = simulate(6, dir.file("c"));
  EXPECT_EQ(a.rfind(kTrialHeader, 0), 0u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(SimulateCli, BadInputIsRefusedByName) {
  test::TempDir dir;
  test::write_file(dir.file("bad.csv"), "x,y\n0,0\n0,abc\n");
  const std::string ceac = test::bin("ceac") + " simulate ";
  const std::string out = " --output " + dir.file("out");
  const std::string small = test::source("experiment/paths/experimental_small.csv");
  // Exit 1 for what the simulation refuses; CLI11's ValidationError code (105) for an option
  // value outside its range, caught while parsing.
  const int kRange = static_cast<int>(CLI::ExitCodes::ValidationError);
  const struct {
    std::string args, message;
    int exit_code = 1;
  } cases[] = {
      // "all" is the line's own choice (a tester: its refusal listed only the other three).
      {"line --arm elbow" + out, "--arm 'elbow' is not natural, ccc, ceac or all"},
      {"drawing --arm all --path " + small + out, "--arm 'all' is not natural, ccc or ceac"},
      {"drawing --path " + small + " --speed QUICK" + out, "--speed 'QUICK'"},
      {"drawing --path " + dir.file("missing.csv") + out, "missing.csv: cannot open path file"},
      {"drawing --path " + dir.file("bad.csv") + out, "bad.csv:3:2: column 'y'"},
      {"reaching --layout " + dir.file("missing.csv") + out, "missing.csv"},
      {"drawing --path " + small + " --stature 2.5" + out, "stature_m = 2.5"},
      {"line --stature 2.5" + out, "stature_m = 2.5"},
      {"line --speed-cm-s 0" + out, "--speed-cm-s: value '0' must be in [0.1, 100]", kRange},
      {"line --speed-cm-s -1" + out, "--speed-cm-s: value '-1' must be in [0.1, 100]", kRange},
      {"line --speed-cm-s nan" + out, "--speed-cm-s: value 'nan' is not a finite number", kRange},
      {"block --rounds -1" + out, "--rounds: Value -1 not in range", kRange},
  };
  for (const auto& c : cases) {
    const auto r = test::run(ceac + c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    // Refused before anything is printed: no half table of the line demonstration.
    EXPECT_EQ(r.output.find("overshoot_B_mm"), std::string::npos) << c.args << "\n" << r.output;
  }
}

// The summary says null for what does not apply to the task (a reaching round has no precision,
// a drawing trial no targets) and for the completion time of a trial that did not complete.
TEST(SimulateCli, FiguresThatDoNotApplyAreNull) {
  test::TempDir dir;
  const std::string ceac = test::bin("ceac") + " simulate ";
  {
    const auto r = test::run(ceac + "reaching --arm natural --output " + dir.file("reach"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const json j = last_json_line(r.output);
    EXPECT_EQ(j["targets_acquired"], 9);
    EXPECT_GT(j["completion_time_s"].get<double>(), 10.0);
    for (const char* key : {"precision_mm", "max_error_mm", "pen_down_fraction"})
      EXPECT_TRUE(j[key].is_null()) << key << ": " << j[key];
  }
  {
    // A path running 1.5 m away from the participant: it cannot be drawn.
    test::write_file(dir.file("far.csv"), "x,y\n0,0\n0,1.5\n");
    const auto r = test::run(ceac + "drawing --arm natural --path " + dir.file("far.csv") +
                             " --output " + dir.file("far"));
    ASSERT_EQ(r.exit_code, 3) << r.output;
    const json j = last_json_line(r.output);
    EXPECT_FALSE(j["completed"].get<bool>());
    EXPECT_TRUE(j["completion_time_s"].is_null()) << j["completion_time_s"];
    EXPECT_TRUE(j["targets_acquired"].is_null()) << j["targets_acquired"];
    EXPECT_TRUE(j["precision_mm"].is_number()) << j["precision_mm"];
  }
}

// Issue 19: `ceac simulate line` draws the paper's Fig. 3 from the trials it wrote, in every
// requested format: a column per arm in the paper's order (CCC, CEAC, natural arm), each arm's pen
// in its own colour. One arm draws one column.
TEST(SimulateCli, LineDemonstrationWritesFigure3InEveryFormat) {
  test::TempDir dir;
  const auto r = test::run(test::bin("ceac") + " simulate line --format png,svg,pdf --dpi 100 " +
                           "--output " + dir.file("line"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string base = dir.file("line/fig3_line_demonstration");
  const json summary = last_json_line(r.output);
  ASSERT_EQ(summary["figure"].size(), 3u) << summary.dump();
  for (const char* ext : {".png", ".svg", ".pdf"}) {
    ASSERT_TRUE(std::filesystem::exists(base + ext)) << base + ext;
    EXPECT_GT(std::filesystem::file_size(base + ext), 1000u) << base + ext;
  }
  EXPECT_TRUE(test::is_png(base + ".png"));
  EXPECT_TRUE(test::is_pdf(base + ".pdf"));
  std::string error;
  const std::string words = test::svg_words(base + ".svg", &error);
  ASSERT_FALSE(words.empty()) << error;
  EXPECT_NE(words.find("20 cm line at 8 cm/s (simulated, seed 1)"), std::string::npos) << words;
  const size_t ccc = words.find("\nCCC\n"), ceac = words.find("\nCEAC\n"),
               natural = words.find("\nnatural arm\n");
  ASSERT_NE(ccc, std::string::npos) << words;
  ASSERT_NE(ceac, std::string::npos) << words;
  ASSERT_NE(natural, std::string::npos) << words;
  EXPECT_LT(ccc, ceac);
  EXPECT_LT(ceac, natural);
  for (const char* label : {"pen forward, y (cm)", "pen height, z (cm)", "time (s)",
                            "pen velocity forward (cm/s)", "joint angle from its start (deg)"})
    EXPECT_NE(words.find(label), std::string::npos) << label;
  // The three pens are drawn: CCC purple, CEAC dark red, natural blue (plot_stream.hpp).
  EXPECT_TRUE(test::svg_strokes_colour(base + ".svg", 130, 60, 170));
  EXPECT_TRUE(test::svg_strokes_colour(base + ".svg", 170, 0, 40));
  EXPECT_TRUE(test::svg_strokes_colour(base + ".svg", 30, 80, 220));

  // One arm, the default format: one column, PNG only.
  const auto one = test::run(test::bin("ceac") + " simulate line --arm ceac --dpi 100 --output " +
                             dir.file("one"));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_TRUE(test::is_png(dir.file("one/fig3_line_demonstration.png")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("one/fig3_line_demonstration.svg")));
  const auto svg_one = test::run(test::bin("ceac") + " simulate line --arm ceac --format svg " +
                                 "--output " + dir.file("svg"));
  ASSERT_EQ(svg_one.exit_code, 0) << svg_one.output;
  const std::string one_svg = dir.file("svg/fig3_line_demonstration.svg");
  const std::string one_words = test::svg_words(one_svg);
  EXPECT_NE(one_words.find("\nCEAC\n"), std::string::npos) << one_words;
  EXPECT_EQ(one_words.find("\nCCC\n"), std::string::npos) << one_words;
  EXPECT_TRUE(test::svg_strokes_colour(one_svg, 170, 0, 40));
  EXPECT_FALSE(test::svg_strokes_colour(one_svg, 130, 60, 170));
  EXPECT_FALSE(test::svg_strokes_colour(one_svg, 30, 80, 220));

  const auto bad =
      test::run(test::bin("ceac") + " simulate line --format png,gif --output " + dir.file("bad"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("'gif' is not one of png, svg, pdf"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("bad")));  // refused before anything is written
}

// The paper's Fig. 4: --speeds adds the CEAC line at each speed, a column per speed on its own
// time axis; the slowest is drawn without the elbow (the paper's 1.5 cm/s line, compensatory).
TEST(SimulateCli, LineSpeedsWriteFigure4) {
  test::TempDir dir;
  const auto r = test::run(test::bin("ceac") + " simulate line --arm ceac --speeds 1.5,30 " +
                           "--format svg,pdf --output " + dir.file("s"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json summary = last_json_line(r.output);
  ASSERT_EQ(summary["speeds"].size(), 2u) << summary.dump();
  EXPECT_EQ(summary["speeds"][0]["speed_cm_s"], 1.5);
  EXPECT_LT(summary["speeds"][0]["elbow_active_fraction"].get<double>(), 0.05);
  EXPECT_GT(summary["speeds"][1]["elbow_active_fraction"].get<double>(), 0.3);
  const std::string base = dir.file("s/fig4_line_speeds");
  EXPECT_TRUE(test::is_pdf(base + ".pdf"));
  EXPECT_FALSE(std::filesystem::exists(base + ".png"));
  std::string error;
  const std::string words = test::svg_words(base + ".svg", &error);
  ASSERT_FALSE(words.empty()) << error;
  EXPECT_NE(words.find("CEAC at 2 speeds (simulated, seed 1)"), std::string::npos) << words;
  const size_t slow = words.find("\n1.5 cm/s\n"), fast = words.find("\n30 cm/s\n");
  ASSERT_NE(slow, std::string::npos) << words;
  ASSERT_NE(fast, std::string::npos) << words;
  EXPECT_LT(slow, fast);
  EXPECT_EQ(words.find("B' at"), std::string::npos) << words;  // A and B only
  // Two columns: 2 x 88 mm = 499 pt.
  EXPECT_NE(test::read_file(base + ".svg").find("width=\"499"), std::string::npos);
  const auto bad =
      test::run(test::bin("ceac") + " simulate line --speeds 3,abc --output " + dir.file("bad"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--speeds: 'abc' is not a speed"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("bad")));
}
