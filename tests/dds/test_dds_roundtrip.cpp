// A real Fast DDS round trip between two participants on loopback, with a deadline QoS whose
// missed-deadline callbacks fire on both sides once the writer stops.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/monitor.hpp"
#include "dds_support.hpp"
#include "support.hpp"

namespace cdds = ceac::dds;
namespace msg = ceac::msg;
using namespace std::chrono_literals;
using ceac::test::participant_options;

TEST(DdsRoundTrip, SamplesArriveAndDeadlineMissFiresWhenTheWriterStops) {
  cdds::Participant pub(participant_options("pub")), sub(participant_options("sub"));
  cdds::EndpointOptions deadline;
  deadline.deadline_s = 0.05;

  std::atomic<int> received{0};
  std::atomic<double> last_phi{0};
  std::atomic<uint32_t> reader_missed{0};
  std::atomic<uint32_t> writer_missed{0};
  cdds::Reader<cdds::TrunkAngleTopic>::Callbacks callbacks;
  callbacks.on_sample = [&](const msg::TrunkAngle& s, const cdds::fdds::SampleInfo&) {
    last_phi = s.phi_deg();
    ++received;
  };
  callbacks.on_deadline_missed = [&](uint32_t total) { reader_missed = total; };
  cdds::Reader<cdds::TrunkAngleTopic> reader(sub, callbacks, deadline, "test/roundtrip/angle");
  cdds::Writer<cdds::TrunkAngleTopic> writer(pub, deadline, "test/roundtrip/angle",
                                             [&](uint32_t total) { writer_missed = total; });

  ASSERT_TRUE(
      ceac::test::eventually([&] { return writer.matched() > 0 && reader.matched() > 0; }, 10s))
      << "participants did not discover each other on loopback";

  msg::TrunkAngle sample;
  sample.source_id("test");
  sample.valid(true);
  for (int i = 0; i < 40; ++i) {
    sample.sequence_number(i);
    sample.phi_deg(i * 0.5);
    EXPECT_TRUE(writer.write(sample));
    std::this_thread::sleep_for(10ms);  // 100 Hz, well inside the 50 ms deadline
  }
  ASSERT_TRUE(ceac::test::eventually([&] { return received.load() >= 35; }, 2s)) << received.load();
  EXPECT_DOUBLE_EQ(last_phi.load(), 19.5);
  const uint32_t missed_while_writing = reader_missed.load();

  // The writer stops: both sides report missed deadlines within a few periods.
  ASSERT_TRUE(
      ceac::test::eventually([&] { return reader_missed.load() > missed_while_writing; }, 2s));
  ASSERT_TRUE(ceac::test::eventually([&] { return writer_missed.load() > 0; }, 2s));
  EXPECT_GE(reader.counters().deadline_missed.load(), 1u);
  EXPECT_EQ(missed_while_writing, 0u);
}

