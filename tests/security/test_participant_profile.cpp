// Participants created from a shipped XML profile carry the process's name (they were all
// "RTPSParticipant", so `ceac session --require-logger` with deploy/profiles/sim.xml never found
// the logger), and take the DDS-Security identity whatever profile is loaded.
#include <gtest/gtest.h>

#include <algorithm>

#include "../integration/loop_fixture.hpp"
#include "security/lab_security.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {

cdds::ParticipantOptions from_sim_profile(const std::string& name) {
  cdds::ParticipantOptions o;
  o.domain_id = test_domain();
  o.profiles_file = source("deploy/profiles/sim.xml");
  o.profile = "ceac_sim";
  o.name = name;
  return o;
}

bool has_reader_of(const cdds::Participant& p, const std::string& topic, const std::string& name) {
  const auto readers = p.remote_readers(topic);
  return std::find(readers.begin(), readers.end(), name) != readers.end();
}

}  // namespace

TEST(ParticipantProfile, NamedWhateverProfileIsLoaded) {
  cdds::Participant logger(from_sim_profile("ceac-logger"));
  EXPECT_EQ(logger.native()->get_qos().name().to_string(), "ceac-logger");
  Collector<cdds::HeartbeatTopic> heartbeats(logger);
  auto o = from_sim_profile("ceac-session");
  o.track_discovery = true;
  cdds::Participant session(o);
  EXPECT_TRUE(eventually(
      [&] { return has_reader_of(session, "ceac/health/heartbeat", "ceac-logger"); }, 10s));
}

TEST(ParticipantProfile, SecuredFromAProfile) {
  TempDir d;
  ceac::security::InitOptions lab;
  lab.dir = d.file("lab");
  lab.days = 1;
  ceac::security::init(lab);
  // The profile's transports with the lab's identity (role from the name), against a secured
  // participant on the built-in set-up.
  auto o = from_sim_profile("ceac-logger");
  o.security_dir = lab.dir;
  cdds::Participant logger(o);
  Collector<cdds::HeartbeatTopic> heartbeats(logger);
  auto s = from_sim_profile("ceac-session");
  s.security_dir = lab.dir;
  s.track_discovery = true;
  cdds::Participant session(s);
  EXPECT_TRUE(eventually(
      [&] { return has_reader_of(session, "ceac/health/heartbeat", "ceac-logger"); }, 15s));
  // An unsecured participant on the same profile never sees the secured reader.
  auto plain = from_sim_profile("ceac-monitor");
  plain.track_discovery = true;
  cdds::Participant outsider(plain);
  std::this_thread::sleep_for(2s);  // the absence of an event: give discovery its time
  EXPECT_TRUE(outsider.remote_readers("ceac/health/heartbeat").empty());
}
