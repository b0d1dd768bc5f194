// A trunk-input dropout in the middle of a recorded prosthesis trial, with the real processes
// (sim_stack.hpp): ceac-tracker is frozen (SIGSTOP) while the participant keeps drawing, so the
// controller's input goes stale; then it resumes (SIGCONT) with its socket full of old
// datagrams. Asserts, on the recording as exported and on `ceac whatif`:
// - the controller said so: its input_stale counter rose;
// - every exported row of the dropout (controller_input_fresh 0) carries no elbow command, and
//   the recorded elbow stood still through it and did not jump when the input came back;
// - `ceac whatif` with the recorded law found the same dropout (dropout_rows is the export's
//   count of 0 rows) and, modelling it, gives back the recorded elbow.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "dds_support.hpp"
#include "sim_stack.hpp"
#include "support.hpp"

namespace ceac::test {
namespace {

namespace cdds = ceac::dds;
using namespace std::chrono_literals;

/// The trial ids that have started, from the session events on DDS.
class TrialStarts {
 public:
  explicit TrialStarts(cdds::Participant& p)
      : reader_(p, [this](const msg::SessionEvent& e, const cdds::fdds::SampleInfo&) {
          if (!contracts::is(e.kind(), contracts::SessionEventKind::kTrialStart)) return;
          std::lock_guard<std::mutex> lock(mutex_);
          started_.push_back(e.trial_id());
        }) {}
  bool started(const std::string& trial_id) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::find(started_.begin(), started_.end(), trial_id) != started_.end();
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> started_;
  cdds::Reader<cdds::SessionEventTopic> reader_;
};

TEST(DropoutSession, AStaleTrunkInputStopsTheElbowAndTheWhatIfSeesIt) {
  TempDir dir;
  const int domain = test_domain(81);
  const std::string sessions = dir.file("sessions");
  const std::string session_dir = sessions + "/drop01-dropout";
  const std::string trial = "prosthesis-drawing-small-MEDIUM-1";
  // The prosthesis trial first (small path, MEDIUM: ~12 s), so the dropout falls mid-trial; the
  // protocol needs both arms, the natural one follows.
  write_file(dir.file("protocol.yaml"), two_trial_protocol("dropout", "prosthesis", "MEDIUM", 120));
  write_file(dir.file("task.yaml"), kSmallHeadlessTask);

  cdds::Participant participant(participant_options("test-dropout", domain));
  Heartbeats heartbeats(participant);
  TrialStarts starts(participant);

  SimStack stack(dir, domain);
  stack.start_logger(session_dir);
  ASSERT_TRUE(eventually([&] { return heartbeats.latest("ceac-logger").has_value(); }, 15s))
      << stack.logs();
  stack.start_services(dir.file("task.yaml"));
  ASSERT_TRUE(eventually(
      [&] {
        return heartbeats.latest("ceac-controller").has_value() &&
               heartbeats.latest("ceac-tracker").has_value();
      },
      20s))
      << stack.logs();

  Process session(bin("ceac"),
                  {"session", "--protocol", dir.file("protocol.yaml"), "--participant", "drop01",
                   "--stature", "1.80", "--sim", "--require-logger", "--sessions", sessions,
                   "--domain", stack.domain(), "--connect-timeout", "30"},
                  dir.file("session.log"));
  ASSERT_TRUE(eventually([&] { return starts.started(trial); }, 60s)) << stack.logs();
  // Into the trial, the elbow in use: then the tracker freezes.
  ASSERT_TRUE(eventually(
      [&] {
        const uint64_t n = heartbeats.counter("ceac-controller", "iterations");
        return n != UINT64_MAX && n > 0;
      },
      5s));
  std::this_thread::sleep_for(3s);  // the stimulus' timing, not a synchronisation
  ASSERT_TRUE(session.running()) << stack.logs();
  const uint64_t stale_before = heartbeats.counter("ceac-controller", "input_stale");
  ASSERT_NE(stale_before, UINT64_MAX);
  stack.tracker().kill(SIGSTOP);
  // The controller notices, and the dropout lasts a while after that.
  const bool noticed = eventually(
      [&] {
        const uint64_t n = heartbeats.counter("ceac-controller", "input_stale");
        return n != UINT64_MAX && n > stale_before;
      },
      5s);
  if (noticed) std::this_thread::sleep_for(800ms);  // the dropout's length, a stimulus
  stack.tracker().kill(SIGCONT);
  ASSERT_TRUE(noticed) << "the controller did not count the stale input\n" << stack.logs();

  EXPECT_EQ(session.wait(120s), 0) << stack.logs();
  stack.stop_services();
  stack.logger().kill(SIGINT);
  ASSERT_EQ(stack.logger().wait(10s), 0) << stack.logs();

  const auto exported = run(bin("ceac") + " export " + session_dir);
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  const auto rows = read_csv(session_dir + "/trials/" + trial + ".csv");
  ASSERT_GT(rows.size(), 600u);  // > 10 s at 60 Hz
  // The longest run of rows without fresh input, and every such row's command.
  size_t stale_rows = 0, longest_begin = 0, longest = 0;
  for (size_t i = 0; i < rows.size();) {
    if (rows[i].at("controller_input_fresh") != "0") {
      ++i;
      continue;
    }
    size_t j = i;
    for (; j < rows.size() && rows[j].at("controller_input_fresh") == "0"; ++j) {
      ++stale_rows;
      EXPECT_EQ(std::stod(rows[j].at("omega_deg_s")), 0.0)
          << "elbow commanded without fresh input at t = " << rows[j].at("t");
    }
    if (j - i > longest) longest = j - i, longest_begin = i;
    i = j;
  }
  ASSERT_GT(longest, 0u) << "the export shows no dropout";
  const double begin_s = std::stod(rows[longest_begin].at("t"));
  const double end_s = std::stod(rows[longest_begin + longest - 1].at("t"));
  EXPECT_GE(end_s - begin_s, 0.5) << "the dropout was held 0.8 s after the controller noticed";
  EXPECT_LE(end_s - begin_s, 6.0);
  // The elbow stood still: after the first 0.1 s (a frame's E-TWO motion in flight), the mean
  // of its first and of its last 15 rows differ by less than 0.6 deg. (Rows are motion capture,
  // 0.3 deg of noise each: a mean of 15 is good to 0.08 deg; the elbow in use moves tens of
  // degrees a second.)
  std::vector<double> held;
  for (size_t k = longest_begin; k < longest_begin + longest; ++k)
    if (std::stod(rows[k].at("t")) >= begin_s + 0.1)
      held.push_back(std::stod(rows[k].at("elbow_deg")));
  ASSERT_GE(held.size(), 30u);
  auto mean = [](auto first, auto last) {
    double sum = 0;
    for (auto it = first; it != last; ++it) sum += *it;
    return sum / static_cast<double>(last - first);
  };
  const double drift = mean(held.end() - 15, held.end()) - mean(held.begin(), held.begin() + 15);
  EXPECT_LT(std::fabs(drift), 0.6)
      << "the elbow moved during the dropout (t " << begin_s << ".." << end_s << " s)";
  // ... and did not jump when the input came back (a burst of old datagrams, a re-seeded law):
  // frame to frame under 3 deg, the E-TWO's ~50 deg/s at 60 Hz with margin.
  for (size_t k = longest_begin + longest; k < std::min(rows.size(), longest_begin + longest + 60);
       ++k)
    ASSERT_LT(
        std::fabs(std::stod(rows[k].at("elbow_deg")) - std::stod(rows[k - 1].at("elbow_deg"))), 3.0)
        << "elbow jump after the dropout at t = " << rows[k].at("t");

  // The what-if with the recorded law reads the dropout from the export and models it.
  const auto whatif = run(bin("ceac") + " whatif " + session_dir +
                          " --controller ceac --no-figures --output " + dir.file("whatif"));
  ASSERT_EQ(whatif.exit_code, 0) << whatif.output;
  const auto table = read_csv(dir.file("whatif/whatif.csv"));
  ASSERT_EQ(table.size(), 2u);
  ASSERT_EQ(table[0].at("trial_id"), trial);
  EXPECT_EQ(table[0].at("dropout_model"), "recorded");
  EXPECT_EQ(std::stoul(table[0].at("dropout_rows")), stale_rows);
  EXPECT_GE(std::stod(table[0].at("dropout_s")), end_s - begin_s);
  const double rms = std::stod(table[0].at("rms_difference_deg"));
  std::printf("dropout %.2f s (%zu rows), elbow drift %.2f deg, whatif rms %.2f deg\n",
              end_s - begin_s, stale_rows, drift, rms);
  EXPECT_LT(rms, 3.0);
}

}  // namespace
}  // namespace ceac::test
