// `ceac session --require-logger` against the real ceac-task and the real ceac-logger: the
// session sends nothing until the logger records it, so that the recording holds the session's
// commands from its first one (the topic is volatile: a reader that matches late never gets what
// was written before it). Without a logger it gives up after --connect-timeout, naming the logger;
// a reader that can never match does not block the start. ceac-task runs with a screen
// calibration: `ceac export` says which (its heartbeats, recorded by the logger) and the display.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "recording/store.hpp"
#include "session_fakes.hpp"
#include "support.hpp"
#include "tasks/calibration.hpp"

using namespace std::chrono_literals;
using K = ceac::contracts::SessionEventKind;
namespace rec = ceac::recording;

namespace {
struct SessionFiles {
  ceac::test::TempDir dir;
  std::vector<ceac::tasks::CalibrationPoint> calibration;
  SessionFiles() {
    // Six touched points, the mocap frame the screen's within a fraction of a millimetre (the
    // fake participant's pen is in the screen frame): a near-identity fit with a residual.
    const double wobble_m[] = {0.0004, -0.0003, 0.0002, -0.0005, 0.0003, -0.0001};
    std::string csv = "screen_x,screen_y,mocap_x,mocap_y,mocap_z\n";
    const auto targets = ceac::tasks::default_calibration_targets();
    for (size_t i = 0; i < targets.size(); ++i) {
      ceac::tasks::CalibrationPoint p;
      p.screen_m = targets[i];
      p.mocap_m = {targets[i].x() + wobble_m[i], targets[i].y() - wobble_m[5 - i], 0.0};
      calibration.push_back(p);
      char row[128];
      std::snprintf(row, sizeof row, "%.6f,%.6f,%.6f,%.6f,0\n", p.screen_m.x(), p.screen_m.y(),
                    p.mocap_m.x(), p.mocap_m.y());
      csv += row;
    }
    ceac::test::write_file(dir.file("cal.csv"), csv);
    ceac::test::write_square_session(dir, "one", "[FAST]", 1, "trial_timeout_s: 30\n",
                                     "calibration:\n  points_file: " + dir.file("cal.csv") + "\n");
  }
  std::vector<std::string> session_args(const std::string& sessions, int domain,
                                        const std::string& timeout_s) const {
    return {"session",
            "--protocol",
            dir.file("one.yaml"),
            "--participant",
            "P01",
            "--stature",
            "1.75",
            "--sessions",
            sessions,
            "--domain",
            std::to_string(domain),
            "--sim",
            "--require-logger",
            "--connect-timeout",
            timeout_s};
  }
};
}  // namespace