// A reliable topic recorded by the logger (task state, 64 deep) under a lossy link: a lost
// datagram is repaired only after the reader hears a heartbeat. At Fast DDS's default period
// (3 s) the writer had long dropped the sample from its history, and the recording had a gap
// (seen once in CI: 34 of 1191 task states; 16 deep then). The table's writers beat every 100 ms.
// The writer's participant drops every 8th DATA message (test_UDPv4Transport), repairs included.
TEST(DdsRoundTrip, AReliableWritersLostSamplesAreRepairedWithinItsHistory) {
  namespace f = cdds::fdds;
  // Both participants are in this process: without this, Fast DDS hands samples over in
  // memory and the lossy transport is never on their way.
  using eprosima::fastrtps::xmlparser::XMLProfileManager;
  const auto library = XMLProfileManager::library_settings();
  auto no_intraprocess = library;
  no_intraprocess.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  XMLProfileManager::library_settings(no_intraprocess);
  struct Restore {
    eprosima::fastrtps::LibrarySettingsAttributes settings;
    ~Restore() { XMLProfileManager::library_settings(settings); }
  } restore{library};
  cdds::Participant sub(participant_options("repair-sub"));
  using Topic = cdds::TaskStateTopic;
  const char* name = "test/repair/state";
  std::mutex mutex;
  std::set<uint64_t> got;
  cdds::Reader<Topic> reader(
      sub,
      [&](const msg::TaskState& s, const f::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        got.insert(s.request_id());
      },
      {}, name);

  // The writer's participant: the platform's loopback set-up on a lossy transport.
  auto lossy = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
  lossy->interfaceWhiteList.emplace_back("127.0.0.1");
  std::atomic<uint64_t> data_messages{0}, dropped{0};
  std::atomic<bool> lossy_now{false};
  lossy->drop_data_messages_filter_ = [&](eprosima::fastrtps::rtps::CDRMessage_t&) {
    const bool drop = lossy_now && ++data_messages % 8 == 0;
    dropped += drop;
    return drop;
  };
  cdds::ParticipantOptions lossy_options = participant_options("repair-pub");
  lossy_options.loopback_transport = lossy;
  cdds::Participant pub(lossy_options);
  // The QoS every platform writer of the topic gets (table path: no profile is loaded).
  cdds::Writer<Topic> writer(pub, {}, name);
  // Both sides matched: a volatile writer sends nothing to a reader it has not matched yet.
  ASSERT_TRUE(
      ceac::test::eventually([&] { return reader.matched() > 0 && writer.matched() > 0; }, 10s));

  lossy_now = true;
  constexpr uint64_t kSamples = 200;  // 100 Hz for 2 s: 3 histories of 64
  msg::TaskState state;
  for (uint64_t i = 1; i <= kSamples; ++i) {
    state.request_id(i);
    EXPECT_TRUE(writer.write(state));
    std::this_thread::sleep_for(10ms);
  }
  const bool all = ceac::test::eventually(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return got.size() == kSamples;
      },
      3s);
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_GE(dropped.load(), 20u) << "the link was not lossy";
  std::string missing;
  for (uint64_t i = 1; i <= kSamples; ++i)
    if (got.count(i) == 0) missing += " " + std::to_string(i);
  EXPECT_TRUE(all) << got.size() << " of " << kSamples << " samples, " << dropped.load()
                   << " datagrams dropped; missing:" << missing;
}

TEST(DdsRoundTrip, HeartbeatsCarryStatusAndCounters) {
  cdds::Participant a(participant_options("svc")), b(participant_options("monitor"));
  std::atomic<int> beats{0};
  std::atomic<bool> saw_counter{false};
  std::atomic<bool> saw_degraded{false};
  cdds::Reader<cdds::HeartbeatTopic> reader(
      b, [&](const msg::Heartbeat& h, const cdds::fdds::SampleInfo&) {
        if (h.service() != "test-svc") return;
        ++beats;
        for (const auto& c : h.counters())
          if (c.name() == "rejected_nan" && c.value() == 3) saw_counter = true;
        if (h.status() == msg::SERVICE_DEGRADED && h.detail() == "no input") saw_degraded = true;
      });
  cdds::HealthReporter health(a, "test-svc", 0.05);
  health.set_counter("rejected_nan", 3);
  health.set_status(msg::SERVICE_DEGRADED, "no input");
  ASSERT_TRUE(
      ceac::test::eventually([&] { return saw_counter && saw_degraded && beats > 3; }, 10s));
}

