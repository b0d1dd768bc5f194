// `ceac analyze` and `ceac stats` through the real executable: contract keys, malformed input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "support.hpp"
#include "util/csv.hpp"

using ceac::test::bin;
using ceac::test::run;
using ceac::test::TempDir;
using ceac::test::write_file;

namespace {
/// A drawing trial along the line path y = 0 offset by 2 mm, 60 Hz, with an extra column.
std::string drawing_csv() {
  std::ostringstream s;
  s.precision(12);
  s << "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target,note\n";
  for (int i = 0; i <= 600; ++i) {
    const double t = i / 60.0;
    const double x = t < 1 ? -0.002 : (t < 9 ? 0.2 * (1 - std::cos(M_PI * (t - 1) / 8)) / 2 : 0.2);
    s << t << "," << x << ",0.002,0," << 5 * std::sin(t) << "," << 20 + t << "," << 90 - 2 * t
      << ",0,n" << i << "\n";
  }
  return s.str();
}
}  // namespace

TEST(AnalyzeCli, DrawingPrintsTheContractKeys) {
  TempDir dir;
  write_file(dir.file("trial.csv"), drawing_csv());
  write_file(dir.file("path.csv"), "x,y\n0,0\n0.2,0\n");
  auto r = run(bin("ceac") + " analyze --task drawing --path " + dir.file("path.csv") +
               " --filtered-out " + dir.file("f.csv") + " " + dir.file("trial.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* key :
       {"\"completion_time_s\"", "\"sparc\"", "\"sparc_paper\"", "\"precision_mm\": 2",
        "\"rom_deg\": {\"trunk\"", "\"shoulder\"", "\"elbow\"", "\"total_movement_deg\""})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
  const auto f = ceac::util::read_csv(dir.file("f.csv"));
  EXPECT_EQ(f.rows.size(), 601u);
  ASSERT_TRUE(f.find("note"));
  EXPECT_EQ(f.rows[5][*f.find("note")], "n5");
}

TEST(AnalyzeCli, ReachingPrintsPlrAndSjvi) {
  TempDir dir;
  write_file(dir.file("trial.csv"), drawing_csv());
  auto r = run(bin("ceac") + " analyze --task reaching " + dir.file("trial.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"path_length_ratio\": null"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"sjvi\""), std::string::npos);
}

namespace {
void expect_error(const std::string& csv, const std::string& where, const std::string& what) {
  TempDir dir;
  write_file(dir.file("trial.csv"), csv);
  auto r = run(bin("ceac") + " analyze --task reaching " + dir.file("trial.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find(dir.file("trial.csv") + where), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
}

std::string rows(int n, int bad_row = -1, const std::string& bad = "") {
  std::ostringstream s;
  s << "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target\n";
  for (int i = 0; i < n; ++i) {
    if (i == bad_row)
      s << bad << "\n";
    else
      s << i / 60.0 << ",0,0,0,0,0,0,0\n";
  }
  return s.str();
}
}  // namespace

TEST(AnalyzeCli, MalformedInputNamesFileLineColumn) {
  expect_error("t,pen_x,pen_y,pen_z,trunk_deg,elbow_deg,target\n0,0,0,0,0,0,0\n",
               ":1:", "shoulder_deg");
  expect_error(rows(40, 3, "0.05,0,abc,0,0,0,0,0"), ":5:3:", "pen_y");  // header = line 1
  expect_error(rows(40, 10, "0.01,0,0,0,0,0,0,0"), ":12:1:", "does not increase");
  expect_error(rows(5), ":6:1:", "only 5 samples");
}

TEST(AnalyzeCli, RefusesValuesNoPenOrJointCanHave) {
  // One pen_x of 1e308 made the precision's resampling loop for ever: `timeout` turns that hang
  // into exit 124 here. Each value is refused with its place instead.
  TempDir dir;
  std::istringstream lines(drawing_csv());
  std::ostringstream huge, mm;
  std::string line;
  for (int i = 0; std::getline(lines, line); ++i) {
    huge << (i == 50 ? "0.8166666,1e308,0.002,0,0,20,90,0,n" : line) << "\n";
    if (i == 0) {
      mm << line << "\n";
      continue;
    }
    auto cells = ceac::util::split_csv_line(line);
    for (int c = 1; c <= 3; ++c) cells[c] = std::to_string(std::stod(cells[c]) * 1000);  // in mm
    for (size_t c = 0; c < cells.size(); ++c) mm << (c ? "," : "") << cells[c];
    mm << "\n";
  }
  write_file(dir.file("huge.csv"), huge.str());
  write_file(dir.file("mm.csv"), mm.str());
  write_file(dir.file("path.csv"), "x,y\n0,0\n0.2,0\n");
  write_file(dir.file("path_mm.csv"), "x,y\n0,0\n200,0\n");
  const std::string analyze = "timeout 60 " + bin("ceac") + " analyze --task drawing --path ";
  auto r = run(analyze + dir.file("path.csv") + " " + dir.file("huge.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir.file("huge.csv") + ":51:2: column 'pen_x': '1e308'"),
            std::string::npos)
      << r.output;
  r = run(analyze + dir.file("path.csv") + " " + dir.file("mm.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("column 'pen_x'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mm?"), std::string::npos) << r.output;
  write_file(dir.file("trial.csv"), drawing_csv());
  r = run(analyze + dir.file("path_mm.csv") + " " + dir.file("trial.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir.file("path_mm.csv") + ":3:1: column 'x': '200'"), std::string::npos)
      << r.output;
  // A joint angle no joint has (trunk_deg 1e300 gave a trunk ROM of 1e299 deg).
  write_file(dir.file("angle.csv"), rows(40, 7, "0.1166,0,0,0,1e300,0,0,0"));
  r = run("timeout 60 " + bin("ceac") + " analyze --task reaching " + dir.file("angle.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir.file("angle.csv") + ":9:5: column 'trunk_deg'"), std::string::npos)
      << r.output;
}

TEST(AnalyzeCli, FilteredOutNeverOverwritesTheInput) {
  TempDir dir;
  const std::string raw = drawing_csv();
  write_file(dir.file("trial.csv"), raw);
  write_file(dir.file("path.csv"), "x,y\n0,0\n0.2,0\n");
  const std::string analyze =
      bin("ceac") + " analyze --task drawing --path " + dir.file("path.csv");
  // The same file, also by another name: refused, the raw trial kept byte for byte.
  for (const std::string& out : {dir.file("trial.csv"), dir.path().string() + "/./trial.csv"}) {
    auto r = run(analyze + " --filtered-out " + out + " " + dir.file("trial.csv"));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("--filtered-out"), std::string::npos) << r.output;
    EXPECT_EQ(ceac::test::read_file(dir.file("trial.csv")), raw);
  }
  auto r = run(analyze + " --filtered-out " + dir.file("path.csv") + " " + dir.file("trial.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(ceac::test::read_file(dir.file("path.csv")), "x,y\n0,0\n0.2,0\n");
}

// ceac whatif writes trials/<id>.csv under its --output: given the session directory itself,
// it replaced the exported trials with its own (exit 0). Refused before anything is read.
TEST(WhatIfCli, OutputIntoTheSessionIsRefused) {
  TempDir dir;
  std::filesystem::create_directories(dir.file("s/trials"));
  write_file(dir.file("s/trials/t1.csv"), drawing_csv());
  write_file(dir.file("s/trials.csv"), "trial_id\nt1\n");
  for (const std::string& out : {dir.file("s"), dir.file("s/.")}) {
    auto r = run(bin("ceac") + " whatif " + dir.file("s") + " --output " + out);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("is the session directory"), std::string::npos) << r.output;
    EXPECT_EQ(ceac::test::read_file(dir.file("s/trials/t1.csv")), drawing_csv());
  }
}

TEST(AnalyzeCli, APathOfOnePointRepeatedIsRefused) {
  TempDir dir;
  write_file(dir.file("trial.csv"), drawing_csv());
  write_file(dir.file("dot.csv"), "x,y\n0.1,0\n0.1,0\n0.1,0\n");
  auto r = run(bin("ceac") + " analyze --task drawing --path " + dir.file("dot.csv") + " " +
               dir.file("trial.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir.file("dot.csv") + ":4:1: all 3 points of the path are the same"),
            std::string::npos)
      << r.output;
}

TEST(AnalyzeCli, DrawingNeedsAPath) {
  TempDir dir;
  write_file(dir.file("trial.csv"), drawing_csv());
  auto r = run(bin("ceac") + " analyze --task drawing " + dir.file("trial.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--path"), std::string::npos) << r.output;
}

// --by naming the --group column printed a table of n/a rows; a --by column twice doubled the
// condition's name. Both exit 0 before.
TEST(StatsCli, ByMustNotRepeatOrHoldTheGroup) {
  TempDir dir;
  write_file(dir.file("m.csv"), "arm,speed,ct\nA,SLOW,1\nA,SLOW,2\nA,SLOW,3\nB,SLOW,2\nB,SLOW,4\n");
  const std::string stats =
      bin("ceac") + " stats " + dir.file("m.csv") + " --metric ct --group arm";
  auto r = run(stats + " --by arm");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--by arm: it is the --group column"), std::string::npos) << r.output;
  r = run(stats + " --by speed,,speed");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--by speed: listed twice"), std::string::npos) << r.output;
  r = run(stats + " --by speed");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(StatsCli, JsonAndTable) {
  TempDir dir;
  write_file(dir.file("m.csv"),
             "arm,size,t\nnatural,L,1\nnatural,L,2\nnatural,L,3\nnatural,L,4\nnatural,L,5\n"
             "prosthesis,L,2\nprosthesis,L,4\nprosthesis,L,6\nprosthesis,L,8\nprosthesis,L,10\n");
  auto r =
      run(bin("ceac") + " stats " + dir.file("m.csv") + " --metric t --group arm --by size --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* key : {"\"size\": \"L\"", "\"groups\": [\"natural\", \"prosthesis\"]",
                          "\"n\": [5, 5]", "\"mean\": [3, 6]", "\"t\": -1.8973665961",
                          "\"df\": 5.88235294", "\"p\": 0.10753", "\"stars\": \"ns\""})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
  auto table = run(bin("ceac") + " stats " + dir.file("m.csv") + " --metric t --group arm");
  ASSERT_EQ(table.exit_code, 0) << table.output;
  EXPECT_NE(table.output.find("ns"), std::string::npos) << table.output;
  // --per-participant needs the participant column; with one it pairs (docs/analysis.md).
  auto unnamed = run(bin("ceac") + " stats " + dir.file("m.csv") +
                     " --metric t --group arm --per-participant");
  EXPECT_NE(unnamed.exit_code, 0);
  EXPECT_NE(unnamed.output.find("missing column 'participant'"), std::string::npos)
      << unnamed.output;
  auto paired = run(bin("ceac") + " stats " + dir.file("m.csv") +
                    " --metric t --group arm --per-participant --participant-column size --json");
  ASSERT_EQ(paired.exit_code, 0) << paired.output;
  EXPECT_NE(paired.output.find("\"n\": [1, 1]"), std::string::npos) << paired.output;
  EXPECT_NE(paired.output.find("\"stars\": \"n/a\""), std::string::npos) << paired.output;
  auto missing = run(bin("ceac") + " stats " + dir.file("m.csv") + " --metric x --group arm");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("m.csv:1: missing column 'x'"), std::string::npos)
      << missing.output;
}
