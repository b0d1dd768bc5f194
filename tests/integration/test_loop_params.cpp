// Live parameters: invalid ones are refused and reported, never applied; valid ones take effect.
#include <cmath>

#include "loop_fixture.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {
/// The newest controller state that answers parameter request `id`, if one arrived.
std::optional<ceac::msg::ControllerState> last_for(
    const Collector<cdds::ControllerStateTopic>& states, uint64_t id) {
  const auto all = states.all();
  for (auto it = all.rbegin(); it != all.rend(); ++it)
    if (it->parameters_request_id() == id) return *it;
  return std::nullopt;
}
}  // namespace

TEST_F(LoopTest, InvalidLiveParametersAreRefusedValidOnesTakeEffect) {
  cdds::Participant participant(options());
  Collector<cdds::ControllerStateTopic> states(participant);
  cdds::Writer<cdds::ControllerParametersTopic> params(participant);
  auto controller = start_controller();
  auto tracker = start_tracker({"--sim", "--profile", "still"});
  ASSERT_TRUE(eventually([&] { return params.matched() > 0 && states.size() > 10; }, 10s))
      << logs();

  ceac::msg::ControllerParameters bad;
  bad.request_id(1);
  bad.mode("ceac");
  bad.deadzone_deg(2.0);
  bad.cutoff_hz(-1.0);
  bad.gain_per_s(3.0);
  params.write(bad);
  ASSERT_TRUE(eventually([&] { return last_for(states, 1).has_value(); }, 5s)) << logs();
  auto s = *last_for(states, 1);
  EXPECT_FALSE(s.parameters_accepted());
  EXPECT_NE(s.parameters_message().find("cutoff_hz"), std::string::npos) << s.parameters_message();
  EXPECT_DOUBLE_EQ(s.cutoff_hz(), 0.1);  // unchanged

  ceac::msg::ControllerParameters bad_mode = bad;
  bad_mode.request_id(2);
  bad_mode.cutoff_hz(0.2);
  bad_mode.mode("turbo");
  params.write(bad_mode);
  ASSERT_TRUE(eventually([&] { return last_for(states, 2).has_value(); }, 5s)) << logs();
  s = *last_for(states, 2);
  EXPECT_FALSE(s.parameters_accepted());
  EXPECT_NE(s.parameters_message().find("turbo"), std::string::npos);
  EXPECT_DOUBLE_EQ(s.cutoff_hz(), 0.1);
  EXPECT_EQ(s.mode(), "ceac");

  ceac::msg::ControllerParameters good;
  good.request_id(3);
  good.mode("ccc");
  good.deadzone_deg(1.0);
  good.cutoff_hz(0.2);
  good.gain_per_s(2.5);
  params.write(good);
  ASSERT_TRUE(eventually([&] { return last_for(states, 3).has_value(); }, 5s)) << logs();
  std::this_thread::sleep_for(50ms);
  s = *last_for(states, 3);
  EXPECT_TRUE(s.parameters_accepted()) << s.parameters_message();
  EXPECT_EQ(s.mode(), "ccc");
  EXPECT_DOUBLE_EQ(s.deadzone_deg(), 1.0);
  EXPECT_DOUBLE_EQ(s.cutoff_hz(), 0.2);
  EXPECT_DOUBLE_EQ(s.gain_per_s(), 2.5);
  EXPECT_NE(read_file(dir_.file("controller.log")).find("refused"), std::string::npos);
}

// Issue 16, finding 4: gain 1000 with zeta 0, and zeta 1e300, were applied by the running
// controller. Values outside the configured live bounds are refused with the reason.
TEST_F(LoopTest, LiveParametersOutsideTheBoundsAreRefused) {
  cdds::Participant participant(options());
  Collector<cdds::ControllerStateTopic> states(participant);
  cdds::Writer<cdds::ControllerParametersTopic> params(participant);
  auto controller = start_controller();
  auto tracker = start_tracker({"--sim", "--profile", "still"});
  ASSERT_TRUE(eventually([&] { return params.matched() > 0 && states.size() > 10; }, 10s))
      << logs();
  struct Case {
    double zeta, fc, lambda;
    const char* named;
  };
  const Case cases[] = {{0.0, 0.1, 1000.0, "gain_per_s"}, {1e300, 0.1, 3.0, "deadzone_deg"}};
  uint64_t id = 10;
  for (const auto& c : cases) {
    ceac::msg::ControllerParameters p;
    p.request_id(++id);
    p.mode("ceac");
    p.deadzone_deg(c.zeta);
    p.cutoff_hz(c.fc);
    p.gain_per_s(c.lambda);
    params.write(p);
    ASSERT_TRUE(eventually([&] { return last_for(states, id).has_value(); }, 5s)) << logs();
    const auto s = *last_for(states, id);
    EXPECT_FALSE(s.parameters_accepted()) << c.named;
    EXPECT_NE(s.parameters_message().find(c.named), std::string::npos) << s.parameters_message();
    EXPECT_DOUBLE_EQ(s.gain_per_s(), 3.0);
    EXPECT_DOUBLE_EQ(s.deadzone_deg(), 2.0);
  }
}
