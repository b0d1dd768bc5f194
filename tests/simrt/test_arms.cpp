// sim::ArmSwitcher without DDS: the arm a session event names, the switch once the participant is
// back at rest, the new arm handed the trial that arrived before its event, counters over both.
#include <gtest/gtest.h>

#include "sim/arms.hpp"
#include "sim/offline.hpp"

namespace sim = ceac::sim;
using P = ceac::tasks::Phase;
using E = ceac::contracts::TaskEvent;

namespace {

constexpr double kDt = 0.005;

class ArmSwitcherTest : public ::testing::Test {
 protected:
  ArmSwitcherTest() : arms_(config(), options(), loader(), /*prosthesis=*/false) {}
  static sim::ParticipantConfig config() {
    sim::ParticipantConfig c;
    c.seed = 3;
    return c;
  }
  static sim::LiveOptions options() {
    sim::LiveOptions o;
    o.return_s = 0.5;
    return o;
  }
  sim::TrialLoader loader() {
    return [this](const sim::TaskLoad& l) {
      ++loads_;
      if (l.path == "missing") throw std::runtime_error("missing.csv: cannot open");
      sim::LoadedTrial t;
      t.spec = sim::drawing_trial(sim::square_path(0.12), sim::Speed::kFast);
      return t;
    };
  }
  void steps(int n) {
    for (int i = 0; i < n; ++i) {
      arms_.update(kDt);
      arms_.step(kDt, {});
    }
  }
  /// A drawing trial through the task server: load command, loaded, started, running.
  void run_trial(const std::string& id) {
    arms_.on_command({id, "drawing", "square", "FAST"});
    arms_.on_state({id, P::kLoaded, 0, E::kLoaded});
    arms_.on_state({id, P::kWaiting, 0, E::kStarted});
    for (int i = 0; i < 400 && arms_.live().phase() != sim::LivePhase::kPerforming; ++i) steps(1);
  }

  int loads_ = 0;
  sim::ArmSwitcher arms_;
};

}  // namespace

TEST(ArmOfEvent, TrialLoadAndStartNameTheArmOtherEventsNone) {
  EXPECT_EQ(sim::arm_of_event("trial_load", R"({"arm":"prosthesis"})"), true);
  EXPECT_EQ(sim::arm_of_event("trial_start", R"({"arm":"natural"})"), false);
  EXPECT_EQ(sim::arm_of_event("trial_end", R"({"arm":"natural"})"), std::nullopt);
  EXPECT_EQ(sim::arm_of_event("trial_load", R"({"arm":"left"})"), std::nullopt);
  EXPECT_EQ(sim::arm_of_event("trial_load", R"({"arm":3})"), std::nullopt);
  EXPECT_EQ(sim::arm_of_event("trial_load", "not json"), std::nullopt);
  EXPECT_EQ(sim::arm_of_event("trial_load", "[]"), std::nullopt);
}

TEST_F(ArmSwitcherTest, StartsWithTheConfiguredArmAndIgnoresARequestForIt) {
  EXPECT_FALSE(arms_.prosthesis());
  arms_.on_arm({"t1", false});
  EXPECT_FALSE(arms_.update(kDt));
  EXPECT_EQ(arms_.arm_switches(), 0u);
  EXPECT_EQ(arms_.detail(), "rest");
}

TEST_F(ArmSwitcherTest, SwitchesAtRestAndHandsTheNewArmTheTrialLoadedBeforeTheEvent) {
  // The load and its state reach the natural arm first (two topics, no order between them).
  arms_.on_command({"p1", "drawing", "square", "FAST"});
  arms_.on_state({"p1", P::kLoaded, 0, E::kLoaded});
  EXPECT_EQ(arms_.live().phase(), sim::LivePhase::kReady);
  arms_.on_arm({"p1", true});
  ASSERT_TRUE(arms_.update(kDt));
  EXPECT_TRUE(arms_.prosthesis());
  EXPECT_EQ(arms_.arm_switches(), 1u);
  EXPECT_EQ(arms_.switched_for(), "p1");
  // The prosthesis arm is placed for p1; the natural one was undone.
  EXPECT_EQ(arms_.live().phase(), sim::LivePhase::kReady);
  EXPECT_EQ(arms_.follower().current_trial(), "p1");
  EXPECT_EQ(arms_.live().participant().config().arm, sim::ArmCondition::kProsthesis);
  EXPECT_EQ(arms_.detail(), "ready p1");
  EXPECT_FALSE(arms_.update(kDt));  // once
}

