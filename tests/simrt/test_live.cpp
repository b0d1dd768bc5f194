// The real-time participant without DDS: the same model as offline, the task-following logic,
// the return to rest and the prosthesis elbow convention.
#include <gtest/gtest.h>

#include "sim/live.hpp"
#include "sim/offline.hpp"

namespace sim = ceac::sim;

namespace {
sim::ParticipantConfig config(sim::ArmCondition arm, uint64_t seed = 3) {
  sim::ParticipantConfig c;
  c.arm = arm;
  c.seed = seed;
  return c;
}
sim::TrialSpec square() { return sim::drawing_trial(sim::square_path(0.12), sim::Speed::kFast); }
}  // namespace

TEST(LiveSim, PerformsWithTheSameModelAsOffline) {
  // Same seed, same inputs: the live participant's trial is the offline participant's, step for
  // step (the model code is shared; only the inputs' timing differs over DDS).
  sim::LiveParticipant live(config(sim::ArmCondition::kNatural));
  sim::SimulatedParticipant offline(config(sim::ArmCondition::kNatural));
  for (int i = 0; i < 50; ++i) live.step(0.005, {});  // resting before the trial changes nothing
  live.load(square());
  live.start();
  offline.start_trial(square());
  for (int i = 0; i < 600; ++i) {
    const sim::LiveOutput a = live.step(0.005, {});
    const sim::StepOutput b = offline.step(0.005, {});
    ASSERT_EQ(a.phase, sim::LivePhase::kPerforming);
    ASSERT_EQ(a.q_deg, b.q_deg) << "step " << i;
    ASSERT_EQ(a.pen_m, b.pen_m) << "step " << i;
  }
}

TEST(LiveSim, ReturnsToRestAfterTheTrialAndAppliesTheNextLoadThere) {
  sim::LiveOptions o;
  o.return_s = 0.5;
  sim::LiveParticipant live(config(sim::ArmCondition::kNatural), o);
  live.load(square());
  EXPECT_EQ(live.phase(), sim::LivePhase::kReady);
  live.start();
  sim::LiveOutput out;
  for (int i = 0; i < 400; ++i) out = live.step(0.005, {});  // 2 s into the square
  const sim::JointVector rest = live.participant().start_posture() * (180.0 / M_PI);
  EXPECT_GT((out.q_deg - rest).norm(), 5.0);
  live.end();
  EXPECT_EQ(live.phase(), sim::LivePhase::kReturning);
  live.load(sim::reaching_trial());  // the next trial arrives while returning: applied at rest
  EXPECT_TRUE(live.load_pending());
  for (int i = 0; i < 99; ++i) out = live.step(0.005, {});
  EXPECT_EQ(live.phase(), sim::LivePhase::kReturning);
  EXPECT_LT((out.q_deg - rest).norm(), 1.0);  // min-jerk: nearly there at 99 %
  out = live.step(0.005, {});
  out = live.step(0.005, {});
  EXPECT_EQ(live.phase(), sim::LivePhase::kReady);
  EXPECT_NEAR((out.q_deg - rest).norm(), 0.0, 1e-9);
  // Placed at the reaching start: the pen on (0, -0.20) (mocap noise 0.3 mm).
  EXPECT_NEAR(out.pen_m.x(), 0.0, 0.002);
  EXPECT_NEAR(out.pen_m.y(), -0.20, 0.002);
}

TEST(LiveSim, ProsthesisElbowIsTheEtwoMotionSinceTheLoad) {
  sim::LiveParticipant live(config(sim::ArmCondition::kProsthesis));
  const sim::ElbowFeedback etwo{90.0, 0.0, true};  // the controller's sim E-TWO starts at 90
  live.step(0.005, etwo);
  live.load(square());
  // 90 deg measured = the start posture's 55 deg (natural elbow block 90 - 35 deg mount).
  EXPECT_NEAR(live.elbow_offset_deg(), 35.0, 1e-12);
  sim::LiveOutput out = live.step(0.005, etwo);
  EXPECT_NEAR(out.q_deg[sim::kElbow], 55.0, 1e-9);
  out = live.step(0.005, {80.0, 20.0, true});  // extended by 10 deg since
  EXPECT_NEAR(out.q_deg[sim::kElbow], 45.0, 1e-9);
  live.start();
  out = live.step(0.005, {80.0, 0.0, true});
  EXPECT_NEAR(out.q_deg[sim::kElbow], 45.0, 1e-9);  // the model's elbow is the measured one
}

