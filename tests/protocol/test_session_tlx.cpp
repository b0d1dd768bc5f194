// Issue 20: the NASA-TLX in a scripted `ceac session`: the real process on a pseudo-terminal
// (as an operator runs it), against the real `ceac-task --headless` and the fake participant, with
// `workload: {tlx: true}`. After the prosthesis condition the six ratings are asked (a bad answer
// refused and asked again), stored in tlx.jsonl; the operator quits; the resume does not ask the
// prosthesis questionnaire again, asks the natural one, and a skip there is recorded as skipped.
// Then `ceac export` of the recorded session writes tlx.csv with those numbers, and `ceac report`
// the workload figure and its statistics.
#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <sstream>

#include "session_fakes.hpp"
#include "support.hpp"

using namespace std::chrono_literals;
using K = ceac::contracts::SessionEventKind;
using nlohmann::json;

namespace {

std::vector<json> tlx_lines(const std::string& file) {
  std::vector<json> out;
  std::istringstream in(ceac::test::read_file(file));
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(json::parse(line));
  return out;
}

}  // namespace

TEST(SessionTlx, AskedOnTheOperatorsTerminalStoredAndNotAskedAgainOnResume) {
  ceac::test::TempDir dir;
  ceac::test::write_square_session(dir, "tlx", "[FAST]", 1,
                                   "trial_timeout_s: 60\nworkload: {tlx: true}\n");
  const int domain = ceac::test::test_domain(200);
  ceac::test::SessionRig rig(dir, domain, "test-session-tlx");
  ASSERT_TRUE(rig.ready()) << rig.task.log();
  const std::string p1 = "prosthesis-drawing-small-FAST-1", n1 = "natural-drawing-small-FAST-1";
  const std::vector<std::string> args = {"session",
                                         "--protocol",
                                         dir.file("tlx.yaml"),
                                         "--participant",
                                         "P07",
                                         "--stature",
                                         "1.80",
                                         "--sessions",
                                         dir.file("sessions"),
                                         "--domain",
                                         std::to_string(domain),
                                         "--require-logger"};
  // The recording, for `ceac export` / `ceac report` at the end.
  const std::string session_dir = dir.file("sessions/P07-tlx");
  ceac::test::Process logger(ceac::test::bin("ceac-logger"),
                             {"--session-dir", session_dir, "--domain", std::to_string(domain)},
                             dir.file("logger.log"));
  const std::string tlx_file = session_dir + "/tlx.jsonl";
  auto ended = [&](const std::string& trial) {
    for (const auto& e : rig.events.all())
      if (e.kind == K::kTrialEnd && e.trial_id == trial) return true;
    return false;
  };
  // The fake participant draws only the path of a load it has seen, and a command written before
  // the session's writer has matched this process's readers never arrives (volatile; the session
  // waits only for the readers it has discovered by then). A reader of ours beside the fake's
  // says whether the load came; if not, the operator aborts ('a': the same trial is offered
  // again) and starts it once more, as the fake participant cannot perform it.
  std::atomic<int> loads_seen{0};
  ceac::dds::Reader<ceac::dds::TaskCommandTopic> commands(
      rig.participant(), [&](const ceac::msg::TaskCommand& c, const ceac::dds::fdds::SampleInfo&) {
        if (ceac::contracts::is(c.action(), ceac::contracts::TaskAction::kLoad)) ++loads_seen;
      });
  auto perform = [&](ceac::test::TerminalProcess& session, const std::string& trial, size_t at) {
    for (int attempt = 0; attempt < 3; ++attempt) {
      const int before = loads_seen;
      session.type("s");
      if (ceac::test::eventually([&] { return loads_seen > before; }, 5s)) break;
      session.type("a");
      at = session.wait_for_output("next: " + trial, 15s, at + 1);
      ASSERT_NE(at, std::string::npos) << session.output();
    }
    ASSERT_TRUE(ceac::test::eventually([&] { return ended(trial); }, 30s))
        << "loads seen " << loads_seen << "\n"
        << session.output() << rig.task.log();
  };
  {
    ceac::test::TerminalProcess session(ceac::test::bin("ceac"), args);
    size_t at = session.wait_for_output("next: " + p1, 20s);
    ASSERT_NE(at, std::string::npos) << session.output();
    perform(session, p1, at);
    if (HasFatalFailure()) return;
    // The questionnaire, answer by answer, each once its prompt is shown.
    auto answer = [&](const std::string& prompt, const std::string& line) {
      at = session.wait_for_output(prompt, 15s, at);
      ASSERT_NE(at, std::string::npos) << "no '" << prompt << "':\n" << session.output();
      at += prompt.size();
      session.type(line + "\n");
    };
    ASSERT_NE(session.wait_for_output("NASA-TLX after the prosthesis", 15s), std::string::npos)
        << session.output();
    answer("Mental demand", "50");
    auto refused = [&](const std::string& text) {
      at = session.wait_for_output(text, 15s, at);
      ASSERT_NE(at, std::string::npos) << "no '" << text << "':\n" << session.output();
    };
    answer("Physical demand", "abc");
    refused("'abc' refused: physical needs a multiple of 5 between 0 and 100");
    answer("Physical demand", "");  // an empty line is refused too
    refused("'' refused: physical");
    answer("Physical demand", "20");
    answer("Temporal demand", "35");
    answer("Performance", "80");
    answer("Effort", "60");
    answer("Frustration", "10");
    // Then the natural condition is offered; the operator quits there.
    at = session.wait_for_output("next: " + n1, 15s, at);
    ASSERT_NE(at, std::string::npos) << session.output();
    session.type("q");
    // 60 s: on a loaded machine leaving the DDS domain took over 15 s after the quit was printed.
    EXPECT_EQ(session.wait(60s), 3) << session.output();
  }
  auto lines = tlx_lines(tlx_file);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["participant"], "P07");
  EXPECT_EQ(lines[0]["arm"], "prosthesis");
  EXPECT_EQ(lines[0]["status"], "rated");
  EXPECT_EQ(lines[0]["rating"],
            json::parse(R"({"mental":50,"physical":20,"temporal":35,"performance":80,)"
                        R"("effort":60,"frustration":10})"));
  EXPECT_DOUBLE_EQ(lines[0]["raw_score"].get<double>(), 255.0 / 6);

  {
    ceac::test::TerminalProcess session(ceac::test::bin("ceac"), args);
    size_t at = session.wait_for_output("next: " + n1, 20s);
    ASSERT_NE(at, std::string::npos) << session.output();
    perform(session, n1, at);
    if (HasFatalFailure()) return;
    at = session.wait_for_output("NASA-TLX after the natural", 15s, at);
    ASSERT_NE(at, std::string::npos) << session.output();
    ASSERT_NE(session.wait_for_output("Mental demand", 15s, at), std::string::npos);
    session.type("skip\n");
    ASSERT_NE(session.wait_for_output("reason: ", 15s, at), std::string::npos) << session.output();
    session.type("participant had to leave\n");
    EXPECT_EQ(session.wait(60s), 0) << session.output();  // as above: leaving DDS under load
    const std::string out = session.output();
    EXPECT_EQ(out.find("NASA-TLX after the prosthesis"), std::string::npos)
        << "asked again on the resume:\n"
        << out;
    EXPECT_NE(out.find("NASA-TLX of the prosthesis condition: rated"), std::string::npos) << out;
  }
  lines = tlx_lines(tlx_file);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1]["arm"], "natural");
  EXPECT_EQ(lines[1]["status"], "skipped");
  EXPECT_EQ(lines[1]["reason"], "participant had to leave");
  EXPECT_FALSE(lines[1].contains("raw_score"));

  // The export: tlx.csv, one row per condition, the numbers typed above.
  logger.kill(SIGINT);
  ASSERT_EQ(logger.wait(15s), 0) << logger.log();
  ceac::test::Process exporter(ceac::test::bin("ceac"), {"export", session_dir},
                               dir.file("export.log"));
  ASSERT_EQ(exporter.wait(60s), 0) << exporter.log();
  std::istringstream csv(ceac::test::read_file(session_dir + "/tlx.csv"));
  std::vector<std::string> rows;
  for (std::string l; std::getline(csv, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 3u) << ceac::test::read_file(session_dir + "/tlx.csv");
  const std::string time = lines[0]["time_utc"];
  EXPECT_EQ(rows[1], "P07,prosthesis,rated," + time + ",50,20,35,80,60,10,,,,,,,42.5000,,");
  EXPECT_EQ(rows[2].rfind("P07,natural,skipped,", 0), 0u) << rows[2];
  EXPECT_EQ(rows[2].substr(rows[2].size() - 26), ",,participant had to leave") << rows[2];

  // The report: the workload figure in both formats, and the statistics (n/a: one rating).
  ceac::test::Process report(
      ceac::test::bin("ceac"),
      {"report", session_dir, "--out", dir.file("report"), "--format", "png,svg"},
      dir.file("report.log"));
  const int rc = report.wait(90s);
  // 3: a trial of the fast fake drawing may not pass the analysis; the workload does not depend
  // on it.
  EXPECT_TRUE(rc == 0 || rc == 3) << rc << report.log();
  EXPECT_TRUE(std::filesystem::exists(dir.file("report/figures/workload_tlx.png"))) << report.log();
  EXPECT_TRUE(std::filesystem::exists(dir.file("report/figures/workload_tlx.svg")));
  const json stats = json::parse(ceac::test::read_file(dir.file("report/stats.json")));
  const json& raw = stats["workload_tlx"]["measures"]["raw_score"];
  EXPECT_EQ(raw["prosthesis"]["n"], 1) << stats.dump(2);
  EXPECT_DOUBLE_EQ(raw["prosthesis"]["mean"].get<double>(), 42.5);
  EXPECT_EQ(raw["natural"]["n"], 0);
  EXPECT_EQ(raw["stars"], "n/a");
  EXPECT_EQ(stats["workload_tlx"]["not_rated"]["skipped"], 1);
}
