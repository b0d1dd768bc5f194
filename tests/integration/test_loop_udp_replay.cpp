// UDP poses in -> elbow commands out, through the real tracker and controller processes, matching
// `ceac replay` on the same samples.
#include <cmath>
#include <map>

#include "loop_fixture.hpp"
#include "util/csv.hpp"

using namespace ceac::test;

TEST_F(LoopTest, UdpPosesInElbowCommandsOutMatchTheOfflineReplay) {
  cdds::Participant participant(options());
  Collector<cdds::ControllerStateTopic> states(participant);
  Collector<cdds::ElbowCommandTopic> commands(participant);
  // A generous input deadline: this test is about the numbers, not about stalls of a loaded CI.
  auto controller = start_controller({"--deadline", "0.5"});
  auto tracker = start_tracker({"--source", "udp", "--port", std::to_string(udp_port())});
  ASSERT_TRUE(eventually([&] { return states.matched() > 0 && states.size() > 10; },
                         std::chrono::seconds(10)))
      << logs();

  // Upright, then lean forward and back: the elbow extends, then flexes.
  UdpSender udp(udp_port());
  std::ostringstream csv;
  csv << "t,qw,qx,qy,qz\n";
  csv.precision(12);
  const double rate = 100.0;
  int sent = 0;
  auto send = [&](double phi) {
    const double t = 10.0 + sent / rate;  // the tracker PC's own clock
    udp.send(row(static_cast<uint64_t>(sent), t, phi));
    const double h = phi * M_PI / 360.0;
    csv << t << "," << std::cos(h) << "," << -std::sin(h) << ",0,0\n";
    ++sent;
    // The stimulus: the tracker PC's 100 Hz stream (not a synchronisation).
    std::this_thread::sleep_for(std::chrono::microseconds(static_cast<int>(1e6 / rate)));
  };
  // Upright rows until the controller consumes them: the tracker -> controller link is matched
  // (the states above only show controller -> test). Rows lost before that are upright too, so
  // the controller's reference starts where the replay's does.
  auto consumed_any = [&] {
    for (const auto& s : states.all())
      if (s.input_sample_time_ns() != 0) return true;
    return false;
  };
  while (!consumed_any() && sent < 2000) send(0.0);
  ASSERT_TRUE(consumed_any()) << "no sample reached the controller in 20 s\n" << logs();
  const int first = sent;  // the profile's first row
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const double u = i / rate;
    send(u < 0.5 ? 0.0
                 : (u < 2.0 ? 15.0 * std::sin(M_PI * (u - 0.5) / 3.0) : 15.0 - 6 * (u - 2.0)));
  }
  // The controller consumed the last row (it always takes the newest sample).
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& s : states.all())
          if (s.input_sequence_number() == static_cast<uint64_t>(sent - 1)) return true;
        return false;
      },
      std::chrono::seconds(5)))
      << "the last sample did not reach the controller\n"
      << logs();
  write_file(dir_.file("same.csv"), csv.str());
  auto r = run(bin("ceac") + " replay --input " + dir_.file("same.csv") + " --output " +
               dir_.file("replay.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto replay = ceac::util::read_csv(dir_.file("replay.csv"));
  const size_t omega_col = *replay.find("omega_deg_s"), phi_col = *replay.find("phi_deg");

  // Every controller iteration that consumed a sample names it: compare with the replay row.
  std::map<uint64_t, ceac::msg::ControllerState> by_input;
  size_t profile_consumed = 0;
  for (const auto& s : states.all())
    if (s.input_sample_time_ns() != 0) by_input[s.input_sequence_number()] = s;
  for (const auto& [seq, s] : by_input) profile_consumed += seq >= static_cast<uint64_t>(first);
  ASSERT_GT(profile_consumed, n * 0.9) << "controller consumed too few samples\n" << logs();
  size_t compared = 0, moving = 0;
  for (const auto& [seq, s] : by_input) {
    ASSERT_LT(seq, replay.rows.size());
    EXPECT_NEAR(s.phi_deg(), replay.number(seq, phi_col), 1e-6) << "sample " << seq;
    EXPECT_NEAR(s.omega_law_deg_s(), replay.number(seq, omega_col), 1e-6) << "sample " << seq;
    if (std::fabs(s.omega_law_deg_s()) > 1.0) ++moving;
    ++compared;
  }
  EXPECT_GT(moving, 50u) << "the profile should have moved the elbow";
  // The command actually applied is the law output, clamped to the actuator maximum.
  for (const auto& c : commands.all())
    EXPECT_LE(std::fabs(c.extension_velocity_deg_s()), 50.0 + 1e-9);
  EXPECT_TRUE(tracker->running() && controller->running()) << logs();
}
