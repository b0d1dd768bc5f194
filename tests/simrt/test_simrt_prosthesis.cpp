// The simulated participant with the prosthesis over DDS: the real ceac-tracker, ceac-controller
// --sim and ceac-task --headless, and ceac-sim --arm prosthesis. A short FAST drawing trial must
// finish, with the real control law moving the elbow and the mocap frames at ~60 Hz.
#include <cmath>

#include "contracts/contracts.hpp"
#include "simrt_fixture.hpp"

namespace msg = ceac::msg;
namespace contracts = ceac::contracts;
using A = contracts::TaskAction;
using E = contracts::TaskEvent;
using namespace std::chrono_literals;
using ceac::test::Recorder;
using ceac::test::StackTest;
namespace cdds = ceac::dds;

TEST_F(StackTest, ProsthesisDrawingTrialFinishesWithTheControllerInTheLoop) {
  // A 12 cm square from the middle of its near side: forward reach needs the elbow.
  const std::string path = dir_.file("square12.csv");
  ceac::test::write_file(path,
                         "x,y\n0,-0.06\n0.06,-0.06\n0.06,0.06\n-0.06,0.06\n-0.06,-0.06\n0,-0.06\n");
  cdds::Participant participant(options());
  cdds::Writer<cdds::TaskCommandTopic> commands(participant);
  Recorder<cdds::TaskStateTopic> states(participant);
  Recorder<cdds::MocapFrameTopic> frames(participant);
  Recorder<cdds::ElbowCommandTopic> elbow_commands(participant);
  Recorder<cdds::TrunkAngleTopic> trunk(participant);
  Recorder<cdds::HeartbeatTopic> beats(participant);

  start_stack("prosthesis");
  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        return commands.matched() >= 2 && frames.matched() > 0 && elbow_commands.matched() > 0 &&
               trunk.matched() > 0;
      },
      20s))
      << logs();
  // The loop is closed: rows from ceac-sim reach the tracker, the controller runs on them.
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return trunk.any([](const msg::TrunkAngle& a) { return a.valid(); }); }, 10s))
      << logs();

  msg::TaskCommand load;
  load.request_id(1);
  load.action(contracts::to_string(A::kLoad));
  load.trial_id("prosthesis-drawing-square12-FAST-1");
  load.task("drawing");
  load.path(path);
  load.speed("FAST");
  load.zone_feedback(true);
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
  const int64_t t_start = ceac::util::monotonic_ns();
  commands.write(start);

  const bool finished = ceac::test::eventually(
      [&] {
        return states.any(
            [](const msg::TaskState& s) { return contracts::is(s.event(), E::kFinished); });
      },
      45s);
  const int64_t t_end = ceac::util::monotonic_ns();
  ASSERT_TRUE(finished) << "the drawing trial did not finish\n" << logs();
  EXPECT_TRUE(
      states.any([](const msg::TaskState& s) { return contracts::is(s.event(), E::kStarted); }));
  EXPECT_TRUE(states.any([](const msg::TaskState& s) {
    return s.phase() == msg::TASK_RUNNING && s.in_zone() && s.pen_down();
  }));
  double completion_s = 0;
  for (const auto& e : states.all())
    if (contracts::is(e.sample.event(), E::kFinished)) completion_s = e.sample.elapsed_s();
  EXPECT_GT(completion_s, 1.0);
  EXPECT_LT(completion_s, 40.0);

  // The real law moved the elbow during the trial (extension and flexion commands).
  double max_ext = 0, max_flex = 0;
  for (const auto& e : elbow_commands.all()) {
    if (e.arrival_ns < t_start || e.arrival_ns > t_end) continue;
    max_ext = std::max(max_ext, e.sample.extension_velocity_deg_s());
    max_flex = std::max(max_flex, -e.sample.extension_velocity_deg_s());
  }
  EXPECT_GT(max_ext, 2.0) << "no extension command during the trial";
  EXPECT_GT(max_flex, 2.0) << "no flexion command during the trial";

  // Mocap frames at ~60 Hz during the trial, with the joint angles.
  size_t n = 0;
  double elbow_min = 1e9, elbow_max = -1e9;
  for (const auto& e : frames.all()) {
    if (e.arrival_ns < t_start || e.arrival_ns > t_end || e.sample.source_id() != "sim") continue;
    ++n;
    elbow_min = std::min(elbow_min, e.sample.elbow_deg());
    elbow_max = std::max(elbow_max, e.sample.elbow_deg());
    EXPECT_TRUE(std::isfinite(e.sample.trunk_deg()) && std::isfinite(e.sample.shoulder_deg()));
  }
  const double rate_hz = n / ceac::util::ns_to_s(t_end - t_start);
  EXPECT_GT(rate_hz, 50.0);
  EXPECT_LT(rate_hz, 70.0);
  EXPECT_GT(elbow_max - elbow_min, 3.0) << "the elbow did not move in the mocap frames";
  std::printf(
      "completion %.2f s, mocap %.1f Hz, elbow %.1f..%.1f deg, max ext %.1f / flex %.1f "
      "deg/s\n",
      completion_s, rate_hz, elbow_min, elbow_max, max_ext, max_flex);

  // The participant returns to rest and reports it in its heartbeat.
  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        return beats.any([](const msg::Heartbeat& h) {
          if (h.service() != "ceac-sim" || h.detail() != "rest") return false;
          for (const auto& c : h.counters())
            if (c.name() == "trials_ended" && c.value() == 1) return true;
          return false;
        });
      },
      6s))
      << logs();
}
