// `ceac monitor` warns while the logger reports a gap in progress (issue 17): its heartbeat
// counter silent_streams > 0 (docs/recording.md "Gap records"), and stops when it is 0 again.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/monitor.hpp"
#include "dds_support.hpp"
#include "support.hpp"

namespace cdds = ceac::dds;
using ceac::test::participant_options;

namespace {

bool warns_of_gap(const cdds::Monitor& monitor, const std::string& count) {
  for (const auto& w : monitor.warnings())
    if (w.find(": " + count + " stream(s) silent beyond their gap threshold") != std::string::npos)
      return true;
  return false;
}

TEST(MonitorRecording, WarnsWhileTheLoggerHasSilentStreams) {
  cdds::Participant logger_participant(participant_options("fake-logger"));
  cdds::HealthReporter logger(logger_participant, "ceac-logger", 0.1);
  logger.set_status(ceac::msg::SERVICE_OK, "recording");
  logger.set_counter("silent_streams", 0);
  cdds::Participant participant(participant_options("monitor"));
  cdds::MonitorOptions o;
  o.probe_clocks = false;
  cdds::Monitor monitor(participant, o);
  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        for (const auto& s : monitor.services())
          if (s.service == "ceac-logger" && s.counters.count("silent_streams")) return true;
        return false;
      },
      std::chrono::seconds(10)));
  EXPECT_FALSE(warns_of_gap(monitor, "0"));
  logger.set_counter("silent_streams", 2);
  EXPECT_TRUE(
      ceac::test::eventually([&] { return warns_of_gap(monitor, "2"); }, std::chrono::seconds(5)));
  logger.set_counter("silent_streams", 0);
  EXPECT_TRUE(
      ceac::test::eventually([&] { return !warns_of_gap(monitor, "2"); }, std::chrono::seconds(5)));
}

// An independent probe (19 Dec): the rate column kept a dead topic's mean rate (trunk/angle at
// 90 Hz six seconds after the tracker was killed).
TEST(MonitorTopics, ASilentTopicHasNoRate) {
  cdds::Participant writer_participant(participant_options("fake-tracker"));
  cdds::Writer<cdds::TrunkAngleTopic> writer(writer_participant);
  cdds::Participant participant(participant_options("monitor"));
  cdds::MonitorOptions o;
  o.probe_clocks = false;
  cdds::Monitor monitor(participant, o);
  auto rate = [&] {
    for (const auto& t : monitor.topics())
      if (t.topic == cdds::TrunkAngleTopic::name) return t.rate_hz;
    return -1.0;
  };
  std::atomic<bool> writing{true};
  std::thread feed([&] {
    ceac::msg::TrunkAngle a;
    while (writing) {
      writer.write(a);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  const bool flowing =
      ceac::test::eventually([&] { return rate() > 30.0; }, std::chrono::seconds(10));
  writing = false;
  feed.join();
  ASSERT_TRUE(flowing) << rate();
  EXPECT_TRUE(ceac::test::eventually([&] { return rate() == 0.0; }, std::chrono::seconds(5)))
      << rate();
}

}  // namespace