TEST(DdsHealth, InputHealthKeepsTheStartStatusThenReportsFlowingAndQuietOnChanges) {
  cdds::Participant a(participant_options("svc-input"));
  cdds::HealthReporter health(a, "test-input", 10.0);  // no periodic beat during the test
  ASSERT_TRUE(ceac::test::eventually([&] { return health.beats() >= 1; }, 5s));  // the first one
  health.set_status(msg::SERVICE_OK, "waiting");
  cdds::InputHealth input(health, "flowing", "quiet", 500);
  const uint64_t changes0 = health.status_changes();
  input.update(0, 1000);  // nothing received yet: the start-up status stays
  EXPECT_EQ(health.status(), msg::SERVICE_OK);
  EXPECT_EQ(health.status_changes(), changes0);
  input.update(900, 1000);  // a sample 100 ns ago: flowing, one change
  EXPECT_EQ(health.status(), msg::SERVICE_OK);
  EXPECT_EQ(health.status_changes(), changes0 + 1);
  input.update(950, 1100);  // still flowing: no change
  EXPECT_EQ(health.status_changes(), changes0 + 1);
  input.update(950, 1500);  // 550 ns without a sample: quiet
  EXPECT_EQ(health.status(), msg::SERVICE_DEGRADED);
  EXPECT_EQ(health.status_changes(), changes0 + 2);
  input.update(1600, 1700);  // back
  EXPECT_EQ(health.status(), msg::SERVICE_OK);
  EXPECT_EQ(health.status_changes(), changes0 + 3);
  // Each change is published by the heartbeat thread (the periodic beat is 10 s away).
  const uint64_t beats_now = health.beats();
  health.set_status(msg::SERVICE_FAULT, "changed");
  EXPECT_TRUE(ceac::test::eventually([&] { return health.beats() > beats_now; }, 5s));
}

// A heartbeat write that never returns (a blocked transport, a reliable writer waiting on a
// reader that never reads) must not stall whoever reports health: the callers only touch memory.
TEST(DdsHealth, ABlockedHeartbeatWriteNeverBlocksTheCaller) {
  // The sink blocks until the test releases it (at most 30 s, so a failure cannot hang ctest).
  std::mutex gate;
  std::condition_variable released_cv;
  bool released = false;
  auto release = [&] {
    {
      std::lock_guard<std::mutex> lock(gate);
      released = true;
    }
    released_cv.notify_all();
  };
  std::atomic<int> entered{0};
  std::atomic<uint64_t> loop_counter{0};
  {
    cdds::HealthReporter health(
        [&](const msg::Heartbeat&) {
          ++entered;
          std::unique_lock<std::mutex> lock(gate);
          released_cv.wait_for(lock, 30s, [&] { return released; });
        },
        "blocked-svc", 0.001);
    health.add_counter_source("iterations", &loop_counter);
    if (!ceac::test::eventually([&] { return entered.load() >= 1; }, 5s)) {
      release();
      FAIL() << "the heartbeat thread never published";
    }
    // The heartbeat thread is now stuck inside its write. A 1 kHz loop's worth of reports:
    for (int i = 0; i < 1000; ++i) {
      loop_counter.fetch_add(1);
      health.set_counter("stops", static_cast<uint64_t>(i));
      health.add_counter("reseeds");
      health.set_status(i % 2 ? msg::SERVICE_OK : msg::SERVICE_DEGRADED, i % 2 ? "a" : "b");
    }
    // Every call returned while the write was still blocked (had one waited, the loop above
    // would never have finished); nothing else was published meanwhile.
    EXPECT_EQ(entered.load(), 1);
    EXPECT_EQ(health.beats(), 0u);
    EXPECT_EQ(health.status_changes(), 1000u);
    // The changes wait in a bounded queue, not in memory that grows with the stall.
    EXPECT_EQ(health.status_changes_dropped(), 1000u - cdds::HealthReporter::kMaxPendingChanges);
    release();  // the transport recovers: the beats resume
    EXPECT_TRUE(ceac::test::eventually([&] { return health.beats() >= 3; }, 5s));
  }
}