TEST_F(ArmSwitcherTest, WaitsForTheReturnToRestBeforeSwitching) {
  run_trial("n1");
  ASSERT_EQ(arms_.live().phase(), sim::LivePhase::kPerforming);
  arms_.on_state({"n1", P::kFinished, 0, E::kFinished});
  ASSERT_EQ(arms_.live().phase(), sim::LivePhase::kReturning);
  arms_.on_arm({"p1", true});
  EXPECT_FALSE(arms_.update(kDt));  // still returning (0.5 s)
  EXPECT_FALSE(arms_.prosthesis());
  int n = 0;
  while (!arms_.update(kDt) && n < 1000) arms_.step(kDt, {}), ++n;
  EXPECT_TRUE(arms_.prosthesis());
  EXPECT_NEAR(n * kDt, 0.5, 0.02);
}

TEST_F(ArmSwitcherTest, ARequestBackToTheActiveArmCancelsAPendingSwitch) {
  run_trial("n1");
  arms_.on_state({"n1", P::kFinished, 0, E::kFinished});
  arms_.on_arm({"p1", true});
  arms_.on_arm({"n2", false});  // the session went on with the natural arm
  steps(200);
  EXPECT_FALSE(arms_.prosthesis());
  EXPECT_EQ(arms_.arm_switches(), 0u);
}

TEST_F(ArmSwitcherTest, EachArmKeepsItsModelAndCountersAreSummed) {
  run_trial("n1");
  arms_.on_state({"n1", P::kFinished, 0, E::kFinished});
  steps(150);
  arms_.on_arm({"p1", true});
  steps(1);
  ASSERT_TRUE(arms_.prosthesis());
  run_trial("p1");
  arms_.on_state({"p1", P::kFinished, 0, E::kFinished});
  steps(150);
  arms_.on_arm({"n2", false});
  steps(1);
  ASSERT_FALSE(arms_.prosthesis());
  const sim::FollowerCounters c = arms_.counters();
  EXPECT_EQ(c.commands, 2u);
  EXPECT_EQ(c.trials_started, 2u);
  EXPECT_EQ(c.trials_ended, 2u);
  EXPECT_EQ(arms_.arm_switches(), 2u);
  EXPECT_EQ(loads_, 2);
}

TEST_F(ArmSwitcherTest, LoadErrorsAreReportedOnce) {
  arms_.on_command({"d1", "drawing", "missing", "FAST"});
  arms_.on_state({"d1", P::kLoaded, 0, E::kLoaded});
  const auto errors = arms_.take_errors();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("missing.csv"), std::string::npos);
  EXPECT_TRUE(arms_.take_errors().empty());
  EXPECT_EQ(arms_.counters().load_errors, 1u);
}

TEST(TrialMemory, KeepsTheLatestOfTheLastSixteenTrials) {
  sim::TrialMemory m;
  for (int i = 0; i < 20; ++i) m.command({"t" + std::to_string(i), "drawing", "a", "FAST"});
  m.command({"t19", "drawing", "b", "SLOW"});
  m.state({"t19", P::kLoaded, 0, E::kLoaded});
  m.state({"", P::kIdle, 0, E::kNone});  // no trial: not remembered
  EXPECT_FALSE(m.load("t3"));
  ASSERT_TRUE(m.load("t4"));
  EXPECT_EQ(m.load("t19")->path, "b");
  EXPECT_EQ(m.state("t19")->phase, P::kLoaded);
  EXPECT_FALSE(m.state("t18"));
}
