// Session integrity of `ceac export` (issue 19): the latest attempt decides, killed attempts and
// never-started trials are listed, a logger restart inside a trial is flagged, events of other
// sessions are ignored, the runner's progress.json is reconciled with the recording; and the
// true per-trial metadata: the controller each trial ran with, as the controller reported it.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "recording/codec.hpp"
#include "recording/export.hpp"
#include "recording/store.hpp"
#include "support.hpp"
#include "synthetic.hpp"
#include "synthetic_recording.hpp"

namespace ceac {
namespace {

using nlohmann::json;
using test::Recording;

using test::kFrame;
using test::kSecond;
using test::kT0;

void write_progress(const std::string& dir, const json& trials) {
  json order = json::array();
  for (auto it = trials.begin(); it != trials.end(); ++it) order.push_back(it.key());
  test::write_file(dir + "/progress.json",
                   json{{"session_id", "S-P01"}, {"order", order}, {"trials", trials}}.dump());
}

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json's destructor (see dump.cpp).
struct Exported {
  recording::ExportResult result;
  json doc;
  std::string index;
  const json* not_exported(const std::string& id, const std::string& kind) const {
    for (const auto& n : doc["not_exported"])
      if (n["trial_id"] == id && n["kind"] == kind) return &n;
    return nullptr;
  }
  const json* trial(const std::string& id) const {
    for (const auto& t : doc["trials"])
      if (t["trial_id"] == id) return &t;
    return nullptr;
  }
  /// The trials.csv cell of trial `id` in column `name` (no quoted commas in these tests).
  std::string column(const std::string& id, const std::string& name) const {
    auto split = [](const std::string& line) {
      std::vector<std::string> cells;
      std::istringstream in(line);
      for (std::string c; std::getline(in, c, ',');) cells.push_back(c);
      if (!line.empty() && line.back() == ',') cells.emplace_back();
      return cells;
    };
    std::istringstream lines(index);
    std::string line;
    std::getline(lines, line);
    const auto header = split(line);
    const auto at = std::find(header.begin(), header.end(), name);
    while (std::getline(lines, line)) {
      const auto cells = split(line);
      if (!cells.empty() && cells[0] == id && at != header.end() &&
          static_cast<size_t>(at - header.begin()) < cells.size())
        return cells[static_cast<size_t>(at - header.begin())];
    }
    return "<no " + name + " of " + id + ">";
  }
};

Exported run_export(test::TempDir& dir) {
  recording::ExportOptions options;
  options.session_dir = dir.path().string();
  options.source_dir = CEAC_SOURCE_DIR;
  Exported e;
  e.result = recording::export_session(options);
  e.doc = json::parse(test::read_file(dir.file("export.json")));
  e.index = test::read_file(dir.file("trials.csv"));
  return e;
}

const std::string kA = "prosthesis-drawing-large-MEDIUM-1";
const std::string kB = "prosthesis-drawing-large-MEDIUM-2";

TEST(ExportIntegrity, AnAbortedRedoIsNotExportedAsCompleted) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 12 * kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 3 * kSecond, {{"completion_time_s", 2.9}});
    // The operator redoes it; the redo is aborted.
    r.event(test::K::kTrialStart, kA, kT0 + 5 * kSecond, {{"attempt", 2}});
    r.event(test::K::kTrialAbort, kA, kT0 + 7 * kSecond,
            {{"attempt", 2}, {"reason", "aborted by the operator"}});
  }
  const auto e = run_export(dir);
  EXPECT_TRUE(e.result.trials.empty());
  EXPECT_EQ(e.index.find(kA), std::string::npos) << e.index;
  ASSERT_NE(e.not_exported(kA, "trial_abort"), nullptr) << e.doc["not_exported"].dump();
  EXPECT_EQ((*e.not_exported(kA, "trial_abort"))["attempt"], 2);
  EXPECT_EQ(e.result.not_exported, std::vector<std::string>{kA});
  EXPECT_FALSE(std::filesystem::exists(dir.file("trials/" + kA + ".csv")));
}