TEST(SessionLogger, RequireLoggerWaitsForTheLoggerWhichThenRecordsTheFirstCommand) {
  SessionFiles setup;
  auto& dir = setup.dir;
  const int domain = ceac::test::test_domain(72);
  ceac::test::SessionRig rig(dir, domain, "test-session-logger");
  ASSERT_TRUE(rig.ready()) << rig.task.log();

  // No logger on the domain: refused after the timeout, with the logger named; nothing sent.
  {
    ceac::test::Process session(ceac::test::bin("ceac"),
                                setup.session_args(dir.file("unrecorded"), domain, "2"),
                                dir.file("refused.log"));
    EXPECT_EQ(session.wait(20s), 1) << session.log();
    EXPECT_NE(session.log().find("--require-logger: no ceac-logger found on DDS domain"),
              std::string::npos)
        << session.log();
    EXPECT_EQ(rig.events.count(K::kSessionStart), 0u);
  }

  // A reader of the commands that can never match (it requests a deadline the session's writer
  // does not offer) delays the start by 3 s at most, with a warning; it does not block it.
  ceac::dds::Participant other(ceac::test::participant_options("incompatible-reader", domain));
  ceac::dds::EndpointOptions too_strict;
  too_strict.deadline_s = 0.1;
  ceac::dds::Reader<ceac::dds::TaskCommandTopic> unmatched(
      other, [](const ceac::msg::TaskCommand&, const ceac::dds::fdds::SampleInfo&) {}, too_strict);
  // The session's commands as this process sees them: how many the logger must have.
  std::atomic<uint64_t> commands_sent{0};
  ceac::dds::Reader<ceac::dds::TaskCommandTopic> command_count(
      other,
      [&](const ceac::msg::TaskCommand&, const ceac::dds::fdds::SampleInfo&) { ++commands_sent; });

  // The session first, the logger 1 s later: the session waits for it.
  const std::string sessions = dir.file("sessions");
  ceac::test::Process session(ceac::test::bin("ceac"), setup.session_args(sessions, domain, "30"),
                              dir.file("session.log"));
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return session.log().find("waiting for ceac-logger") != std::string::npos; }, 15s))
      << session.log();
  // The subject of the test, not a synchronisation: 1 s without a logger, nothing starts.
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(rig.events.count(K::kSessionStart), 0u) << "the session started without its logger";
  ASSERT_TRUE(session.running()) << session.log();

  const std::string session_dir = sessions + "/P01-one";
  ceac::test::Process logger(ceac::test::bin("ceac-logger"),
                             {"--session-dir", session_dir, "--domain", std::to_string(domain)},
                             dir.file("logger.log"));
  ASSERT_EQ(session.wait(90s), 0) << session.log() << logger.log();
  EXPECT_EQ(rig.events.count(K::kTrialEnd), 2u);
  EXPECT_EQ(session.log().find("not being recorded"), std::string::npos) << session.log();
  EXPECT_NE(session.log().find("matched (incompatible QoS?); starting anyway"), std::string::npos)
      << session.log();
  EXPECT_EQ(unmatched.counters().received.load(), 0u);
  // The last commands committed by the logger (the store is read while it writes: WAL).
  uint64_t recorded = 0;
  EXPECT_TRUE(ceac::test::eventually(
      [&] {
        try {
          recorded = rec::StoreReader(session_dir + "/recording.db")
                         .count(ceac::dds::TaskCommandTopic::name);
        } catch (const rec::StoreError&) {
          recorded = 0;
        }
        return commands_sent.load() > 0 && recorded >= commands_sent.load();
      },
      10s))
      << recorded << " of " << commands_sent.load() << " commands recorded";
  logger.kill(SIGINT);
  ASSERT_EQ(logger.wait(10s), 0) << logger.log();

  // The session's command writer in the store: sequence numbers 1..N, no gap.
  rec::StoreReader store(session_dir + "/recording.db");
  std::map<std::string, std::vector<int64_t>> seqs;  // writer -> seq
  size_t session_events = 0;
  store.for_each({}, [&](const rec::TopicRow& t, const rec::Record& r) {
    if (t.name == ceac::dds::TaskCommandTopic::name) seqs[r.writer_guid].push_back(r.seq);
    if (t.name == ceac::dds::SessionEventTopic::name) ++session_events;
    return true;
  });
  ASSERT_EQ(seqs.size(), 1u) << "one writer of task commands: the session";
  auto& s = seqs.begin()->second;
  std::sort(s.begin(), s.end());
  EXPECT_EQ(s.front(), 1) << "the session's first command is missing from the recording";
  EXPECT_EQ(s.back(), static_cast<int64_t>(s.size())) << "a gap";
  EXPECT_GE(s.size(), 4u);  // load + start for each of the two trials, at least
  EXPECT_GT(session_events, 0u);

  // The export says what the participant saw: ceac-task's display and the calibration it
  // applied (from its heartbeats), and the procedure's record found in the session folder.
  const ceac::tasks::Calibration fit = ceac::tasks::fit_calibration(setup.calibration);
  ASSERT_GT(fit.rms_residual_m, 1e-5);  // a residual to carry, not a zero
  ceac::tasks::write_calibration_record(session_dir, setup.calibration, {});
  const auto exported = ceac::test::run(ceac::test::bin("ceac") + " export " + session_dir);
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  const auto meta = nlohmann::json::parse(ceac::test::read_file(session_dir + "/export.json"));
  const auto& display = meta["display"];
  ASSERT_TRUE(display.is_object()) << meta["display_absent_reason"];
  EXPECT_EQ(display["width_px"], 320);
  EXPECT_EQ(display["height_px"], 240);
  EXPECT_DOUBLE_EQ(display["px_per_m"].get<double>(), 500.0);
  EXPECT_EQ(display["headless"], true);
  const auto& cal = meta["screen_calibration"];
  ASSERT_TRUE(cal.is_object()) << meta["screen_calibration_absent_reason"];
  EXPECT_TRUE(meta["screen_calibration_absent_reason"].is_null());
  EXPECT_EQ(cal["applied_by_task_server"], true);
  EXPECT_EQ(cal["accepted"], true);
  EXPECT_EQ(cal["points"], 6);
  EXPECT_NEAR(cal["rms_residual_m"].get<double>(), fit.rms_residual_m, 1e-9);  // sent in nm
  EXPECT_NEAR(cal["max_residual_m"].get<double>(), fit.max_residual_m, 1e-9);
  EXPECT_EQ(cal["session_record"]["points_file"], ceac::tasks::kCalibrationPointsFile);
  EXPECT_NEAR(cal["session_record"]["rms_residual_m"].get<double>(), fit.rms_residual_m, 1e-6);
  const auto dictionary =
      nlohmann::json::parse(ceac::test::read_file(session_dir + "/data_dictionary.json"));
  std::set<std::string> described;
  for (const auto& f : dictionary["files"])
    if (f["file"] == "export.json")
      for (const auto& c : f["columns"]) described.insert(c["name"].get<std::string>());
  for (const auto& [key, value] : cal.items())
    EXPECT_TRUE(described.count("screen_calibration." + key)) << key;
}
