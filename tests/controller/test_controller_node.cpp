// The controller node in-process: every rule between the trunk topic and the elbow, on a fake
// clock and a fake elbow. The inputs are the ones independent testing found could fool the
// controller (issue 16): a second source's deadline misses, a stray first source, a writer
// that copies the source id, live parameters out of any sane range; and a loop stuck inside a
// driver call (the watchdog).
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "controller_config.hpp"
#include "controller_node.hpp"
#include "fake_elbow.hpp"
#include "peer_watch.hpp"
#include "status_testing.hpp"
#include "support.hpp"
#include "util/clock.hpp"

using ceac::test::IsOk;

using namespace ceac;
using namespace std::chrono_literals;

namespace {

constexpr int64_t kMs = 1'000'000;

/// A node on a manual clock, fed samples at 100 Hz.
struct NodeRig {
  explicit NodeRig(controller::NodeConfig cfg = {}) : config(std::move(cfg)) {
    node = std::make_unique<controller::ControllerNode>(
        config, elbow, [this] { return now_ns.load(); }, [this] { return now_ns.load(); });
    EXPECT_TRUE(IsOk(elbow.activate()));  // as start() does, without the watchdog
  }

  controller::TrunkInput sample(const std::string& source, const std::string& writer,
                                double phi_deg) {
    controller::TrunkInput in;
    const uint64_t seq = ++sequence[source + writer];
    in.sample = {seq, phi_deg, 0.01 * static_cast<double>(seq), true, 1};
    in.sample_time_ns = now_ns;
    in.source_id = source;
    in.writer = writer;
    return in;
  }

  /// 10 ms later, one sample from `source`/`writer`, one iteration.
  controller::Iteration step(const std::string& source, const std::string& writer, double phi_deg) {
    now_ns += 10 * kMs;
    node->push_trunk(sample(source, writer, phi_deg));
    return node->iterate();
  }
  /// 10 ms later, no sample, one iteration.
  controller::Iteration idle() {
    now_ns += 10 * kMs;
    return node->iterate();
  }