// A fault that clears before the heartbeat thread wakes (a disk full for one batch, then a
// smaller batch fits) must still reach the monitors: every change is a beat of its own, in
// order. While the writer is stalled the faults are kept over the other changes.
TEST(DdsHealth, AFaultThatClearsAtOnceIsStillPublishedInOrder) {
  std::mutex gate;
  std::condition_variable released_cv;
  bool released = false;
  std::vector<std::pair<msg::ServiceStatus, std::string>> published;
  std::atomic<int> entered{0};
  {
    cdds::HealthReporter health(
        [&](const msg::Heartbeat& beat) {
          ++entered;
          std::unique_lock<std::mutex> lock(gate);
          released_cv.wait_for(lock, 30s, [&] { return released; });
          published.emplace_back(beat.status(), beat.detail());
        },
        "flicker-svc", 10.0);  // one periodic beat now, the next 10 s away
    ASSERT_TRUE(ceac::test::eventually([&] { return entered.load() >= 1; }, 5s));
    health.set_status(msg::SERVICE_FAULT, "disk full");
    health.set_status(msg::SERVICE_OK, "writes succeed again");
    for (int i = 0; i < 40; ++i)  // more flicker than the queue holds: the fault survives
      health.set_status(i % 2 ? msg::SERVICE_OK : msg::SERVICE_DEGRADED, std::to_string(i));
    {
      std::lock_guard<std::mutex> lock(gate);
      released = true;
    }
    released_cv.notify_all();
    ASSERT_TRUE(ceac::test::eventually(
        [&] {
          std::lock_guard<std::mutex> lock(gate);
          return published.size() >= 1 + cdds::HealthReporter::kMaxPendingChanges;
        },
        5s));
    std::lock_guard<std::mutex> lock(gate);
    ASSERT_GE(published.size(), 2u);
    EXPECT_EQ(published[1].first, msg::SERVICE_FAULT);  // first change first
    EXPECT_EQ(published[1].second, "disk full");
    EXPECT_EQ(published[1 + cdds::HealthReporter::kMaxPendingChanges - 1].second, "39")
        << "the newest change is published last";
    EXPECT_EQ(health.status(), msg::SERVICE_OK);
  }
}

TEST(DdsParticipant, BadDomainOrProfileIsAClearError) {
  cdds::ParticipantOptions o = participant_options("bad");
  o.domain_id = 500;
  try {
    cdds::Participant p(o);
    FAIL() << "accepted domain 500";
  } catch (const cdds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("500"), std::string::npos);
  }
  o = participant_options("bad");
  o.profiles_file = "/nonexistent/profiles.xml";
  EXPECT_THROW(cdds::Participant{o}, cdds::DdsError);
}

// A process that writes and reads one keyed type (the controller: its heartbeat, and the other
// controllers') computes instance keys on two threads with the one type object its participant
// registered. Unguarded, fastddsgen's shared key buffer and MD5 state mix the two keys.
TEST(DdsParticipant, AKeyedTypesKeyIsRightWhenTwoThreadsComputeIt) {
  cdds::Participant p(participant_options("keys"));
  cdds::fdds::Topic* topic = p.topic<cdds::HeartbeatTopic::pubsub>("test/keys/heartbeat");
  cdds::fdds::TypeSupport type = p.native()->find_type(topic->get_type_name());
  ASSERT_NE(type.get(), nullptr);
  // Keys longer than 16 bytes, so that each one is hashed (MD5) as well as serialised.
  std::array<msg::Heartbeat, 2> beats;
  beats[0].service("ceac-controller-on-the-prosthesis");
  beats[1].service("ceac-tracker-on-the-lab-laptop-0123456789");
  std::array<eprosima::fastrtps::rtps::InstanceHandle_t, 2> expected;
  for (size_t i = 0; i < 2; ++i) ASSERT_TRUE(type.get_key(&beats[i], &expected[i]));
  ASSERT_NE(expected[0], expected[1]);

  std::array<std::atomic<int>, 2> wrong{};
  std::atomic<bool> go{false};
  auto compute = [&](size_t i) {
    while (!go) std::this_thread::yield();
    for (int n = 0; n < 20000; ++n) {
      eprosima::fastrtps::rtps::InstanceHandle_t handle;
      if (!type.get_key(&beats[i], &handle) || handle != expected[i]) ++wrong[i];
    }
  };
  std::thread a(compute, 0), b(compute, 1);
  go = true;
  a.join();
  b.join();
  EXPECT_EQ(wrong[0].load(), 0);
  EXPECT_EQ(wrong[1].load(), 0);
}

