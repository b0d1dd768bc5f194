// Issue 20: `ceac export` writes the session's NASA-TLX (tlx.jsonl of `ceac session`) as tlx.csv,
// one row per participant and arm condition (the settling record: a quit then a rating gives the
// rating), columns as the data dictionary lists them; a malformed tlx.jsonl is a warning.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "recording/export.hpp"
#include "support.hpp"
#include "synthetic_recording.hpp"

namespace ceac {
namespace {

using nlohmann::json;

using test::kSecond;
using test::kT0;
const std::string kTrial = "prosthesis-drawing-large-MEDIUM-2";

// One completed drawing trial with its frames.
void write_recording(const std::string& db) {
  test::Recording rec(db);
  rec.frames(kT0, kT0 + 4 * kSecond);
  rec.trial(kTrial, kT0, kT0 + 3 * kSecond);
}

recording::ExportResult run_export(const test::TempDir& dir) {
  recording::ExportOptions options;
  options.session_dir = dir.path().string();
  options.source_dir = CEAC_SOURCE_DIR;
  return recording::export_session(options);
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

}  // namespace

TEST(ExportTlx, WritesOneRowPerParticipantAndConditionWithTheScores) {
  test::TempDir dir;
  write_recording(dir.file("recording.db"));
  const std::string rated_weighted =
      R"({"participant":"P01","session_id":"P01-paper","arm":"prosthesis","status":"rated",)"
      R"("time_utc":"2026-12-17T21:00:00.000Z","reason":"","weighted":true,)"
      R"("rating":{"mental":50,"physical":20,"temporal":35,"performance":80,"effort":60,)"
      R"("frustration":10},"weight":{"mental":5,"physical":4,"temporal":3,"performance":2,)"
      R"("effort":1,"frustration":0}})";
  test::write_file(
      dir.file("tlx.jsonl"),
      R"({"participant":"P01","arm":"prosthesis","status":"quit","reason":"operator quit"})"
      "\n" +
          rated_weighted + "\n" +
          R"({"participant":"P01","arm":"natural","status":"skipped","reason":"tired, cold"})"
          "\n");
  const auto result = run_export(dir);
  EXPECT_EQ(result.trials.size(), 1u);
  const auto rows = lines_of(test::read_file(dir.file("tlx.csv")));
  ASSERT_EQ(rows.size(), 3u) << test::read_file(dir.file("tlx.csv"));
  // The columns are the dictionary's, in order.
  const json d = json::parse(test::read_file(dir.file("data_dictionary.json")));
  std::string names;
  for (const auto& f : d["files"])
    if (f["file"] == "tlx.csv")
      for (const auto& c : f["columns"])
        names += (names.empty() ? "" : ",") + c["name"].get<std::string>();
  EXPECT_EQ(rows[0], names);
  // (5*50 + 4*20 + 3*35 + 2*80 + 1*60 + 0*10) / 15 = 43.6667; raw = 255 / 6 = 42.5.
  EXPECT_EQ(rows[1],
            "P01,prosthesis,rated,2026-12-17T21:00:00.000Z,50,20,35,80,60,10,5,4,3,2,1,0,"
            "42.5000,43.6667,");
  EXPECT_EQ(rows[2], "P01,natural,skipped,,,,,,,,,,,,,,,,tired; cold");
  EXPECT_NE(test::read_file(dir.file("data_dictionary.md")).find("| `raw_score` | 0-100 |"),
            std::string::npos);
}

TEST(ExportTlx, NoQuestionnaireNoFileAndAMalformedOneIsAWarning) {
  test::TempDir dir;
  write_recording(dir.file("recording.db"));
  run_export(dir);
  EXPECT_FALSE(std::ifstream(dir.file("tlx.csv")).good());
  test::write_file(dir.file("tlx.jsonl"),
                   R"({"participant":"P01","arm":"natural","status":"rated","rating":{}})"
                   "\n");
  const auto result = run_export(dir);
  EXPECT_EQ(result.trials.size(), 1u);  // the trials are exported all the same
  bool said = false;
  for (const auto& w : result.warnings) said = said || w.find("tlx.jsonl:1") != std::string::npos;
  EXPECT_TRUE(said);
  EXPECT_FALSE(std::ifstream(dir.file("tlx.csv")).good());
}

}  // namespace ceac