TEST(LiveSim, FollowerPerformsWhatTheTaskServerRuns) {
  sim::LiveParticipant live(config(sim::ArmCondition::kNatural));
  std::vector<sim::TaskLoad> asked;
  sim::TaskFollower follower(live, [&](const sim::TaskLoad& l) {
    asked.push_back(l);
    if (l.path == "missing") throw std::runtime_error("missing.csv: cannot open");
    sim::LoadedTrial t;
    if (l.task == "reaching") {
      t.spec = sim::reaching_trial();
      t.target_ids = {4, 1, 7, 2, 3, 5, 6, 8, 9};  // a layout whose ids are not the cue order
    } else {
      t.spec = square();
    }
    return t;
  });
  using P = ceac::tasks::Phase;
  using E = ceac::contracts::TaskEvent;
  // The state arrives before its command (two topics): loaded once the command is there.
  follower.on_state({"r1", P::kLoaded, 0, E::kLoaded});
  EXPECT_EQ(live.phase(), sim::LivePhase::kRest);
  follower.on_command({"r1", "reaching", "practice", ""});
  EXPECT_EQ(live.phase(), sim::LivePhase::kReady);
  ASSERT_EQ(asked.size(), 1u);
  follower.on_state({"r1", P::kRunning, 4, E::kStarted});
  follower.on_state({"r1", P::kRunning, 4, E::kNone});  // per-batch states do not restart it
  EXPECT_EQ(live.phase(), sim::LivePhase::kPerforming);
  EXPECT_EQ(follower.counters().trials_started, 1u);
  follower.on_state({"r1", P::kFinished, 0, E::kFinished});
  follower.on_state({"r1", P::kFinished, 0, E::kNone});
  EXPECT_EQ(live.phase(), sim::LivePhase::kReturning);
  EXPECT_EQ(follower.counters().trials_ended, 1u);
  // A state of another trial that was never loaded is ignored; a file error is counted, and the
  // trial is not performed.
  follower.on_state({"other", P::kFinished, 0, E::kFinished});
  EXPECT_EQ(follower.counters().trials_ended, 1u);
  follower.on_command({"d1", "drawing", "missing", "FAST"});
  follower.on_state({"d1", P::kLoaded, 0, E::kLoaded});
  follower.on_state({"d1", P::kWaiting, 0, E::kStarted});
  EXPECT_EQ(follower.counters().load_errors, 1u);
  EXPECT_EQ(follower.counters().trials_started, 1u);
  EXPECT_NE(follower.last_error().find("missing.csv"), std::string::npos);
  // The same trial id loaded again (a new attempt) is performed.
  follower.on_command({"d1", "drawing", "square", "FAST"});
  follower.on_state({"d1", P::kLoaded, 0, E::kLoaded});
  follower.on_state({"d1", P::kWaiting, 0, E::kStarted});
  for (int i = 0; i < 400 && live.phase() != sim::LivePhase::kPerforming; ++i) live.step(0.005, {});
  EXPECT_EQ(live.phase(), sim::LivePhase::kPerforming);
  EXPECT_EQ(follower.counters().trials_started, 2u);
}

TEST(LiveSim, ReachingCueIsTheIndexOfTheCuedTargetId) {
  // Cue id 7 of ids {4, 1, 7, ...} is the third target: the pen goes there.
  sim::LiveParticipant live(config(sim::ArmCondition::kNatural));
  const auto targets = sim::default_reaching_targets();
  sim::TaskFollower follower(live, [&](const sim::TaskLoad&) {
    sim::LoadedTrial t;
    t.spec = sim::reaching_trial(targets);
    t.target_ids = {4, 1, 7, 2, 3, 5, 6, 8, 9};
    return t;
  });
  using E = ceac::contracts::TaskEvent;
  follower.on_command({"r", "reaching", "x", ""});
  follower.on_state({"r", ceac::tasks::Phase::kLoaded, 0, E::kLoaded});
  follower.on_state({"r", ceac::tasks::Phase::kRunning, 7, E::kStarted});
  sim::LiveOutput out;
  for (int i = 0; i < 800; ++i) out = live.step(0.005, {});
  EXPECT_LT((out.pen_m - targets[2]).norm(), 0.01);
}
