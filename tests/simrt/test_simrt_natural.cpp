// The simulated participant with the natural arm over DDS: ceac-tracker, ceac-task --headless and
// ceac-sim --arm natural (no controller). A reaching round of the paper's nine targets finishes.
#include "contracts/contracts.hpp"
#include "simrt_fixture.hpp"

namespace msg = ceac::msg;
namespace contracts = ceac::contracts;
using A = contracts::TaskAction;
using E = contracts::TaskEvent;
namespace cdds = ceac::dds;
using namespace std::chrono_literals;
using ceac::test::Recorder;
using ceac::test::StackTest;

TEST_F(StackTest, NaturalArmReachingRoundOfNineTargetsFinishes) {
  cdds::Participant participant(options());
  cdds::Writer<cdds::TaskCommandTopic> commands(participant);
  Recorder<cdds::TaskStateTopic> states(participant);
  Recorder<cdds::MocapFrameTopic> frames(participant);
  Recorder<cdds::HeartbeatTopic> beats(participant);

  start_stack("natural", /*dwell_s=*/1.0);  // a shorter countdown keeps the round under 60 s
  ASSERT_TRUE(
      ceac::test::eventually([&] { return commands.matched() >= 2 && frames.matched() > 0; }, 20s))
      << logs();

  msg::TaskCommand load;
  load.request_id(1);
  load.action(contracts::to_string(A::kLoad));
  load.trial_id("natural-reaching-1");
  load.task("reaching");
  load.path("reaching_main");  // resolved by name in both ceac-task and ceac-sim
  commands.write(load);
  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        return states.any(
            [](const msg::TaskState& s) { return contracts::is(s.event(), E::kLoaded); });
      },
      5s))
      << logs();
  // The participant took the trial and placed itself at its start (ceac-sim's heartbeat).
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return ceac::test::sim_counter_reached(beats, "trials_loaded", 1); }, 5s))
      << logs();
  msg::TaskCommand start = load;
  start.request_id(2);
  start.action(contracts::to_string(A::kStart));
  commands.write(start);

  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        return states.any(
            [](const msg::TaskState& s) { return contracts::is(s.event(), E::kFinished); });
      },
      50s))
      << "the reaching round did not finish\n"
      << logs();
  int acquired = 0;
  double completion_s = 0;
  std::vector<int> cued;
  for (const auto& e : states.all()) {
    if (contracts::is(e.sample.event(), E::kTargetAcquired)) ++acquired;
    if (contracts::is(e.sample.event(), E::kFinished)) completion_s = e.sample.elapsed_s();
    const int t = static_cast<int>(e.sample.active_target());
    if (t > 0 && (cued.empty() || cued.back() != t)) cued.push_back(t);
  }
  EXPECT_EQ(acquired, 9);
  EXPECT_EQ(cued, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  // 9 x (transport + 1 s countdown): well above 9 s, well below the timeout.
  EXPECT_GT(completion_s, 10.0);
  EXPECT_LT(completion_s, 45.0);
  // Targets up to 20 cm above the screen: the pen left the surface.
  double max_z = 0;
  for (const auto& e : frames.all()) max_z = std::max(max_z, e.sample.pen_m()[2]);
  EXPECT_GT(max_z, 0.15);
  std::printf("reaching round: %d targets, completion %.2f s, max pen height %.3f m\n", acquired,
              completion_s, max_z);
}

// Flags given are flags used (found probing): --seed -1, --tracker-port -1 and --stature -3 were
// taken as "not given" and replaced by the config's values with exit 0. Refused at start-up,
// before DDS (--domain 232 is never reached).
TEST(SimCli, BadFlagValuesAreRefusedNotIgnored) {
  for (const char* bad :
       {"--seed -1", "--tracker-port -1", "--tracker-port 0", "--stature -3", "--stature 0"}) {
    const auto r = ceac::test::run(ceac::test::bin("ceac-sim") + " --config " +
                                   ceac::test::source("services/sim/sim.yaml") + " " + bad +
                                   " --domain 232 --duration 0.2");
    EXPECT_NE(r.exit_code, 0) << bad << ": " << r.output;
    const std::string flag = std::string(bad).substr(2, std::string(bad).find(' ') - 2);
    EXPECT_NE(r.output.find(flag == "stature" ? "stature_m = " : flag), std::string::npos)
        << bad << ": " << r.output;
  }
}
