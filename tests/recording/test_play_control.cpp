// ceac play and the control path (safety): the trunk angle, the controller's parameters and the
// tracker's commands are not played by default; asked for, they are refused while a controller
// that is not known to be simulated is live on the domain, and played into a simulated one.
// The real `ceac play` and `ceac-controller --sim`; the "real" controller is a participant with
// the controller's heartbeat (dds::HealthReporter) and elbow states of a hardware backend.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <thread>

#include "dds/health.hpp"
#include "logger_harness.hpp"
#include "recording/codec.hpp"
#include "recording/store.hpp"
#include "synthetic.hpp"
#include "util/clock.hpp"

namespace ceac {
namespace {

using namespace std::chrono_literals;

constexpr uint64_t kFirstAngleSeq = 5000;

msg::TrunkAngle angle(uint64_t seq, int64_t time_ns) {
  msg::TrunkAngle a;
  a.source_id("recorded-tracker");
  a.sequence_number(seq);
  a.sample_time_ns(time_ns);
  a.publish_time_ns(time_ns);
  a.device_time_s(static_cast<double>(time_ns) * 1e-9);
  a.phi_deg(20.0);
  a.valid(true);
  a.calibration_id(1);
  return a;
}

/// A recording of `seconds` s: trunk angles and task states every 10 ms, one parameter request
/// and one tracker command.
void write_recording(const std::string& db, double seconds) {
  recording::StoreWriter store(db);
  recording::Codec<dds::TrunkAngleTopic> angles;
  recording::Codec<dds::TaskStateTopic> states;
  recording::Codec<dds::ControllerParametersTopic> params;
  recording::Codec<dds::TrackerCommandTopic> commands;
  const int64_t aid = store.topic_id(dds::TrunkAngleTopic::name, angles.type_name());
  const int64_t sid = store.topic_id(dds::TaskStateTopic::name, states.type_name());
  const int64_t pid = store.topic_id(dds::ControllerParametersTopic::name, params.type_name());
  const int64_t cid = store.topic_id(dds::TrackerCommandTopic::name, commands.type_name());
  std::vector<recording::Record> batch;
  auto add = [&](int64_t topic, int64_t t_ns, uint64_t seq, auto& codec, const auto& sample) {
    recording::Record r;
    r.topic_id = topic;
    r.source_ns = r.receipt_ns = t_ns;
    r.writer_guid = std::string(32, 'c');
    r.seq = static_cast<int64_t>(seq);
    codec.serialize(sample, r.payload);
    batch.push_back(std::move(r));
  };
  const int n = static_cast<int>(seconds * 100);
  for (int i = 0; i < n; ++i) {
    const int64_t t = 1'000'000'000 + i * 10'000'000LL;
    add(aid, t, i + 1, angles, angle(kFirstAngleSeq + i, t));
    add(sid, t, i + 1, states, test::task_state(i, t, 0));
  }
  msg::ControllerParameters p;
  p.request_id(7);
  p.mode("ceac");
  p.deadzone_deg(2.0);
  p.cutoff_hz(1.0);
  p.gain_per_s(1.0);
  add(pid, 1'000'000'000, 1, params, p);
  msg::TrackerCommand c;
  c.request_id(8);
  c.action("calibrate");
  add(cid, 1'000'000'000, 1, commands, c);
  ASSERT_TRUE(store.write_batch(batch).ok);
}

/// Counts what `ceac play` publishes, per topic.
struct Listener {
  explicit Listener(dds::Participant& p)
      : angles(p, [this](const msg::TrunkAngle&, const dds::fdds::SampleInfo&) { ++n_angles; }),
        states(p, [this](const msg::TaskState&, const dds::fdds::SampleInfo&) { ++n_states; }),
        params(p, [this](const msg::ControllerParameters&,
                         const dds::fdds::SampleInfo&) { ++n_params; }),
        commands(
            p, [this](const msg::TrackerCommand&, const dds::fdds::SampleInfo&) { ++n_commands; }) {
  }
  std::atomic<int> n_angles{0}, n_states{0}, n_params{0}, n_commands{0};
  dds::Reader<dds::TrunkAngleTopic> angles;
  dds::Reader<dds::TaskStateTopic> states;
  dds::Reader<dds::ControllerParametersTopic> params;
  dds::Reader<dds::TrackerCommandTopic> commands;
};

/// A controller as `ceac play` sees one: the controller's heartbeat and, unless `backend` is
/// empty, elbow states with that backend, from one participant.
class FakeController {
 public:
  explicit FakeController(const std::string& backend)
      : participant_(test::make_participant("fake-controller")),
        health_(participant_, "ceac-controller", 0.2),
        elbow_(participant_) {
    health_.set_status(msg::SERVICE_OK, "running");
    if (backend.empty()) return;
    thread_ = std::thread([this, backend] {
      msg::ElbowState s;
      s.backend(backend);
      while (!stop_) {
        s.time_ns(util::wall_ns());
        elbow_.write(s);
        std::this_thread::sleep_for(20ms);
      }
    });
  }
  ~FakeController() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  dds::Participant participant_;
  dds::HealthReporter health_;
  dds::Writer<dds::ElbowStateTopic> elbow_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

test::Process play(const test::TempDir& dir, std::vector<std::string> extra,
                   const std::string& log = "play.log") {
  std::vector<std::string> args{"play", dir.path().string(), "--wait",
                                "1",    "--domain",          std::to_string(test::test_domain())};
  args.insert(args.end(), extra.begin(), extra.end());
  return test::Process(test::bin("ceac"), args, dir.file(log));
}

constexpr int kExitLiveController = 4;

TEST(PlayControlPath, DefaultSetLeavesOutTheControlPathTopics) {
  test::TempDir dir;
  write_recording(dir.file("recording.db"), 0.5);
  dds::Participant p = test::make_participant("test-listener");
  Listener heard(p);
  auto proc = play(dir, {"--speed", "0"});
  ASSERT_EQ(proc.wait(std::chrono::seconds(20)), 0) << proc.log();
  EXPECT_TRUE(test::eventually([&] { return heard.n_states.load() == 50; }, 3s))
      << heard.n_states.load() << "\n"
      << proc.log();
  EXPECT_EQ(heard.n_angles.load(), 0) << proc.log();
  EXPECT_EQ(heard.n_params.load(), 0) << proc.log();
  EXPECT_EQ(heard.n_commands.load(), 0) << proc.log();
}

TEST(PlayControlPath, RefusesAControllerWithAHardwareBackend) {
  test::TempDir dir;
  write_recording(dir.file("recording.db"), 0.5);
  FakeController controller("roboclaw");
  dds::Participant p = test::make_participant("test-listener");
  Listener heard(p);
  // Both opt-ins: naming the topic (the existing --topics) and --control-topics.
  auto named = play(dir, {"--speed", "0", "--topics", "ceac/trunk/angle"}, "named.log");
  EXPECT_EQ(named.wait(std::chrono::seconds(20)), kExitLiveController) << named.log();
  auto flag = play(dir, {"--speed", "0", "--control-topics"}, "flag.log");
  EXPECT_EQ(flag.wait(std::chrono::seconds(20)), kExitLiveController) << flag.log();
  // Refused before any writer existed, the task states of the second run included.
  EXPECT_EQ(heard.n_angles.load(), 0);
  EXPECT_EQ(heard.n_states.load(), 0);
}

TEST(PlayControlPath, RefusesAControllerWhoseBackendIsNotHeard) {
  test::TempDir dir;
  write_recording(dir.file("recording.db"), 0.5);
  FakeController controller("");  // heartbeat only: cannot tell sim from real
  dds::Participant p = test::make_participant("test-listener");
  Listener heard(p);
  auto proc = play(dir, {"--speed", "0", "--topics", "ceac/controller/parameters"});
  EXPECT_EQ(proc.wait(std::chrono::seconds(20)), kExitLiveController) << proc.log();
  EXPECT_EQ(heard.n_params.load(), 0);
}

TEST(PlayControlPath, StopsWhenAControllerAppearsDuringThePlay) {
  test::TempDir dir;
  write_recording(dir.file("recording.db"), 6.0);  // 6 s at speed 1
  dds::Participant p = test::make_participant("test-listener");
  Listener heard(p);
  auto proc = play(dir, {"--topics", "ceac/trunk/angle"});
  ASSERT_TRUE(test::eventually([&] { return heard.n_angles.load() > 10; }, 10s)) << proc.log();
  FakeController controller("pwm");
  const auto appeared = std::chrono::steady_clock::now();
  EXPECT_EQ(proc.wait(std::chrono::seconds(20)), kExitLiveController) << proc.log();
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - appeared).count();
  EXPECT_LT(took_s, 3.0) << "the play ran on with a live controller";
  EXPECT_LT(heard.n_angles.load(), 600);
}

TEST(PlayControlPath, PlaysIntoASimulatedController) {
  test::TempDir dir;
  write_recording(dir.file("recording.db"), 2.0);
  dds::Participant p = test::make_participant("test-listener");
  std::mutex mutex;
  std::set<uint64_t> inputs;  // the trunk samples the controller's states say it used
  dds::Reader<dds::ControllerStateTopic> states(
      p, [&](const msg::ControllerState& s, const dds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        inputs.insert(s.input_sequence_number());
      });
  test::Process controller(test::bin("ceac-controller"),
                           {"--domain", std::to_string(test::test_domain()), "--sim"},
                           dir.file("controller.log"));
  ASSERT_TRUE(test::eventually([&] { return states.counters().received.load() > 10; }, 15s))
      << controller.log();
  auto proc = play(dir, {"--control-topics"});
  EXPECT_EQ(proc.wait(std::chrono::seconds(30)), 0) << proc.log() << controller.log();
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_TRUE(
      std::any_of(inputs.begin(), inputs.end(), [](uint64_t s) { return s >= kFirstAngleSeq; }))
      << "the simulated controller did not follow the replayed trunk angle\n"
      << proc.log();
}

}  // namespace
}  // namespace ceac