TEST(ExportIntegrity, ACompletedRedoIsExportedFromItsLastAttempt) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 12 * kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 3 * kSecond, {{"completion_time_s", 2.9}});
    r.event(test::K::kTrialStart, kA, kT0 + 5 * kSecond, {{"attempt", 2}});
    r.event(test::K::kTrialEnd, kA, kT0 + 9 * kSecond,
            {{"attempt", 2}, {"completion_time_s", 3.9}});
  }
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 1u);
  EXPECT_NE(e.index.find(kA + ",P01,prosthesis,drawing,drawing,large,MEDIUM,2,"),
            std::string::npos);
  EXPECT_NE(e.index.find(",2,3.9,"), std::string::npos) << e.index;  // attempt 2, its time
}

TEST(ExportIntegrity, KilledAttemptIsListedAsKilled) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 20 * kSecond);
    r.session_start(kT0 - kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    // `ceac session` killed here; resumed: a new session_start, the trial again.
    r.session_start(kT0 + 5 * kSecond);
    r.event(test::K::kTrialStart, kA, kT0 + 6 * kSecond, {{"attempt", 2}});
    r.event(test::K::kTrialEnd, kA, kT0 + 9 * kSecond, {{"attempt", 2}});
    // And one killed again while started twice without a session restart (lost link).
    r.event(test::K::kTrialStart, kB, kT0 + 10 * kSecond);
    r.event(test::K::kTrialStart, kB, kT0 + 12 * kSecond, {{"attempt", 2}});
  }
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 1u);
  const json* killed = e.not_exported(kA, "killed");
  ASSERT_NE(killed, nullptr) << e.doc["not_exported"].dump();
  EXPECT_EQ((*killed)["attempt"], 1);
  EXPECT_EQ((*killed)["time_ns"], kT0);
  EXPECT_NE((*killed)["reason"].get<std::string>().find("session was restarted"),
            std::string::npos);
  ASSERT_NE(e.not_exported(kB, "killed"), nullptr);
  EXPECT_NE(e.not_exported(kB, "unfinished"), nullptr);  // the second attempt never ended
  EXPECT_EQ(e.result.not_exported, std::vector<std::string>{kB});
}

TEST(ExportIntegrity, TrialsThatNeverStartedAreListed) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 5 * kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 3 * kSecond);
  }
  write_progress(dir.path().string(),
                 {{kA, {{"status", "done"}, {"attempts", 1}}},
                  {kB, {{"status", "pending"}, {"attempts", 0}}},
                  {"natural-reaching-1", {{"status", "pending"}, {"attempts", 0}}}});
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 1u);
  ASSERT_NE(e.not_exported(kB, "not_started"), nullptr) << e.doc["not_exported"].dump();
  ASSERT_NE(e.not_exported("natural-reaching-1", "not_started"), nullptr);
  // In progress.json's order (here its keys' order).
  EXPECT_EQ(e.result.not_exported, (std::vector<std::string>{"natural-reaching-1", kB}));
}

TEST(ExportIntegrity, ProgressAndRecordingAreReconciled) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 10 * kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 3 * kSecond);
  }
  // The runner says kA was aborted (its trial_abort never reached the logger), and kB done
  // although the recording has no trace of it (the logger was down).
  write_progress(dir.path().string(), {{kA, {{"status", "aborted"}, {"reason", "timeout"}}},
                                       {kB, {{"status", "done"}, {"attempts", 1}}}});
  const auto e = run_export(dir);
  EXPECT_TRUE(e.result.trials.empty());
  const json* disagrees = e.not_exported(kA, "progress_disagrees");
  ASSERT_NE(disagrees, nullptr) << e.doc["not_exported"].dump();
  EXPECT_NE((*disagrees)["reason"].get<std::string>().find("'aborted': timeout"),
            std::string::npos);
  EXPECT_NE(e.not_exported(kB, "missing_from_recording"), nullptr);
}

