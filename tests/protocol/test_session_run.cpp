// `ceac session --sim` as a real process against the real `ceac-task --headless`, with a fake
// participant in this process drawing the loaded path and touching the cued targets. Checks the
// session events of every trial, progress.json, resume after SIGINT and after SIGKILL (no trial
// done twice), and the refusal of a malformed protocol.
#include <gtest/gtest.h>

#include "session_fakes.hpp"
#include "support.hpp"

using namespace std::chrono_literals;
using K = ceac::contracts::SessionEventKind;
using ceac::test::Events;
using nlohmann::json;

TEST(SessionRun, RunsEveryTrialAndResumesAfterInterrupts) {
  ceac::test::TempDir dir;
  ceac::test::write_file(dir.file("three.csv"),
                         "target,x,y,depth_m\n1,0.0,0.0,0.0\n2,0.1,0.0,0.05\n3,-0.1,0.05,0.0\n");
  ceac::test::write_square_session(
      dir, "tiny", "[FAST, SLOW]", 2,
      "reaching:\n  recorded: {layout: three.csv, rounds: 1}\ntrial_timeout_s: 30\n",
      "reaching:\n  dwell_s: 0.2\n");

  const int domain = ceac::test::test_domain(70);
  ceac::test::SessionRig rig(dir, domain, "test-session");
  ASSERT_TRUE(rig.ready()) << rig.task.log();
  Events& events = rig.events;

  const std::vector<std::string> args{"session",
                                      "--protocol",
                                      dir.file("tiny.yaml"),
                                      "--participant",
                                      "P01",
                                      "--stature",
                                      "1.75",
                                      "--sessions",
                                      dir.file("sessions"),
                                      "--domain",
                                      std::to_string(domain),
                                      "--sim",
                                      "--trial-timeout",
                                      "20"};
  const std::vector<std::string> order{
      "prosthesis-drawing-small-FAST-1", "prosthesis-drawing-small-FAST-2",
      "prosthesis-drawing-small-SLOW-1", "prosthesis-drawing-small-SLOW-2",
      "prosthesis-reaching-1",           "natural-drawing-small-FAST-1",
      "natural-drawing-small-FAST-2",    "natural-drawing-small-SLOW-1",
      "natural-drawing-small-SLOW-2",    "natural-reaching-1"};
  const std::string progress_file = dir.file("sessions/P01-tiny/progress.json");
  auto done_in_progress = [&] {
    const json p = json::parse(ceac::test::read_file(progress_file));
    size_t n = 0;
    for (const auto& id : order) n += p["trials"][id]["status"] == "done";
    return n;
  };

  // Run 1: SIGINT after two trials: a clean stop, exit 130.
  {
    ceac::test::Process session(ceac::test::bin("ceac"), args, dir.file("session1.log"));
    ASSERT_TRUE(ceac::test::eventually([&] { return events.count(K::kTrialEnd) >= 2; }, 40s))
        << ceac::test::read_file(dir.file("session1.log"));
    session.kill(SIGINT);
    EXPECT_EQ(session.wait(10s), 130) << ceac::test::read_file(dir.file("session1.log"));
    // No logger on the domain: the session says it is not recorded.
    EXPECT_NE(ceac::test::read_file(dir.file("session1.log")).find("not being recorded"),
              std::string::npos);
  }
  const size_t after1 = events.count(K::kTrialEnd);
  EXPECT_EQ(done_in_progress(), after1);
  // Run 2: SIGKILL after one more trial (no chance to clean up).
  {
    ceac::test::Process session(ceac::test::bin("ceac"), args, dir.file("session2.log"));
    ASSERT_TRUE(
        ceac::test::eventually([&] { return events.count(K::kTrialEnd) >= after1 + 1; }, 40s))
        << ceac::test::read_file(dir.file("session2.log"));
    session.kill(SIGKILL);
    session.wait(5s);
  }
  const size_t after2 = events.count(K::kTrialEnd);
  EXPECT_EQ(done_in_progress(), after2);
  const size_t events_before_3 = events.all().size();
  // Run 3: to the end.
  {
    ceac::test::Process session(ceac::test::bin("ceac"), args, dir.file("session3.log"));
    EXPECT_EQ(session.wait(90s), 0) << ceac::test::read_file(dir.file("session3.log"));
  }
  ASSERT_TRUE(ceac::test::eventually([&] { return events.count(K::kSessionEnd) >= 2; }, 5s));

  const auto all = events.all();
  std::map<std::string, int> ends, starts;
  for (const auto& e : all) {
    if (e.kind == K::kTrialEnd) ++ends[e.trial_id];
    if (e.kind == K::kTrialStart) ++starts[e.trial_id];
  }
  for (const auto& id : order) {
    EXPECT_EQ(ends[id], 1) << id << " must be done exactly once";
    EXPECT_GE(starts[id], 1) << id;
  }
  EXPECT_EQ(ends.size(), order.size());
  // Run 3 resumed at the first unfinished trial, in protocol order.
  std::vector<std::string> run3_starts;
  for (size_t i = events_before_3; i < all.size(); ++i)
    if (all[i].kind == K::kTrialStart) run3_starts.push_back(all[i].trial_id);
  EXPECT_EQ(run3_starts,
            std::vector<std::string>(order.begin() + static_cast<long>(after2), order.end()));
  for (size_t i = events_before_3; i < all.size(); ++i)
    if (all[i].kind == K::kSessionStart) {
      EXPECT_TRUE(all[i].detail["resumed"].get<bool>());
      EXPECT_EQ(all[i].detail["next_trial"], order[after2]);
    }
  EXPECT_EQ(all.back().kind, K::kSessionEnd);
  EXPECT_EQ(all.back().detail["status"], "complete");

  // The contract's detail keys.
  for (const auto& e : all) {
    if (e.kind != K::kTrialEnd || e.trial_id != "natural-drawing-small-SLOW-2") continue;
    EXPECT_EQ(e.detail["participant"], "P01");
    EXPECT_EQ(e.detail["arm"], "natural");
    EXPECT_EQ(e.detail["task"], "drawing");
    EXPECT_EQ(e.detail["block"], "drawing");
    EXPECT_EQ(e.detail["size"], "small");
    EXPECT_EQ(e.detail["speed"], "SLOW");
    EXPECT_EQ(e.detail["repetition"], 2);
    EXPECT_EQ(e.detail["path"], "square.csv");
    EXPECT_GE(e.detail["attempt"].get<int>(), 1);
    EXPECT_EQ(e.detail["result"], "finished");
    // 0.4 m at 2 mm per 60 Hz frame: ~3.3 s of sample time.
    EXPECT_GT(e.detail["completion_time_s"].get<double>(), 2.5);
    EXPECT_LT(e.detail["completion_time_s"].get<double>(), 4.5);
  }
  const json progress = json::parse(ceac::test::read_file(progress_file));
  for (const auto& id : order) EXPECT_EQ(progress["trials"][id]["status"], "done") << id;
  EXPECT_EQ(progress["done"], order.size());
  EXPECT_TRUE(progress["next"].is_null());
  const json meta = json::parse(ceac::test::read_file(dir.file("sessions/P01-tiny/session.json")));
  EXPECT_EQ(meta["resumes"], 2);
  EXPECT_EQ(meta["arm_order"], (json{"prosthesis", "natural"}));

  // A finished session run again does nothing and succeeds: no trial is loaded or started.
  const size_t loads_before = events.count(K::kTrialLoad),
               starts_before = events.count(K::kTrialStart);
  const auto again =
      ceac::test::run(ceac::test::bin("ceac") + " session --protocol " + dir.file("tiny.yaml") +
                      " --participant P01 --stature 1.75 --sessions " + dir.file("sessions") +
                      " --domain " + std::to_string(domain) + " --sim");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(events.count(K::kTrialLoad), loads_before) << again.output;
  EXPECT_EQ(events.count(K::kTrialStart), starts_before) << again.output;
  EXPECT_EQ(json::parse(ceac::test::read_file(progress_file))["done"], order.size());
}

TEST(SessionRun, MalformedProtocolIsRefused) {
  ceac::test::TempDir dir;
  ceac::test::write_file(dir.file("bad.yaml"),
                         "name: bad\ndrawing:\n  sizes:\n    - {size: small, path: "
                         "experiment/paths/experimental_small.csv}\n  speeds: [FAST, QUICK]\n");
  const auto r =
      ceac::test::run(ceac::test::bin("ceac") + " session --protocol " + dir.file("bad.yaml") +
                      " --participant P01 --stature 1.7 --sessions " + dir.file("s") +
                      " --sim --connect-timeout 1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("key 'drawing.speeds[1]'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'QUICK'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("must be one of: SLOW, MEDIUM, FAST"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("s"))) << "no session created for a bad protocol";
}
