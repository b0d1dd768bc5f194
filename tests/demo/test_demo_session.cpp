// The simulated study end to end with the real processes (docs/demo.md): ceac-logger, ceac-tracker
// --source udp, ceac-controller --sim, ceac-task --headless and ceac-sim, then `ceac session --sim`
// on a two-trial protocol (one small-path FAST drawing trial per arm) and `ceac export`.
// Asserts: the session completes; every trial has its trial_start and trial_end in the recording;
// the export has both trial CSVs with rows; nothing was lost between DDS and the store (the
// logger's own `received` counter equals the rows in its database, and every reliable topic's
// samples are in the database, writer by writer, from sequence number 1 with no gap and up to
// the last this process received on DDS); ceac-sim switched its arm from the session events
// (the controller moved the elbow only in the prosthesis trial).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "dds_support.hpp"
#include "recording/codec.hpp"
#include "recording/store.hpp"
#include "security/lab_security.hpp"
#include "sim_stack.hpp"
#include "support.hpp"
#include "util/clock.hpp"

namespace ceac::test {
namespace {

namespace cdds = ceac::dds;
using namespace std::chrono_literals;

std::string guid_of(const cdds::fdds::SampleInfo& info) {
  const auto& g = info.sample_identity.writer_guid();
  std::ostringstream s;
  for (int i = 0; i < 12; ++i)
    s << "0123456789abcdef"[g.guidPrefix.value[i] >> 4]
      << "0123456789abcdef"[g.guidPrefix.value[i] & 15];
  for (int i = 0; i < 4; ++i)
    s << "0123456789abcdef"[g.entityId.value[i] >> 4]
      << "0123456789abcdef"[g.entityId.value[i] & 15];
  return s.str();
}

/// Counts every sample of a reliable topic per writer GUID, with a KEEP_ALL reader as the logger's.
template <typename TopicT>
class Counter {
 public:
  explicit Counter(cdds::Participant& p)
      : reader_(
            p,
            [this](const typename TopicT::type&, const cdds::fdds::SampleInfo& info) {
              std::lock_guard<std::mutex> lock(mutex_);
              const std::string writer = guid_of(info);
              ++per_writer_[writer];
              auto& last = last_seq_[writer];
              last = std::max(last, info.sample_identity.sequence_number().to64long());
            },
            keep_all()) {}
  std::map<std::string, uint64_t> per_writer() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return per_writer_;
  }
  /// The highest writer sequence number this process received, per writer.
  std::map<std::string, uint64_t> last_seq() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_seq_;
  }

 private:
  static cdds::EndpointOptions keep_all() {
    cdds::EndpointOptions o;
    o.history_depth = 0;
    o.deadline_s = 0.0;
    return o;
  }
  mutable std::mutex mutex_;
  std::map<std::string, uint64_t> per_writer_;
  std::map<std::string, uint64_t> last_seq_;
  cdds::Reader<TopicT> reader_;
};