TEST(ExportIntegrity, EventsOfOtherSessionsAreIgnored) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 10 * kSecond);
    r.session_start(kT0 - kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 3 * kSecond);
    // Another session on the same domain (a second rig, a replay): same trial ids.
    r.event(test::K::kTrialStart, kB, kT0 + 4 * kSecond, {}, "S-P02");
    r.event(test::K::kTrialEnd, kB, kT0 + 6 * kSecond, {}, "S-P02");
    r.event(test::K::kTrialAbort, kA, kT0 + 7 * kSecond, {}, "S-P02");
  }
  test::write_file(dir.file("session.json"), json{{"session_id", "S-P01"}}.dump());
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 1u);
  EXPECT_EQ(e.result.trials[0].trial_id, kA);
  EXPECT_EQ(e.index.find(kB), std::string::npos);
  bool warned = false;
  for (const auto& w : e.result.warnings)
    warned = warned || w.find("3 session events of session 'S-P02' ignored") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(ExportIntegrity, LoggerRestartInsideATrialIsFlagged) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    const int64_t run1 = r.store().begin_logger_run(kT0 - 10 * kSecond, "v");
    r.store().end_logger_run(run1, kT0 + 2 * kSecond);
    r.store().begin_logger_run(kT0 + 4 * kSecond, "v");  // 2 s later, inside kA
    r.frames(kT0, kT0 + 2 * kSecond);
    r.frames(kT0 + 4 * kSecond, kT0 + 10 * kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 6 * kSecond);
    r.event(test::K::kTrialStart, kB, kT0 + 7 * kSecond);
    r.event(test::K::kTrialEnd, kB, kT0 + 9 * kSecond);
  }
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 2u);
  const json* a = e.trial(kA);
  ASSERT_NE(a, nullptr);
  ASSERT_EQ((*a)["recording_gaps"].size(), 1u);
  EXPECT_NEAR((*a)["recording_gaps"][0]["at_most_s"].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR((*a)["max_frame_gap_s"].get<double>(), 2.0, 0.02);
  EXPECT_TRUE((*e.trial(kB))["recording_gaps"].empty());
  // trials.csv: the recording_gap column; the logger's absence is also a gap of every stream.
  EXPECT_NE(e.index.find(",recording_gap,task_server_completion_time_s"), std::string::npos);
  EXPECT_EQ(e.column(kA, "recording_gap"), "1") << e.index;
  EXPECT_EQ(e.column(kB, "recording_gap"), "0") << e.index;
  EXPECT_EQ(e.column(kA, "stream_gaps"), "1") << e.index;
  ASSERT_EQ((*a)["stream_gaps"].size(), 1u);
  EXPECT_EQ((*a)["stream_gaps"][0]["kind"], "logger");
  EXPECT_EQ(e.column(kB, "stream_gaps"), "0") << e.index;
}

// The controller each trial REALLY ran with: natural trials locked, prosthesis trials CEAC with
// the gain the controller reported, although the last parameter request was the prosthesis one.
TEST(ExportMetadata, PerTrialControllerIsWhatTheControllerReported) {
  test::TempDir dir;
  const std::string natural = "natural-drawing-large-MEDIUM-1";
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 12 * kSecond);
    r.controller(kT0 - kSecond, kT0 + 5 * kSecond, "locked", 3.0);
    r.controller(kT0 + 5 * kSecond + kSecond / 100, kT0 + 12 * kSecond, "ceac", 4.5);
    r.event(test::K::kTrialStart, natural, kT0, {{"arm", "natural"}});
    r.event(test::K::kTrialEnd, natural, kT0 + 4 * kSecond, {{"arm", "natural"}});
    r.event(test::K::kTrialStart, kA, kT0 + 6 * kSecond);
    r.event(test::K::kTrialEnd, kA, kT0 + 10 * kSecond);
  }
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 2u);
  const json& n = (*e.trial(natural))["controller"];
  EXPECT_EQ(n["mode"], "locked");
  EXPECT_EQ(n["changed_during_trial"], false);
  EXPECT_GT(n["statuses"]["locked"].get<int>(), 300);
  const json& p = (*e.trial(kA))["controller"];
  EXPECT_EQ(p["mode"], "ceac");
  EXPECT_DOUBLE_EQ(p["gain_per_s"].get<double>(), 4.5);
  EXPECT_DOUBLE_EQ(p["deadzone_deg"].get<double>(), 2.0);
  EXPECT_NE(e.index.find(natural + ",P01,natural,"), std::string::npos);
  EXPECT_NE(e.index.find(",locked,2,0.1,3,0,0,"), std::string::npos) << e.index;
  EXPECT_NE(e.index.find(",ceac,2,0.1,4.5,0,0,"), std::string::npos) << e.index;
  // The software that exported it, with its commit.
  EXPECT_EQ(e.doc["software"]["version"], CEAC_VERSION);
  EXPECT_GE(e.doc["software"]["commit"].get<std::string>().size(), 7u);
}

