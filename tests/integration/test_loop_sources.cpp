// A second trunk source on the live domain, as independent testing found it (issue 16,
// findings 1-3), against the real ceac-tracker and ceac-controller:
//   1. a second source that talks briefly then dies must not stop the elbow (its instance's
//      missed deadlines are not the followed source's);
//   2. a stray source heard first is released once silent, and the real tracker then drives;
//   3. a writer that copies the tracker's source id, with its own phi, must not move the elbow.
#include <cmath>

#include "loop_fixture.hpp"
#include "util/clock.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;
namespace msg = ceac::msg;

namespace {

msg::TrunkAngle angle(const std::string& source, uint64_t seq, double phi_deg) {
  msg::TrunkAngle a;
  a.source_id(source);
  a.sequence_number(seq);
  a.sample_time_ns(ceac::util::wall_ns());
  a.device_time_s(0.01 * static_cast<double>(seq));
  a.valid(true);
  a.phi_deg(phi_deg);
  a.calibration_id(1);
  a.publish_time_ns(ceac::util::wall_ns());
  return a;
}

bool driven(const msg::ElbowCommand& c) {
  return c.enabled() && std::fabs(c.extension_velocity_deg_s()) > 1.0;
}

/// Controller states seen since `from`: how many were not RUNNING.
size_t not_running(const std::vector<msg::ControllerState>& states, size_t from) {
  size_t n = 0;
  for (size_t i = from; i < states.size(); ++i)
    if (states[i].status() != msg::CONTROLLER_RUNNING) ++n;
  return n;
}

}  // namespace

TEST_F(LoopTest, ASecondSourceThatDiesDoesNotStopTheElbow) {
  cdds::Participant participant(options());
  Collector<cdds::ControllerStateTopic> states(participant);
  Collector<cdds::ElbowCommandTopic> commands(participant);
  cdds::Writer<cdds::TrunkAngleTopic> second(participant);
  auto controller = start_controller();
  auto tracker = start_tracker({"--sim", "--profile", "sine"});
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = commands.all();
        return !all.empty() && driven(all.back());
      },
      20s))
      << logs();
  ASSERT_TRUE(eventually([&] { return second.matched() > 0; }, 10s));
  // Five samples of another source (e.g. a second ceac-tracker started by mistake), then silence.
  for (uint64_t i = 1; i <= 5; ++i) {
    second.write(angle("second-tracker", i, 0.0));
    std::this_thread::sleep_for(10ms);
  }
  const size_t from = states.size();
  // Two seconds: 40 deadline periods of the dead instance.
  const size_t at_least = from + 300;  // 200 Hz loop: 2 s is ~400 states
  ASSERT_TRUE(eventually([&] { return states.size() >= at_least; }, 20s)) << logs();
  EXPECT_EQ(not_running(states.all(), from), 0u)
      << "the controller stopped for a source it does not follow\n"
      << logs();
}

TEST_F(LoopTest, AStrayFirstSourceIsReleasedAndTheTrackerThenDrives) {
  cdds::Participant participant(options());
  Collector<cdds::ElbowCommandTopic> commands(participant);
  Collector<cdds::ControllerStateTopic> states(participant);
  cdds::Writer<cdds::TrunkAngleTopic> stray(participant);
  auto controller = start_controller();
  ASSERT_TRUE(eventually([&] { return stray.matched() > 0 && states.size() > 0; }, 20s)) << logs();
  // The stray source is heard first (upright: it never moves the elbow), then goes quiet.
  for (uint64_t i = 1; i <= 30; ++i) {
    stray.write(angle("replay", i, 0.0));
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& s : states.all())
          if (s.input_sequence_number() >= 25) return true;  // the stray source was followed
        return false;
      },
      10s))
      << logs();
  // The real tracker: once the stray one has been silent past deadline + release (1.05 s), it
  // is followed and drives the elbow.
  auto tracker = start_tracker({"--sim", "--profile", "sine"});
  EXPECT_TRUE(eventually(
      [&] {
        for (const auto& c : commands.all())
          if (driven(c)) return true;
        return false;
      },
      20s))
      << "the real tracker never drove the elbow\n"
      << logs();
}

TEST_F(LoopTest, AWriterCopyingTheTrackersSourceIdDoesNotMoveTheElbow) {
  cdds::Participant participant(options());
  Collector<cdds::ElbowStateTopic> elbow(participant);
  Collector<cdds::ElbowCommandTopic> commands(participant);
  Collector<cdds::TrunkAngleTopic> angles(participant);  // the tracker's (and the copies)
  cdds::Writer<cdds::TrunkAngleTopic> copycat(participant);
  auto controller = start_controller();
  // The participant stands still (the tracker's "still" profile).
  auto tracker = start_tracker({"--sim", "--profile", "still"});
  ASSERT_TRUE(eventually([&] { return angles.size() > 20 && elbow.size() > 20; }, 20s)) << logs();
  ASSERT_TRUE(eventually([&] { return copycat.matched() > 0; }, 10s));
  const std::string source = angles.all().back().source_id();
  const double flexion_before = elbow.all().back().flexion_deg();
  const size_t from = commands.size();
  // Two seconds of a 40 deg lean under the tracker's own source id, interleaved with the
  // tracker's samples and on its clock (1 ms after each of its samples), so that the law would
  // take them for one consistent stream.
  uint64_t last_copied = 0;
  const int64_t until = ceac::util::monotonic_ns() + 2'000'000'000;
  while (ceac::util::monotonic_ns() < until) {
    const auto all = angles.all();
    for (const auto& a : all) {
      if (a.source_id() != source || a.sequence_number() <= last_copied) continue;
      last_copied = a.sequence_number();
      msg::TrunkAngle forged = a;
      forged.device_time_s(a.device_time_s() + 0.001);
      forged.phi_deg(40.0);
      copycat.write(forged);
    }
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_TRUE(eventually([&] { return commands.size() > from + 100; }, 10s));
  const auto all = commands.all();
  for (size_t i = from; i < all.size(); ++i)
    ASSERT_EQ(all[i].extension_velocity_deg_s(), 0.0) << "command " << i << "\n" << logs();
  EXPECT_NEAR(elbow.all().back().flexion_deg(), flexion_before, 0.5);
}