TEST(DemoSession, RecordedAndExportedWithNoSampleLost) {
  TempDir dir;
  // CEAC_TEST_SECURE (ctest's test_demo_session_secure): the same study with DDS-Security, every
  // process and this test's participant on the lab's identities (docs/security.md).
  std::string security_dir;
  if (std::getenv("CEAC_TEST_SECURE") != nullptr) {
    ceac::security::InitOptions lab;
    lab.dir = security_dir = dir.file("security");
    lab.days = 1;
    ceac::security::init(lab);
    // Inherited by every child process. The only test of this executable, and no thread (no DDS
    // participant) exists yet: nothing reads the environment concurrently.
    setenv("CEAC_SECURITY_DIR", security_dir.c_str(), 1);  // NOLINT(concurrency-mt-unsafe)
  }
  const int domain = test_domain(80);
  const std::string d = std::to_string(domain);
  const std::string sessions = dir.file("sessions");
  const std::string session_dir = sessions + "/demo01-demotest";
  write_file(dir.file("protocol.yaml"), two_trial_protocol("demotest", "natural", "FAST", 80));
  write_file(dir.file("task.yaml"), kSmallHeadlessTask);

  cdds::ParticipantOptions o = participant_options("test-demo", domain);
  o.security_dir = security_dir;
  o.security_role = "logger";  // reads every topic, as the logger it checks
  cdds::Participant participant(o);
  Heartbeats heartbeats(participant);
  Counter<cdds::SessionEventTopic> events_on_dds(participant);
  Counter<cdds::TaskCommandTopic> commands_on_dds(participant);
  Counter<cdds::TaskStateTopic> states_on_dds(participant);
  Counter<cdds::ControllerParametersTopic> parameters_on_dds(participant);

  SimStack stack(dir, domain);
  stack.start_logger(session_dir);
  ASSERT_TRUE(eventually([&] { return heartbeats.latest("ceac-logger").has_value(); }, 15s))
      << read_file(dir.file("logger.log"));
  stack.start_services(dir.file("task.yaml"));
  auto logs = [&] { return stack.logs(); };
  ASSERT_TRUE(eventually(
      [&] {
        return heartbeats.latest("ceac-controller").has_value() &&
               heartbeats.latest("ceac-tracker").has_value();
      },
      20s))
      << logs();

  const auto session =
      run(bin("ceac") + " session --protocol " + dir.file("protocol.yaml") +
          " --participant demo01 --stature 1.80 --sim --require-logger --sessions " + sessions +
          " --domain " + d + " --connect-timeout 30 2>" + dir.file("session.log"));
  ASSERT_EQ(session.exit_code, 0) << session.output << logs();

  // ceac-sim: both trials performed, with two arm switches (prosthesis -> natural -> prosthesis).
  ASSERT_TRUE(eventually(
      [&] {
        const auto h = heartbeats.latest("ceac-sim");
        return h && Heartbeats::counter(*h, "trials_ended") == 2;
      },
      5s))
      << logs();
  const auto sim_hb = *heartbeats.latest("ceac-sim");
  EXPECT_EQ(Heartbeats::counter(sim_hb, "arm_switches"), 2u);
  EXPECT_EQ(Heartbeats::counter(sim_hb, "arm_prosthesis"), 1u);
  EXPECT_EQ(Heartbeats::counter(sim_hb, "load_errors"), 0u);

  // Stop the writers first (the task server publishes states as long as it runs), so that the
  // counts of this process and of the logger cover the same samples; then the logger, cleanly:
  // it commits its queue and publishes its final counters (STOPPING).
  stack.stop_services();
  // The logger took what the writers sent before they left: a beat of it published a whole beat
  // period after their exit (its counters are refreshed in between) has nothing queued. (Its
  // "received" keeps growing: it records its own heartbeats.)
  {
    const auto at_exit = heartbeats.latest("ceac-logger");
    ASSERT_TRUE(at_exit.has_value()) << logs();
    EXPECT_TRUE(eventually(
        [&] {
          const auto h = heartbeats.latest("ceac-logger");
          return h && h->sequence_number() >= at_exit->sequence_number() + 2 &&
                 Heartbeats::counter(*h, "queued") == 0;
        },
        10s))
        << "the logger did not settle after the writers stopped";
  }
  stack.logger().kill(SIGINT);
  ASSERT_EQ(stack.logger().wait(10s), 0) << logs();
  ASSERT_TRUE(eventually(
      [&] {
        const auto h = heartbeats.latest("ceac-logger");
        return h && h->status() == msg::SERVICE_STOPPING;
      },
      3s));
  const auto logger_hb = *heartbeats.latest("ceac-logger");
  for (const char* zero : {"lost", "rejected", "dropped_queue_full", "write_errors", "unstored",
                           "serialize_errors", "duplicates", "queued"})
    EXPECT_EQ(Heartbeats::counter(logger_hb, zero), 0u) << zero;

  // ---- the store ----
  recording::StoreReader store(session_dir + "/recording.db");
  EXPECT_EQ(store.integrity_check(), "ok");
  const uint64_t rows = store.count();
  EXPECT_EQ(Heartbeats::counter(logger_hb, "received"), rows);
  EXPECT_EQ(Heartbeats::counter(logger_hb, "committed"), rows);
  EXPECT_GT(store.count(cdds::MocapFrameTopic::name), 600u);  // >= 10 s of 60 Hz frames

  // Reliable topics: per writer, the rows are exactly what this process received on DDS, and the
  // writer's sequence numbers are 1..N without a gap.
  std::map<std::string, std::map<std::string, std::vector<int64_t>>>
      seqs;  // topic -> writer -> seq
  std::vector<msg::SessionEvent> events;
  recording::Codec<cdds::SessionEventTopic> codec;
  store.for_each({}, [&](const recording::TopicRow& t, const recording::Record& r) {
    seqs[t.name][r.writer_guid].push_back(r.seq);
    if (t.name == cdds::SessionEventTopic::name) {
      msg::SessionEvent e;
      EXPECT_TRUE(codec.deserialize(r.payload, e));
      events.push_back(e);
    }
    return true;
  });
  // This process's reader may match a writer later than the logger did and miss its first
  // samples (volatile topics: seen once at load ~5, 1232 of 1256 task states), so the bound is the
  // writer's sequence number: the store holds 1..N of each writer without a gap, N at least the
  // last one seen here, and at least as many rows as this process counted.
  auto check_topic = [&](const char* topic, const auto& counter) {
    SCOPED_TRACE(topic);
    const std::map<std::string, uint64_t> on_dds = counter.per_writer(),
                                          last_on_dds = counter.last_seq();
    EXPECT_FALSE(on_dds.empty());
    std::set<std::string> writers_in_store, writers_on_dds;
    for (auto& [writer, s] : seqs[topic]) {
      std::sort(s.begin(), s.end());
      writers_in_store.insert(writer);
      EXPECT_EQ(s.front(), 1) << writer;
      EXPECT_EQ(s.back(), static_cast<int64_t>(s.size())) << writer << ": a gap";
      const auto seen = on_dds.find(writer);
      if (seen == on_dds.end()) continue;
      EXPECT_GE(s.size(), seen->second) << writer;
      EXPECT_GE(static_cast<uint64_t>(s.back()), last_on_dds.at(writer)) << writer;
    }
    for (const auto& [writer, n] : on_dds) writers_on_dds.insert(writer);
    EXPECT_EQ(writers_in_store, writers_on_dds);
  };
  check_topic(cdds::SessionEventTopic::name, events_on_dds);
  check_topic(cdds::TaskCommandTopic::name, commands_on_dds);
  check_topic(cdds::TaskStateTopic::name, states_on_dds);
  check_topic(cdds::ControllerParametersTopic::name, parameters_on_dds);

  const std::vector<std::string> trials = {"natural-drawing-small-FAST-1",
                                           "prosthesis-drawing-small-FAST-1"};
  using K = contracts::SessionEventKind;
  std::map<std::string, std::vector<std::optional<K>>> kinds;  // trial -> kinds in order
  for (const auto& e : events)
    if (!e.trial_id().empty())
      kinds[e.trial_id()].push_back(contracts::parse_session_event_kind(e.kind()));
  for (const auto& id : trials)
    EXPECT_EQ(kinds[id],
              (std::vector<std::optional<K>>{K::kTrialLoad, K::kTrialStart, K::kTrialEnd}))
        << id;
  ASSERT_GE(events.size(), 2u);
  EXPECT_TRUE(contracts::is(events.front().kind(), K::kSessionStart)) << events.front().kind();
  EXPECT_TRUE(contracts::is(events.back().kind(), K::kSessionEnd)) << events.back().kind();

  // ---- the export ----
  const auto exported = run(bin("ceac") + " export " + session_dir);
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  const auto index = read_csv(session_dir + "/trials.csv");
  ASSERT_EQ(index.size(), 2u) << read_file(session_dir + "/trials.csv");
  for (const auto& id : trials) {
    SCOPED_TRACE(id);
    const std::string file = session_dir + "/trials/" + id + ".csv";
    const std::string text = read_file(file);
    ASSERT_EQ(text.rfind("t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target", 0), 0u)
        << text.substr(0, 200);
    const auto frames = read_csv(file);
    EXPECT_GT(frames.size(), 120u);  // > 2 s at 60 Hz
    // The participant is in place when the trial starts (the session waits for it), so the
    // recording holds no return from the previous trial and no placement jump: frame to frame
    // (60 Hz) the pen moves < 2 cm and the elbow < 3 deg (the E-TWO: ~50 deg/s, 0.8 deg/frame).
    for (size_t i = 1; i < frames.size(); ++i) {
      const auto& a = frames[i - 1];
      const auto& b = frames[i];
      const double dx = std::stod(b.at("pen_x")) - std::stod(a.at("pen_x"));
      const double dy = std::stod(b.at("pen_y")) - std::stod(a.at("pen_y"));
      ASSERT_LT(std::hypot(dx, dy), 0.02) << "pen jump at t = " << b.at("t");
      ASSERT_LT(std::fabs(std::stod(b.at("elbow_deg")) - std::stod(a.at("elbow_deg"))), 3.0)
          << "elbow jump at t = " << b.at("t");
    }
    int active = 0;
    for (const auto& f : frames) active += f.at("elbow_active") == "1";
    // The natural arm's controller is locked; the prosthesis trial is done with the elbow moving.
    if (id.rfind("natural", 0) == 0)
      EXPECT_EQ(active, 0);
    else
      EXPECT_GT(active, 10);
  }

  // What the participant saw, from ceac-task's heartbeats (the task.yaml above): its display, and
  // no screen calibration (none configured, none in the session folder), said with a reason.
  const auto meta = nlohmann::json::parse(read_file(session_dir + "/export.json"));
  const auto& display = meta["display"];
  ASSERT_TRUE(display.is_object()) << meta["display_absent_reason"];
  EXPECT_EQ(display["width_px"], 320);
  EXPECT_EQ(display["height_px"], 240);
  EXPECT_DOUBLE_EQ(display["px_per_m"].get<double>(), 500.0);
  EXPECT_DOUBLE_EQ(display["width_m"].get<double>(), 0.64);
  EXPECT_EQ(display["headless"], true);
  EXPECT_EQ(display["fullscreen"], false);
  EXPECT_EQ(display["vsync"], false);
  EXPECT_EQ(display["settings_seen"], 1);
  EXPECT_TRUE(meta["display_absent_reason"].is_null());
  EXPECT_TRUE(meta["screen_calibration"].is_null()) << meta["screen_calibration"];
  EXPECT_NE(meta["screen_calibration_absent_reason"].get<std::string>().find("applied no screen"),
            std::string::npos);
  // The data dictionary next to the export names every display field the export wrote.
  const auto dictionary = nlohmann::json::parse(read_file(session_dir + "/data_dictionary.json"));
  std::set<std::string> described;
  for (const auto& f : dictionary["files"])
    if (f["file"] == "export.json")
      for (const auto& c : f["columns"]) described.insert(c["name"].get<std::string>());
  for (const auto& [key, value] : display.items())
    EXPECT_TRUE(described.count("display." + key)) << key;

  // `ceac whatif` on the recorded session, open loop (docs/simulation.md): the recorded law (the
  // protocol's CEAC, the paper's gains) on the recorded trunk gives back the recorded elbow (the
  // E-TWO's lag, the 60 Hz rows vs the 90 Hz controller are the difference); CCC does not.
  auto whatif = [&](const std::string& args, const std::string& out) {
    const auto r = run(bin("ceac") + " whatif " + session_dir + " " + args +
                       " --no-figures --output " + dir.file(out));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return read_csv(dir.file(out + "/whatif.csv"));
  };
  const auto same = whatif("--controller ceac", "whatif_ceac");
  const auto other = whatif("--controller ccc --gain 6", "whatif_ccc");
  ASSERT_EQ(same.size(), 2u);
  ASSERT_EQ(other.size(), 2u);
  int prosthesis = 0;
  for (size_t r = 0; r < same.size(); ++r) {
    if (same[r].at("arm") != "prosthesis") continue;
    ++prosthesis;
    SCOPED_TRACE(same[r].at("trial_id"));
    ASSERT_EQ(other[r].at("trial_id"), same[r].at("trial_id"));
    EXPECT_EQ(same[r].at("trunk_source"), "phi_deg");
    // The export recorded the controller's status per row: the what-if models its dropouts.
    EXPECT_EQ(same[r].at("dropout_model"), "recorded");
    const double rms_same = std::stod(same[r].at("rms_difference_deg"));
    const double rms_other = std::stod(other[r].at("rms_difference_deg"));
    std::printf("whatif on %s: rms same law %.2f deg, ccc gain 6 %.2f deg, dropout rows %s\n",
                same[r].at("trial_id").c_str(), rms_same, rms_other,
                same[r].at("dropout_rows").c_str());
    EXPECT_LT(rms_same, 3.0);
    EXPECT_GT(rms_other, rms_same + 1.0);
  }
  EXPECT_EQ(prosthesis, 1);
}

}  // namespace
}  // namespace ceac::test
