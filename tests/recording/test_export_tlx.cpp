// Issue 20: `ceac export` writes the session's NASA-TLX (tlx.jsonl of `ceac session`) as tlx.csv,
// one row per participant and arm condition (the settling record: a quit then a rating gives the
// rating), columns as the data dictionary lists them; a malformed tlx.jsonl is a warning.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "recording/codec.hpp"
#include "recording/export.hpp"
#include "recording/store.hpp"
#include "support.hpp"
#include "synthetic.hpp"

namespace ceac {
namespace {

using nlohmann::json;

constexpr int64_t kT0 = 1'700'000'000'000'000'000LL;
constexpr int64_t kSecond = 1'000'000'000LL;
const std::string kTrial = "prosthesis-drawing-large-MEDIUM-2";

// One completed drawing trial with its frames.
void write_recording(const std::string& db) {
  recording::StoreWriter store(db);
  recording::Codec<dds::SessionEventTopic> ev;
  recording::Codec<dds::MocapFrameTopic> mf;
  const int64_t ev_id = store.topic_id(dds::SessionEventTopic::name, ev.type_name());
  const int64_t mf_id = store.topic_id(dds::MocapFrameTopic::name, mf.type_name());
  std::vector<recording::Record> batch;
  std::vector<uint8_t> bytes;
  int64_t seq = 0;
  auto add = [&](int64_t topic, int64_t t) {
    recording::Record r;
    r.topic_id = topic;
    r.source_ns = t;
    r.receipt_ns = t + 1000;
    r.writer_guid = std::string(32, 'c');
    r.seq = ++seq;
    r.payload = bytes;
    batch.push_back(std::move(r));
  };
  uint64_t frame = 0;
  for (int64_t t = kT0; t <= kT0 + 4 * kSecond; t += 16'666'667) {
    mf.serialize(test::circle_frame(++frame, t), bytes);
    add(mf_id, t);
  }
  ev.serialize(test::trial_event(test::K::kTrialStart, kTrial, kT0), bytes);
  add(ev_id, kT0);
  ev.serialize(test::trial_event(test::K::kTrialEnd, kTrial, kT0 + 3 * kSecond), bytes);
  add(ev_id, kT0 + 3 * kSecond);
  EXPECT_TRUE(store.write_batch(batch).ok);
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