TEST(ExportMetadata, ControllerChangeDuringATrialIsSaid) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 6 * kSecond);
    r.controller(kT0 - kSecond, kT0 + 2 * kSecond, "ceac", 3.0);
    r.controller(kT0 + 2 * kSecond + kSecond / 100, kT0 + 6 * kSecond, "ccc", 3.0);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 5 * kSecond);
  }
  const auto e = run_export(dir);
  const json& c = (*e.trial(kA))["controller"];
  EXPECT_EQ(c["changed_during_trial"], true);
  EXPECT_EQ(c["mode"], "ccc");  // the setting with most states in the trial
  EXPECT_EQ(c["settings_seen"].size(), 2u);
}

TEST(ExportMetadata, TrunkCalibrationPerTrial) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 10 * kSecond);
    r.trunk(kT0, kT0 + 7 * kSecond, 3);
    r.trunk(kT0 + 7 * kSecond + kSecond / 100, kT0 + 10 * kSecond, 4);  // re-calibrated
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 4 * kSecond);
    r.event(test::K::kTrialStart, kB, kT0 + 5 * kSecond);
    r.event(test::K::kTrialEnd, kB, kT0 + 9 * kSecond);
  }
  const auto e = run_export(dir);
  const json& a = (*e.trial(kA))["trunk_calibration"];
  EXPECT_EQ(a["calibration_ids"], json::array({3}));
  EXPECT_EQ(a["recalibrated_during_trial"], false);
  const json& b = (*e.trial(kB))["trunk_calibration"];
  EXPECT_EQ(b["calibration_ids"], json::array({3, 4}));
  EXPECT_EQ(b["recalibrated_during_trial"], true);
}

TEST(ExportMetadata, DataDictionaryDescribesEveryExportedColumn) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 4 * kSecond);
    r.event(test::K::kTrialStart, kA, kT0);
    r.event(test::K::kTrialEnd, kA, kT0 + 3 * kSecond);
  }
  run_export(dir);
  const json d = json::parse(test::read_file(dir.file("data_dictionary.json")));
  auto header_of = [](const std::string& file) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    return line;
  };
  auto names = [&](const std::string& file) {
    std::string joined;
    for (const auto& f : d["files"])
      if (f["file"] == file)
        for (const auto& c : f["columns"])
          joined += (joined.empty() ? "" : ",") + c["name"].get<std::string>();
    return joined;
  };
  EXPECT_EQ(names("trials.csv"), header_of(dir.file("trials.csv")));
  EXPECT_EQ(names("trials/<trial_id>.csv"), header_of(dir.file("trials/" + kA + ".csv")));
  for (const auto& f : d["files"])
    for (const auto& c : f.value("columns", json::array()))
      EXPECT_FALSE(c["meaning"].get<std::string>().empty()) << c["name"];
  const std::string md = test::read_file(dir.file("data_dictionary.md"));
  EXPECT_NE(md.find("| `pen_x` | m |"), std::string::npos);
  EXPECT_NE(md.find("| `t` | s |"), std::string::npos);
  EXPECT_NE(md.find("relative to the calibration posture"), std::string::npos);
}