  controller::NodeConfig config;
  test::FakeElbow elbow;
  std::atomic<int64_t> now_ns{1'000 * kMs};
  std::map<std::string, uint64_t> sequence;
  std::unique_ptr<controller::ControllerNode> node;
};

/// Upright, then a lean well beyond the deadzone: the law drives the elbow.
bool drives(NodeRig& rig, const std::string& source, const std::string& writer) {
  for (int i = 0; i < 10; ++i) rig.step(source, writer, 0.0);
  bool moved = false;
  for (int i = 0; i < 50; ++i) {
    const auto it = rig.step(source, writer, 15.0);
    moved = moved || (it.enabled && std::fabs(it.command_deg_s) > 1.0);
  }
  return moved;
}

}  // namespace

TEST(ControllerNode, TheFollowedSourceDrivesAndItsSilenceStopsTheElbowWithinTheDeadline) {
  NodeRig rig;
  ASSERT_TRUE(drives(rig, "vive", "w1"));
  // 60 ms without a sample (deadline 50 ms): the elbow stops, at once and at zero.
  rig.now_ns += 60 * kMs;
  const auto it = rig.node->iterate();
  EXPECT_FALSE(it.enabled);
  EXPECT_EQ(it.command_deg_s, 0.0);
  EXPECT_EQ(it.decision.status, control::LoopStatus::kNoInput);
  EXPECT_EQ(rig.elbow.last_command.load(), 0.0);
  EXPECT_GE(rig.node->counters().input_stale.load(), 1u);
  EXPECT_EQ(rig.node->counters().stops.load(), 1u);
}

// Finding 1: five samples of a second source, then silence. Its silence is not the followed
// source's: it may never stop the elbow, nor count as a missed input deadline.
TEST(ControllerNode, ASilentSecondSourceNeverStopsTheElbow) {
  NodeRig rig;
  ASSERT_TRUE(drives(rig, "vive", "w1"));
  for (int i = 0; i < 5; ++i) rig.node->push_trunk(rig.sample("second", "w2", 0.0));
  for (int i = 0; i < 200; ++i) {
    const auto it = rig.step("vive", "w1", 15.0);
    ASSERT_EQ(it.decision.status, control::LoopStatus::kRunning) << "iteration " << i;
  }
  EXPECT_EQ(rig.node->counters().stops.load(), 0u);
  EXPECT_EQ(rig.node->counters().input_deadline_missed.load(), 0u);
  EXPECT_EQ(rig.node->counters().input_foreign_source.load(), 5u);
}

// The node counts the followed source's missed input deadlines itself (the trunk reader has no
// DDS deadline): one per whole deadline of silence, each counted once however often the loop
// looks, and a new gap after a sample counts afresh.
TEST(ControllerNode, EachWholeInputDeadlineOfSilenceCountsOnce) {
  controller::NodeConfig cfg;
  cfg.input_deadline_s = 0.05;
  NodeRig rig(cfg);
  ASSERT_TRUE(drives(rig, "vive", "w1"));
  EXPECT_EQ(rig.node->counters().input_deadline_missed.load(), 0u);
  for (int i = 0; i < 4; ++i) rig.idle();  // 40 ms: within the deadline
  EXPECT_EQ(rig.node->counters().input_deadline_missed.load(), 0u);
  for (int i = 0; i < 13; ++i) rig.idle();  // 170 ms: three whole deadlines
  EXPECT_EQ(rig.node->counters().input_deadline_missed.load(), 3u);
  rig.node->iterate();  // the same instant again: nothing new
  EXPECT_EQ(rig.node->counters().input_deadline_missed.load(), 3u);
  rig.step("vive", "w1", 0.0);
  for (int i = 0; i < 6; ++i) rig.idle();  // 60 ms after the sample: one more
  EXPECT_EQ(rig.node->counters().input_deadline_missed.load(), 4u);
  // A foreign source's samples do not reset the followed source's gap.
  for (int i = 0; i < 5; ++i) rig.step("second", "w2", 0.0);
  EXPECT_EQ(rig.node->counters().input_deadline_missed.load(), 5u);
}

// Finding 2: a stray source heard first is followed; once it has been silent for the deadline
// plus the release time, the real tracker is followed (and re-seeds: no jump).
TEST(ControllerNode, AStrayFirstSourceIsReleasedOnceSilentAndTheRealOneFollowed) {
  controller::NodeConfig cfg;
  cfg.input_release_s = 0.5;
  NodeRig rig(cfg);
  for (int i = 0; i < 5; ++i) rig.step("stray", "w9", 0.0);
  EXPECT_EQ(rig.node->source().source(), "stray");
  // The real tracker while the stray one is recent: ignored, and no motion.
  for (int i = 0; i < 20; ++i) {
    const auto it = rig.step("vive", "w1", 15.0);
    EXPECT_EQ(it.command_deg_s, 0.0);
  }
  // Keep the real tracker going past 0.55 s of stray silence: followed from then on.
  for (int i = 0; i < 60; ++i) rig.step("vive", "w1", 0.0);
  EXPECT_EQ(rig.node->source().source(), "vive");
  EXPECT_EQ(rig.node->counters().input_source_switches.load(), 1u);
  NodeRig* r = &rig;
  bool moved = false;
  for (int i = 0; i < 50; ++i) {
    const auto it = r->step("vive", "w1", 15.0);
    moved = moved || (it.enabled && std::fabs(it.command_deg_s) > 1.0);
  }
  EXPECT_TRUE(moved);
}

// Finding 3: a writer that copies the real source id, with its own phi, must not drive the
// elbow while the participant stands still.
TEST(ControllerNode, AWriterCopyingTheSourceIdIsForeign) {
  NodeRig rig;
  for (int i = 0; i < 10; ++i) rig.step("vive", "w1", 0.0);
  for (int i = 0; i < 100; ++i) {
    rig.node->push_trunk(rig.sample("vive", "copycat", 40.0));
    const auto it = rig.step("vive", "w1", 0.0);  // the participant stands still
    ASSERT_EQ(it.command_deg_s, 0.0) << "iteration " << i;
  }
  EXPECT_EQ(rig.node->counters().input_foreign_source.load(), 100u);
  EXPECT_EQ(rig.node->source().writer(), "w1");
}

// Finding 4: live parameters far outside the configured bounds are refused, with the reason,
// and the law in force is unchanged.
TEST(ControllerNode, LiveParametersOutsideTheBoundsAreRefusedWithTheReason) {
  NodeRig rig;
  rig.step("vive", "w1", 0.0);
  struct Case {
    controller::ParameterRequest request;
    const char* names;
  };
  const Case refused[] = {
      {{1, "ceac", {0.0, 0.1, 1000.0}}, "gain_per_s"},
      {{2, "ceac", {1e300, 0.1, 3.0}}, "deadzone_deg"},
      {{3, "ceac", {2.0, 50.0, 3.0}}, "cutoff_hz"},
      {{4, "wild", {2.0, 0.1, 3.0}}, "mode"},
      {{5, "ceac", {2.0, std::nan(""), 3.0}}, "cutoff"},
  };
  for (const auto& c : refused) {
    rig.node->push_parameters(c.request);
    const auto it = rig.step("vive", "w1", 0.0);
    EXPECT_FALSE(it.parameters_accepted) << c.names;
    EXPECT_EQ(it.parameters_request_id, c.request.request_id);
    EXPECT_NE(it.parameters_message.find(c.names), std::string::npos) << it.parameters_message;
    EXPECT_DOUBLE_EQ(it.law.gain_per_s, 3.0);
    EXPECT_DOUBLE_EQ(it.law.deadzone_deg, 2.0);
    EXPECT_EQ(it.mode, control::Mode::kCeac);
  }
  EXPECT_EQ(rig.node->counters().parameters_refused.load(), 5u);
  // Inside the bounds: applied.
  rig.node->push_parameters({6, "ccc", {1.0, 0.2, 5.0}});
  const auto it = rig.step("vive", "w1", 0.0);
  EXPECT_TRUE(it.parameters_accepted) << it.parameters_message;
  EXPECT_EQ(it.mode, control::Mode::kCcc);
  EXPECT_DOUBLE_EQ(it.law.gain_per_s, 5.0);
  EXPECT_EQ(rig.node->counters().parameters_accepted.load(), 1u);
}

// An independent probe (19 Dec): a refused 100 KB mode was echoed whole in every state until
// the next request (25 MB/s into the recording), and a flood of requests lost ~12 000 of 20 000
// with input_dropped still 0.
TEST(ControllerNode, ARefusalQuotesABoundedModeAndAFloodOfRequestsIsCounted) {
  NodeRig rig;
  rig.step("vive", "w1", 0.0);
  rig.node->push_parameters({1, std::string(100'000, 'x') + "\n\x01", {2.0, 0.1, 3.0}});
  const auto it = rig.step("vive", "w1", 0.0);
  EXPECT_FALSE(it.parameters_accepted);
  EXPECT_LT(it.parameters_message.size(), 120u) << it.parameters_message.substr(0, 200);
  EXPECT_NE(it.parameters_message.find("xxxx... (100002 bytes)"), std::string::npos)
      << it.parameters_message;
  rig.node->push_parameters({2, "ceac\x01", {2.0, 0.1, 3.0}});
  EXPECT_NE(rig.step("vive", "w1", 0.0).parameters_message.find("'ceac?'"), std::string::npos);

  for (uint64_t id = 3; id < 1003; ++id) rig.node->push_parameters({id, "ceac", {2.0, 0.1, 3.0}});
  rig.step("vive", "w1", 0.0);
  const auto& c = rig.node->counters();
  EXPECT_EQ(c.parameters_accepted.load() + c.parameters_refused.load() + c.input_dropped.load(),
            1002u);  // each request applied, refused or counted as dropped
  EXPECT_EQ(c.parameters_refused.load(), 2u);
}

// A flood of samples is bounded: the oldest are dropped and counted, the loop goes on.
TEST(ControllerNode, AFloodOfSamplesIsBoundedAndCounted) {
  NodeRig rig;
  for (int i = 0; i < 1000; ++i) rig.node->push_trunk(rig.sample("vive", "w1", 0.0));
  rig.now_ns += 10 * kMs;
  rig.node->iterate();
  EXPECT_GE(rig.node->counters().input_dropped.load(), 1000u - 64u);
}

// A stall of the whole controller process (SIGSTOP, starvation): the trunk samples sent meanwhile
// sit in its socket and reach the node in a burst when it runs again, each arriving "now". The
// independent probe of 18 Dec saw the law re-seed on the oldest of them and then ride the backlog
// to the present trunk angle, commanding -12 deg/s from a 2 s stall. Their delay on the way
// (arrival - the tracker's stamp) gives them away: none may drive the elbow, and the first
// sample on time re-seeds the law without a jump.
TEST(ControllerNode, SamplesQueuedDuringAStallOfTheControllerNeverDriveTheElbow) {
  NodeRig rig;
  for (int i = 0; i < 20; ++i) rig.step("vive", "w1", 0.0);  // upright, on time
  // 2 s stopped: the wearer leans from 0 to 20 deg meanwhile, 200 samples at 100 Hz wait.
  const int64_t stall_start_ns = rig.now_ns;
  rig.now_ns += 2'000 * kMs;
  for (int i = 1; i <= 200; ++i) {
    controller::TrunkInput in = rig.sample("vive", "w1", 20.0 * i / 200.0);
    in.sample_time_ns = stall_start_ns + int64_t{i} * 10 * kMs;
    rig.node->push_trunk(std::move(in));
    if (i % 50 == 0) {  // drained over a few iterations, as the receive thread catches up
      const auto it = rig.node->iterate();
      EXPECT_EQ(it.command_deg_s, 0.0) << i;
      if (i < 200) {
        EXPECT_FALSE(it.enabled) << i;  // the 200th was sent "now": on time
      }
    }
  }
  EXPECT_GE(rig.node->counters().input_late.load(), 190u);
  // On time again, at the lean the backlog ended on: re-seeded there, nothing moves.
  for (int i = 0; i < 50; ++i) {
    const auto it = rig.step("vive", "w1", 20.0);
    EXPECT_EQ(it.command_deg_s, 0.0) << i;
  }
  // And the law still works: a further lean beyond the deadzone drives the elbow.
  bool moved = false;
  for (int i = 0; i < 50; ++i) moved = moved || rig.step("vive", "w1", 35.0).enabled;
  EXPECT_TRUE(moved);
}

// The watchdog: the loop stuck inside a driver call (a read that never returns) must not keep
// the motor running. The watchdog cannot take the hardware lock the stuck call holds, so it uses
// the backend's emergency_stop(), says "stopped" every tick while the stall lasts, and the loop
// re-activates the elbow and re-seeds when it runs again.
TEST(ControllerNode, TheWatchdogStopsAnElbowWhoseLoopIsStuckInADriverCall) {
  controller::NodeConfig cfg;
  cfg.watchdog_s = 0.02;
  test::FakeElbow elbow;
  std::atomic<int> stop_reports{0}, first_trips{0};
  controller::ControllerNode node(cfg, elbow, ceac::util::monotonic_ns, ceac::util::wall_ns,
                                  [&](bool first) {
                                    ++stop_reports;
                                    if (first) ++first_trips;
                                  });
  ASSERT_TRUE(node.start().ok());
  node.iterate();
  elbow.hang_next_read = true;
  std::thread loop([&] { node.iterate(); });  // blocks inside read()
  const bool stopped = test::eventually(
      [&] { return elbow.emergency_stops.load() >= 1 && stop_reports.load() >= 3; }, 10s);
  const bool was_hanging = elbow.hanging.load();
  elbow.release_read();
  loop.join();
  ASSERT_TRUE(stopped) << "emergency stops " << elbow.emergency_stops.load() << ", reports "
                       << stop_reports.load();
  EXPECT_TRUE(was_hanging);  // the stop came while the driver call was still in progress
  EXPECT_EQ(first_trips.load(), 1);
  EXPECT_EQ(node.counters().watchdog_trips.load(), 1u);
  EXPECT_FALSE(elbow.active.load());
  // The loop runs again: the elbow is re-activated before anything is written.
  const int activations = elbow.activations.load();
  node.iterate();
  EXPECT_EQ(elbow.activations.load(), activations + 1);
  EXPECT_TRUE(elbow.active.load());
  node.stop();
  EXPECT_FALSE(elbow.active.load());
}

TEST(ControllerConfig, RealtimeAndLiveBoundsAreCheckedByName) {
  test::TempDir dir;
  const auto load_error = [&](const std::string& yaml) -> std::string {
    test::write_file(dir.file("c.yaml"), yaml);
    try {
      controller::load_config(dir.file("c.yaml"));
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(load_error("realtime:\n  priority: 100\n").find("realtime.priority"),
            std::string::npos);
  EXPECT_NE(load_error("realtime:\n  prio: 10\n").find("unknown key 'realtime.prio'"),
            std::string::npos);
  // The key and both values, not "law is outside the live bounds (live.*)" (a tester, 19 Dec).
  EXPECT_NE(load_error("live:\n  max_gain_per_s: 2\n")
                .find("key 'law.gain_per_s' (3) is above 'live.max_gain_per_s' (2)"),
            std::string::npos)
      << load_error("live:\n  max_gain_per_s: 2\n");
  EXPECT_NE(load_error("law:\n  cutoff_hz: 0.002\n").find("is below 'live.min_cutoff_hz'"),
            std::string::npos)
      << load_error("law:\n  cutoff_hz: 0.002\n");
  EXPECT_NE(load_error("input:\n  release_s: -1\n").find("input.release_s"), std::string::npos);
  EXPECT_EQ(load_error("realtime:\n  priority: 0\nlive:\n  max_gain_per_s: 5\n"), "");
  // The input deadline: periods of the tracker's rate by default, or seconds; not both.
  EXPECT_NE(load_error("input:\n  deadline_s: 0.05\n  rate_hz: 60\n").find("not both"),
            std::string::npos);
  test::write_file(dir.file("c.yaml"), "input:\n  rate_hz: 60\n  deadline_periods: 6\n");
  EXPECT_DOUBLE_EQ(controller::load_config(dir.file("c.yaml")).node.input_deadline_s, 0.1);
  test::write_file(dir.file("c.yaml"), "input:\n  deadline_s: 0.07\n");
  EXPECT_DOUBLE_EQ(controller::load_config(dir.file("c.yaml")).node.input_deadline_s, 0.07);
  EXPECT_NEAR(controller::load_config("").node.input_deadline_s, 5.0 / 90.0, 1e-12);
  // Independent probe, 18 Dec: a typo in a section, or a section of the wrong kind, kept the
  // default without a word (limits.max_velocty_deg_s: 9 ran with 50 deg/s).
  EXPECT_NE(load_error("limits:\n  max_velocty_deg_s: 9\n")
                .find("unknown key 'limits.max_velocty_deg_s'"),
            std::string::npos);
  EXPECT_NE(load_error("law:\n  gian_per_s: 3\n").find("unknown key 'law.gian_per_s'"),
            std::string::npos);
  EXPECT_NE(load_error("input:\n  rate: 60\n").find("unknown key 'input.rate'"), std::string::npos);
  EXPECT_NE(load_error("loop:\n  period: 0.01\n").find("unknown key 'loop.period'"),
            std::string::npos);
  EXPECT_NE(load_error("elbow:\n  sim:\n    bogus: 1\n").find("unknown key 'elbow.sim.bogus'"),
            std::string::npos);
  EXPECT_NE(load_error("elbow:\n  backnd: pwm\n").find("unknown key 'elbow.backnd'"),
            std::string::npos);
  EXPECT_NE(load_error("law: [1, 2, 3]\n").find("key 'law' must be a mapping"), std::string::npos);
  EXPECT_NE(load_error("limits: 5\n").find("key 'limits' must be a mapping"), std::string::npos);
  EXPECT_NE(load_error("just a scalar\n").find("must be a mapping"), std::string::npos);
  EXPECT_EQ(load_error("law:\nloop:\n  period_s: 0.004\n"), "");  // an empty section is none
}

// Independent probe, 18 Dec: `limits.max_velocity_deg_s: 1e308` was accepted (finite, > 0) and
// 75.7 deg/s was commanded to an E-TWO rated ~50 deg/s. Every limit and law parameter has a
// physical range, and no velocity limit may exceed what the backend can do.
TEST(ControllerConfig, LimitsAndLawAreBoundedAndNeverAboveTheBackendsSpeed) {
  test::TempDir dir;
  // load_config + apply_tighter_limits (what the controller does): the error, or "".
  const auto load_error = [&](const std::string& yaml) -> std::string {
    test::write_file(dir.file("c.yaml"), yaml);
    try {
      auto cfg = controller::load_config(dir.file("c.yaml"));
      controller::apply_tighter_limits(cfg);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  const auto refused = [&](const std::string& yaml, const std::string& key) {
    const std::string e = load_error(yaml);
    EXPECT_NE(e.find(key), std::string::npos) << yaml << " -> '" << e << "'";
    EXPECT_NE(e.find(dir.file("c.yaml")), std::string::npos) << e;
  };
  refused("limits:\n  max_velocity_deg_s: 1e308\n", "limits.max_velocity_deg_s");
  refused("limits:\n  max_velocity_deg_s: 75.7\n", "limits.max_velocity_deg_s");  // sim: 50
  refused("limits:\n  min_flexion_deg: -1e308\n", "limits.min_flexion_deg");
  refused("limits:\n  max_flexion_deg: 1e308\n", "limits.max_flexion_deg");
  refused("limits:\n  braking_time_s: 0\n", "limits.braking_time_s");
  refused("law:\n  gain_per_s: 1e308\n", "law.gain_per_s");
  refused("law:\n  deadzone_deg: 1e308\n", "law.deadzone_deg");
  refused("law:\n  cutoff_hz: 1e308\n", "law.cutoff_hz");
  refused("input:\n  max_dt_s: 1e308\n", "input.max_dt_s");
  refused("elbow:\n  sim:\n    initial_flexion_deg: 1e308\n", "elbow.sim.initial_flexion_deg");
  refused("elbow:\n  sim:\n    motor_time_constant_s: 1e308\n", "elbow.sim.motor_time_constant_s");
  refused("elbow:\n  sim:\n    position_noise_deg: 1e308\n", "elbow.sim.position_noise_deg");
  refused("loop:\n  period_s: 0.05\n  watchdog_s: 0.01\n", "loop.watchdog_s");
  // The message gives the range / the backend's maximum.
  EXPECT_NE(load_error("limits:\n  max_velocity_deg_s: 75.7\n").find("50 deg/s"),
            std::string::npos);
  // RoboClaw: max_qpps / counts_per_deg = 1295000 / 23422 = 55.29 deg/s.
  const std::string roboclaw =
      "elbow:\n  backend: roboclaw\n  roboclaw:\n    limits:\n"
      "      max_velocity_deg_s: 55\n";
  EXPECT_EQ(load_error("limits:\n  max_velocity_deg_s: 55\n" + roboclaw), "");
  refused("limits:\n  max_velocity_deg_s: 56\n" + roboclaw, "limits.max_velocity_deg_s");
  refused("elbow:\n  backend: roboclaw\n  roboclaw:\n    limits:\n      max_velocity_deg_s: 60\n",
          "elbow.roboclaw.limits.max_velocity_deg_s");
  refused("elbow:\n  backend: roboclaw\n  roboclaw:\n    max_qpps: 1e12\n", "max_qpps");
  // PWM: the joint speed at 100 % duty is the maximum; a slower motor needs a lower limit.
  refused(
      "limits:\n  max_velocity_deg_s: 45\nelbow:\n  backend: pwm\n  pwm:\n"
      "    max_velocity_deg_s: 40\n",
      "limits.max_velocity_deg_s");
  refused("elbow:\n  backend: pwm\n  pwm:\n    max_velocity_deg_s: 1e6\n",
          "elbow.pwm.max_velocity_deg_s");
  EXPECT_EQ(load_error("limits:\n  max_velocity_deg_s: 40\nelbow:\n  backend: pwm\n  pwm:\n"
                       "    max_velocity_deg_s: 40\n"),
            "");
  // The shipped config loads, and what the loop clamps to is within every backend's maximum.
  for (const char* backend : {"sim", "roboclaw", "pwm"}) {
    auto cfg = controller::load_config(std::string(CEAC_SOURCE_DIR) + "/deploy/controller.yaml");
    cfg.backend = backend;
    controller::apply_tighter_limits(cfg);
    EXPECT_LE(cfg.node.limits.max_velocity_deg_s, controller::backend_max_velocity_deg_s(cfg))
        << backend;
    EXPECT_LE(controller::backend_max_velocity_deg_s(cfg), controller::kElbowSpeedCeilingDegS);
  }
}

TEST(ControllerConfig, TheRoboclawWireCheckUsesTheLoopsOwnPeriod) {
  test::TempDir dir;
  test::write_file(dir.file("c.yaml"),
                   "loop:\n  period_s: 0.01\nelbow:\n  roboclaw:\n"
                   "    baud: 230400\n");
  EXPECT_DOUBLE_EQ(controller::load_config(dir.file("c.yaml")).roboclaw.loop_period_s, 0.01);
  test::write_file(dir.file("c.yaml"), "loop:\n  period_s: 0.002\n");
  EXPECT_DOUBLE_EQ(controller::load_config(dir.file("c.yaml")).roboclaw.loop_period_s, 0.002);
  // Two periods that could disagree are refused, naming the one to set.
  test::write_file(dir.file("c.yaml"), "elbow:\n  roboclaw:\n    loop_period_s: 0.02\n");
  try {
    controller::load_config(dir.file("c.yaml"));
    ADD_FAILURE() << "elbow.roboclaw.loop_period_s accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("loop.period_s"), std::string::npos) << e.what();
  }
}

// Two controllers on one domain (independent probe, 18 Dec): the one started later yields.
// Instances are DDS participants ("self", "a", ...), shown by host and pid.
TEST(PeerWatch, TheYoungerControllerYieldsAndTheOlderReportsIt) {
  const int64_t s = 1'000'000'000;
  controller::PeerWatch watch("self", s * 3 / 2);
  EXPECT_EQ(watch.check(100 * s, 60 * s).live_others, 0u);
  watch.heard({"self", "pi", 10, 50 * s, false, 100 * s});  // its own beat: ignored
  EXPECT_EQ(watch.check(100 * s, 60 * s).live_others, 0u);
  EXPECT_EQ(watch.instances_seen(), 0u);
  // An older one (up 120 s, we 60 s): yield.
  watch.heard({"a", "laptop", 77, 120 * s, false, 100 * s});
  auto v = watch.check(100 * s, 60 * s);
  EXPECT_EQ(v.live_others, 1u);
  EXPECT_TRUE(v.yield);
  EXPECT_NE(v.detail.find("laptop pid 77"), std::string::npos) << v.detail;
  EXPECT_EQ(watch.instances_seen(), 1u);
  // Silent beyond the live time: gone, resume; the count stays.
  v = watch.check(102 * s, 62 * s);
  EXPECT_EQ(v.live_others, 0u);
  EXPECT_FALSE(v.yield);
  EXPECT_TRUE(v.detail.empty());
  // A younger one (up 5 s): we keep driving, and say so.
  watch.heard({"b", "pi", 11, 5 * s, false, 103 * s});
  v = watch.check(103 * s, 63 * s);
  EXPECT_EQ(v.live_others, 1u);
  EXPECT_FALSE(v.yield);
  EXPECT_NE(v.detail.find("pi pid 11"), std::string::npos) << v.detail;
  EXPECT_EQ(watch.instances_seen(), 2u);
  // Its last beat (stopping): gone at once.
  watch.heard({"b", "pi", 11, 6 * s, true, 104 * s});
  EXPECT_EQ(watch.check(104 * s, 64 * s).live_others, 0u);
  // Started at the same time (within the margin): both yield.
  watch.heard({"c", "pi", 12, 64 * s + s / 2, false, 104 * s});
  EXPECT_TRUE(watch.check(104 * s, 64 * s).yield);
  EXPECT_EQ(watch.instances_seen(), 3u);
}

// Two Pis flashed from one image ("raspberrypi") whose controllers, started at boot, got one
// pid; or two containers' pid 1: the same host name and pid, and still two controllers.
TEST(PeerWatch, AnotherControllerWithOurHostNameAndPidIsStillAnother) {
  const int64_t s = 1'000'000'000;
  controller::PeerWatch watch("self", s * 3 / 2);
  watch.heard({"self", "raspberrypi", 612, 30 * s, false, 100 * s});
  EXPECT_EQ(watch.check(100 * s, 30 * s).live_others, 0u);
  watch.heard({"other", "raspberrypi", 612, 90 * s, false, 100 * s});
  const auto v = watch.check(100 * s, 30 * s);
  EXPECT_EQ(v.live_others, 1u);
  EXPECT_TRUE(v.yield);
  EXPECT_NE(v.detail.find("raspberrypi pid 612"), std::string::npos) << v.detail;
  EXPECT_EQ(watch.instances_seen(), 1u);
}

TEST(ControllerNode, AHoldStopsTheElbowAndItsReleaseResumesWithoutAJump) {
  NodeRig rig;
  ASSERT_TRUE(drives(rig, "vive", "w1"));
  rig.node->set_hold("duplicate controller on this domain: test");
  for (int i = 0; i < 20; ++i) {
    const auto it = rig.step("vive", "w1", 15.0);
    ASSERT_FALSE(it.enabled);
    ASSERT_EQ(it.command_deg_s, 0.0);
    ASSERT_EQ(it.decision.status, control::LoopStatus::kLocked);
    ASSERT_EQ(it.decision.detail, "duplicate controller on this domain: test");
  }
  EXPECT_EQ(rig.elbow.last_command.load(), 0.0);
  EXPECT_EQ(rig.node->counters().stops.load(), 1u);
  // Released while still leaning 15 deg: re-seeded, so the first command is 0, not lambda*eps.
  rig.node->set_hold("");
  const auto first = rig.step("vive", "w1", 15.0);
  EXPECT_EQ(first.command_deg_s, 0.0);
  EXPECT_NE(first.decision.status, control::LoopStatus::kLocked);
  bool moved = false;
  for (int i = 0; i < 50; ++i) {
    const auto it = rig.step("vive", "w1", 15.0 + 0.5 * i);
    moved = moved || (it.enabled && std::fabs(it.command_deg_s) > 1.0);
  }
  EXPECT_TRUE(moved);
}