namespace {
template <typename TopicT>
void expect_profile_matches_table(cdds::Participant& p) {
  namespace f = cdds::fdds;
  f::DataWriterQos w;
  ASSERT_EQ(p.publisher()->get_datawriter_qos_from_profile(TopicT::name, w),
            ceac::dds::ReturnCode_t::RETCODE_OK)
      << TopicT::name;
  const auto& t = TopicT::qos;
  EXPECT_EQ(w.reliability().kind == f::RELIABLE_RELIABILITY_QOS, t.reliable) << TopicT::name;
  EXPECT_EQ(w.durability().kind == f::TRANSIENT_LOCAL_DURABILITY_QOS, t.transient_local)
      << TopicT::name;
  if (t.history_depth == 0) {
    EXPECT_EQ(w.history().kind, f::KEEP_ALL_HISTORY_QOS) << TopicT::name;
  } else {
    EXPECT_EQ(w.history().depth, t.history_depth) << TopicT::name;
  }
  if (t.deadline_s > 0) {
    EXPECT_NEAR(w.deadline().period.seconds + w.deadline().period.nanosec * 1e-9, t.deadline_s,
                1e-9)
        << TopicT::name;
  } else {
    EXPECT_EQ(w.deadline().period, eprosima::fastrtps::c_TimeInfinite) << TopicT::name;
  }
  f::DataReaderQos r;
  ASSERT_EQ(p.subscriber()->get_datareader_qos_from_profile(TopicT::name, r),
            ceac::dds::ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(r.reliability().kind, w.reliability().kind) << TopicT::name;
  EXPECT_EQ(w.data_sharing().kind(), f::OFF) << TopicT::name;
  EXPECT_EQ(r.data_sharing().kind(), f::OFF) << TopicT::name;
}
}  // namespace

TEST(DdsProfiles, ShippedProfilesParseAndTheirTopicQosIsTheTable) {
  auto* factory = cdds::fdds::DomainParticipantFactory::get_instance();
  for (const char* file :
       {"deploy/profiles/laptop.xml", "deploy/profiles/pi.xml", "deploy/profiles/sim.xml"})
    ASSERT_EQ(factory->load_XML_profiles_file(ceac::test::source(file)),
              ceac::dds::ReturnCode_t::RETCODE_OK)
        << file;
  cdds::ParticipantOptions o = participant_options("from-profile");
  o.profile = "ceac_sim";
  cdds::Participant from_xml(o);
  expect_profile_matches_table<cdds::TrackerPoseTopic>(from_xml);
  expect_profile_matches_table<cdds::TrunkAngleTopic>(from_xml);
  expect_profile_matches_table<cdds::TrackerCommandTopic>(from_xml);
  expect_profile_matches_table<cdds::ElbowCommandTopic>(from_xml);
  expect_profile_matches_table<cdds::ElbowStateTopic>(from_xml);
  expect_profile_matches_table<cdds::ControllerStateTopic>(from_xml);
  expect_profile_matches_table<cdds::ControllerParametersTopic>(from_xml);
  expect_profile_matches_table<cdds::HeartbeatTopic>(from_xml);
  expect_profile_matches_table<cdds::MocapFrameTopic>(from_xml);
  expect_profile_matches_table<cdds::TaskCommandTopic>(from_xml);
  expect_profile_matches_table<cdds::TaskStateTopic>(from_xml);
  expect_profile_matches_table<cdds::SessionEventTopic>(from_xml);

  // The profile's 50 ms deadline is what a reader gets by default; an explicit "none" from the
  // code (the controller's trunk reader) wins over it.
  using Trunk = cdds::TrunkAngleTopic;
  const auto profile_reader = cdds::reader_qos(from_xml, Trunk::name, Trunk::qos, {});
  EXPECT_NEAR(
      profile_reader.deadline().period.seconds + profile_reader.deadline().period.nanosec * 1e-9,
      Trunk::qos.deadline_s, 1e-9);
  cdds::EndpointOptions no_deadline;
  no_deadline.deadline_s = 0.0;
  EXPECT_EQ(cdds::reader_qos(from_xml, Trunk::name, Trunk::qos, no_deadline).deadline().period,
            eprosima::fastrtps::c_TimeInfinite);

  // A participant from the sim profile talks to one with the built-in loopback set-up.
  cdds::Participant built_in(participant_options("built-in"));
  std::atomic<int> received{0};
  cdds::Reader<cdds::TaskStateTopic> reader(
      built_in, [&](const msg::TaskState&, const cdds::fdds::SampleInfo&) { ++received; }, {},
      "test/profile/state");
  cdds::Writer<cdds::TaskStateTopic> writer(from_xml, {}, "test/profile/state");
  ASSERT_TRUE(ceac::test::eventually([&] { return writer.matched() > 0; }, 10s));
  msg::TaskState s;
  s.trial_id("t1");
  for (int i = 0; i < 5; ++i) writer.write(s);
  EXPECT_TRUE(
      ceac::test::eventually([&] { return received.load() == 5; }, 5s));  // reliable: all of them
}

namespace {
// Fast DDS's shared-memory files: SHM transport segments and ports, data-sharing segments.
std::set<std::string> fast_dds_shared_memory() {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("fastrtps_", 0) == 0 || n.rfind("fast_datasharing_", 0) == 0 ||
        n.rfind("sem.fastrtps_", 0) == 0)
      names.insert(n);
  }
  return names;
}
}  // namespace