TEST(ExportMetadata, ReachingLayoutIsCopiedIntoTheSession) {
  test::TempDir dir;
  const std::string reach = "prosthesis-reaching-1";
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 4 * kSecond);
    const json d = {{"task", "reaching"},
                    {"block", "reaching"},
                    {"size", ""},
                    {"speed", ""},
                    {"path", "experiment/layouts/reaching_main.csv"}};
    r.event(test::K::kTrialStart, reach, kT0, d);
    r.event(test::K::kTrialEnd, reach, kT0 + 3 * kSecond, d);
  }
  const auto e = run_export(dir);
  EXPECT_NE(e.index.find(",,layouts/reaching_main.csv,"), std::string::npos) << e.index;
  EXPECT_EQ(test::read_file(dir.file("layouts/reaching_main.csv")),
            test::read_file(test::source("experiment/layouts/reaching_main.csv")));
}

// Issue 17: a trial overlapping a gap of one of its input streams (a link cut to the Pi) is
// flagged, with the gaps listed; gaps of other streams or outside the trial are not.
TEST(ExportIntegrity, TrialOverlappingAStreamGapIsFlagged) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 10 * kSecond);
    r.controller(kT0, kT0 + 10 * kSecond, "ceac", 3.0);
    r.trial(kA, kT0, kT0 + 4 * kSecond);
    r.trial(kB, kT0 + 5 * kSecond, kT0 + 9 * kSecond);
    r.gap("silence", dds::ControllerStateTopic::name, kT0 + 6 * kSecond, kT0 + 8 * kSecond, 199);
    r.gap("silence", dds::HeartbeatTopic::name, kT0 + kSecond, kT0 + 3 * kSecond);   // not input
    r.gap("silence", dds::MocapFrameTopic::name, kT0 - 3 * kSecond, kT0 - kSecond);  // before A
    r.gap("open", dds::TrackerPoseTopic::name, kT0 + 8'500'000'000LL, kT0 + 20 * kSecond);
  }
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 2u);
  EXPECT_TRUE((*e.trial(kA))["stream_gaps"].empty());
  EXPECT_EQ(e.column(kA, "stream_gaps"), "0") << e.index;
  const json& b = (*e.trial(kB))["stream_gaps"];
  ASSERT_EQ(b.size(), 2u) << b.dump();
  EXPECT_EQ(b[0]["topic"], dds::ControllerStateTopic::name);
  EXPECT_EQ(b[0]["kind"], "silence");
  EXPECT_EQ(b[0]["service"], "ceac-controller");
  EXPECT_EQ(b[0]["host"], "pi");
  EXPECT_NEAR(b[0]["duration_s"].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(b[0]["in_trial_s"].get<double>(), 2.0, 1e-9);
  EXPECT_EQ(b[0]["samples_lost"], 199);
  EXPECT_EQ(b[1]["kind"], "open");
  EXPECT_NEAR(b[1]["in_trial_s"].get<double>(), 0.5, 1e-9);
  EXPECT_EQ(e.column(kB, "stream_gaps"), "2") << e.index;
  // Existing columns keep their meaning: the logger did not restart.
  EXPECT_EQ(e.column(kB, "recording_gap"), "0") << e.index;
  EXPECT_TRUE((*e.trial(kB))["recording_gaps"].empty());
  EXPECT_EQ(e.doc["recording"]["gaps"], 4);
  bool warned = false;
  for (const auto& w : e.result.warnings)
    warned = warned || (w.find("'" + kB + "': 2 gap(s)") != std::string::npos);
  EXPECT_TRUE(warned);
}

// A recording made before the table `gaps` existed exports as before, with empty gap lists.
TEST(ExportIntegrity, RecordingWithoutGapsTableExports) {
  test::TempDir dir;
  {
    Recording r(dir.file("recording.db"));
    r.frames(kT0, kT0 + 4 * kSecond);
    r.trial(kA, kT0, kT0 + 3 * kSecond);
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(dir.file("recording.db").c_str(), &db), SQLITE_OK);
    EXPECT_EQ(sqlite3_exec(db, "DROP TABLE gaps", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  const auto e = run_export(dir);
  ASSERT_EQ(e.result.trials.size(), 1u);
  EXPECT_TRUE((*e.trial(kA))["stream_gaps"].empty());
  EXPECT_EQ(e.column(kA, "stream_gaps"), "0");
}

}  // namespace
}  // namespace ceac