// A peer killed while holding one of Fast DDS 2.9's shared-memory mutexes makes a healthy process
// terminate (docs/deployment.md, "Transports"), so the platform uses neither the SHM transport
// nor data sharing. ElbowCommand is a plain type, which Fast DDS would put on data sharing by
// default.
TEST(DdsTransport, SamplesFlowOverLoopbackUdpWithoutSharedMemory) {
  const auto before = fast_dds_shared_memory();
  cdds::Participant pub(participant_options("udp-pub")), sub(participant_options("udp-sub"));
  const auto qos = pub.native()->get_qos();
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  ASSERT_FALSE(qos.transport().user_transports.empty());
  for (const auto& t : qos.transport().user_transports)
    EXPECT_NE(std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t),
              nullptr)
        << "a transport other than UDPv4";

  std::atomic<int> received{0};
  cdds::Reader<cdds::ElbowCommandTopic> reader(
      sub, [&](const msg::ElbowCommand&, const cdds::fdds::SampleInfo&) { ++received; }, {},
      "test/transport/command");
  cdds::Writer<cdds::ElbowCommandTopic> writer(pub, {}, "test/transport/command");
  EXPECT_EQ(writer.native()->get_qos().data_sharing().kind(), cdds::fdds::OFF);
  EXPECT_EQ(reader.native()->get_qos().data_sharing().kind(), cdds::fdds::OFF);
  ASSERT_TRUE(ceac::test::eventually([&] { return writer.matched() > 0; }, 10s));
  msg::ElbowCommand c;
  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        writer.write(c);
        std::this_thread::sleep_for(5ms);
        return received.load() >= 5;
      },
      5s));

  // Nothing of ours appeared in /dev/shm (every test process uses the same set-up, so a parallel
  // test adds nothing either).
  std::vector<std::string> created;
  for (const auto& n : fast_dds_shared_memory())
    if (!before.count(n)) created.push_back(n);
  EXPECT_TRUE(created.empty()) << created.size() << " new shared-memory files, e.g. "
                               << (created.empty() ? "" : created.front());
}

// `ceac monitor` subscribes to every topic of the table (docs/topics.md is its human-readable
// copy): a topic added to the table but not to the monitor would be invisible to loop health.
TEST(DdsMonitor, WatchesEveryTopicOfTheTable) {
  std::ifstream doc(std::string(CEAC_SOURCE_DIR) + "/docs/topics.md");
  ASSERT_TRUE(doc) << "docs/topics.md not found";
  std::set<std::string> documented;
  const std::regex row(R"(^\| `(ceac/[a-z/_]+)` \|)");
  for (std::string line; std::getline(doc, line);) {
    std::smatch m;
    if (std::regex_search(line, m, row)) documented.insert(m[1]);
  }
  ASSERT_GE(documented.size(), 10u) << "the topic table in docs/topics.md was not parsed";

  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant);
  std::set<std::string> watched;
  for (const auto& t : monitor.topics()) watched.insert(t.topic);
  for (const auto& name : documented) EXPECT_TRUE(watched.count(name)) << name << " is not watched";
  for (const auto& name : watched)
    EXPECT_TRUE(documented.count(name)) << name << " is not documented";
}
