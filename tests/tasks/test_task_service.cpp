// The real ceac-task executable over DDS with a simulated pen: commands and mocap frames from
// this process, the TaskState sequence, heartbeat, headless video / PNG and latency report checked.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "support.hpp"
#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"
#include "util/clock.hpp"

namespace cdds = ceac::dds;
namespace msg = ceac::msg;
namespace contracts = ceac::contracts;
using A = contracts::TaskAction;
using E = contracts::TaskEvent;
using namespace std::chrono_literals;

namespace {
class TaskServer {
 public:
  TaskServer(const std::string& config, const std::string& out, const std::string& latency,
             int domain) {
    pid_ = fork();
    if (pid_ == 0) {
      const std::string exe = ceac::test::bin("ceac-task"), d = std::to_string(domain);
      execl(exe.c_str(), exe.c_str(), "--config", config.c_str(), "--domain", d.c_str(),
            "--headless", "--output", out.c_str(), "--latency-report", latency.c_str(),
            "--log-level", "warn", static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  /// SIGTERM and wait; the exit code.
  int stop() {
    if (pid_ <= 0) return -1;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  ~TaskServer() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

 private:
  pid_t pid_ = -1;
};

struct States {
  std::mutex mutex;
  std::vector<msg::TaskState> all;
  size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return all.size();
  }
  /// The events of `trial` in order (nothing: a word outside the contract).
  std::vector<std::optional<E>> events(const std::string& trial) {
    std::lock_guard<std::mutex> lock(mutex);
    std::vector<std::optional<E>> e;
    for (const auto& s : all)
      if (s.trial_id() == trial && !contracts::is(s.event(), E::kNone))
        e.push_back(contracts::parse_task_event(s.event()));
    return e;
  }
  bool has(const std::string& trial, E event, uint64_t request = 0) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& s : all)
      if (s.trial_id() == trial && contracts::is(s.event(), event) &&
          (request == 0 || s.request_id() == request))
        return true;
    return false;
  }
  template <typename Pred>
  bool any(Pred pred) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& s : all)
      if (pred(s)) return true;
    return false;
  }
};
}  // namespace

// A latency report that cannot be written (a full disk) is an error at exit, not exit 0 with
// the measurement lost. DDS domain 232 (the probe helper's), 0.3 s.
TEST(TaskService, UnwritableLatencyReportFailsTheExit) {
  ceac::test::TempDir dir;
  auto r = ceac::test::run(ceac::test::bin("ceac-task") + " --config " +
                           ceac::test::source("deploy/task.yaml") + " --headless --output " +
                           dir.file("out") + " --domain 232 --duration 0.3 --log-level warn " +
                           "--latency-report /dev/full");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("latency report '/dev/full'"), std::string::npos) << r.output;
  r = ceac::test::run(ceac::test::bin("ceac-task") + " --config " +
                      ceac::test::source("deploy/task.yaml") + " --headless --output " +
                      dir.file("out") + " --domain 232 --duration 0.3 --log-level warn " +
                      "--latency-report " + dir.file("lat.json"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(ceac::test::read_file(dir.file("lat.json")).find("\"receive_to_frame_ms\""),
            std::string::npos);
}

// A tester (19 Dec): a tolerance zone of 10 m (m for mm), a 5 m sphere, a dwell of 1e9 s and a
// paths_dir that does not exist all started; the last failed only at the first trial.
TEST(TaskService, TaskGeometryOutOfRangeAndMissingDirectoriesAreRefused) {
  ceac::test::TempDir dir;
  const std::string base = ceac::test::read_file(ceac::test::source("deploy/task.yaml"));
  const struct {
    std::string add, key;
  } cases[] = {
      {"drawing:\n  zone_half_width_m: 10\n", "drawing.zone_half_width_m"},
      {"reaching:\n  sphere_radius_m: 5\n", "reaching.sphere_radius_m"},
      {"reaching:\n  dwell_s: 1e9\n", "reaching.dwell_s"},
      {"paths_dir: /nonexistent/paths\n", "paths_dir"},
  };
  for (const auto& c : cases) {
    // The case's section replaces the file's own (a key given twice is refused on its own).
    std::string yaml;
    std::istringstream in(base);
    std::string line;
    const std::string section = c.add.substr(0, c.add.find(':'));
    bool skip = false;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] != ' ' && line[0] != '#')
        skip = line.rfind(section + ":", 0) == 0;
      if (!skip) yaml += line + "\n";
    }
    ceac::test::write_file(dir.file("task.yaml"), yaml + c.add);
    const auto r =
        ceac::test::run(ceac::test::bin("ceac-task") + " --config " + dir.file("task.yaml") +
                        " --headless --output " + dir.file("out") + " --domain 232 --duration 0.3");
    EXPECT_EQ(r.exit_code, 1) << c.key << "\n" << r.output;
    EXPECT_NE(r.output.find(c.key), std::string::npos) << r.output;
  }
}

// Display sizes nobody has: refused by name before anything starts (no DDS). Before: ceac-task
// ran 100000 px wide (0.4 GB a frame); ceac snapshots said "cannot write <file>" for a width of
// 0, drew blank images with exit 0 for a scale of 0 and asked OpenCV for 30 GB at 100000 px.
TEST(TaskService, DisplaySizesOutOfRangeAreRefused) {
  ceac::test::TempDir dir;
  std::string yaml = ceac::test::read_file(ceac::test::source("deploy/task.yaml"));
  yaml.replace(yaml.find("width_px: 1920"), 14, "width_px: 100000");
  ceac::test::write_file(dir.file("task.yaml"), yaml);
  auto r =
      ceac::test::run(ceac::test::bin("ceac-task") + " --config " + dir.file("task.yaml") +
                      " --headless --output " + dir.file("out") + " --domain 232 --duration 0.3");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("display.width_px / height_px must be in 64..16384"), std::string::npos)
      << r.output;
  for (const char* bad :
       {"--width 0", "--width 100000", "--height 10", "--px-per-m 0", "--px-per-m -5"}) {
    r = ceac::test::run(ceac::test::bin("ceac") + " snapshots --output " + dir.file("snap") + " " +
                        bad);
    EXPECT_NE(r.exit_code, 0) << bad << ": " << r.output;
    const std::string flag = std::string(bad).substr(0, std::string(bad).find(' '));
    EXPECT_NE(r.output.find(flag), std::string::npos) << bad << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.file("snap"))) << bad << ": images written";
  }
}

TEST(TaskService, DrawingAndReachingTrialsOverDds) {
  ceac::test::TempDir dir;
  const std::string out = dir.file("out");
  // A small square (0.1 m) keeps the simulated drawing short; a short dwell keeps reaching short.
  ceac::test::write_file(dir.file("small_square.csv"),
                         "x,y\n0,-0.05\n0.05,-0.05\n0.05,0.05\n-0.05,0.05\n-0.05,-0.05\n0,-0.05\n");
  ceac::test::write_file(
      dir.file("task.yaml"),
      "paths_dir: " + dir.path().string() +
          "\nlayouts_dir: " + ceac::test::source("experiment/layouts") +
          "\nreaching:\n  dwell_s: 0.2\ndisplay:\n  width_px: 320\n  height_px: 240\n"
          "  px_per_m: 500\nheartbeat_period_s: 0.2\n");

  cdds::ParticipantOptions options;
  options.domain_id = ceac::test::test_domain(40);
  options.name = "test-runner";
  cdds::Participant participant(options);
  cdds::Writer<cdds::MocapFrameTopic> frames(participant);
  cdds::Writer<cdds::TaskCommandTopic> commands(participant);
  States states;
  cdds::Reader<cdds::TaskStateTopic> state_in(
      participant, [&](const msg::TaskState& s, const cdds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(states.mutex);
        states.all.push_back(s);
      });
  std::atomic<int> beats{0};
  cdds::Reader<cdds::HeartbeatTopic> health_in(
      participant, [&](const msg::Heartbeat& h, const cdds::fdds::SampleInfo&) {
        if (h.service() == "ceac-task") ++beats;
      });

  TaskServer server(dir.file("task.yaml"), out, dir.file("latency.json"), options.domain_id);
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return commands.matched() > 0 && state_in.matched() > 0 && frames.matched() > 0; },
      15s))
      << "ceac-task did not come up on domain " << options.domain_id;
  ASSERT_TRUE(ceac::test::eventually([&] { return beats.load() > 0; }, 5s))
      << "no heartbeat from ceac-task";

  uint64_t request = 0;
  auto command = [&](A action, const std::string& trial, const std::string& task,
                     const std::string& path) {
    msg::TaskCommand c;
    c.request_id(++request);
    c.action(contracts::to_string(action));
    c.trial_id(trial);
    c.task(task);
    c.path(path);
    c.speed(task == "drawing" ? "MEDIUM" : "");
    c.zone_feedback(true);
    commands.write(c);
    return request;
  };
  int64_t t_ns = ceac::util::wall_ns();
  uint64_t frame_no = 0;
  bool lock_step = true;
  auto pen = [&](double x, double y, double z) {
    msg::MocapFrame f;
    f.source_id("sim");
    f.frame(++frame_no);
    t_ns += 16'666'667;  // 60 Hz sample clock, sent faster than real time
    f.sample_time_ns(t_ns);
    f.publish_time_ns(ceac::util::wall_ns());
    f.pen_m({x, y, z});
    f.pen_valid(true);
    const size_t before = states.size();
    frames.write(f);
    // Lock-step, faster than real time: while a trial is loaded ceac-task answers every batch of
    // frames with a state, so the next frame goes once this one was taken (the frame topic keeps
    // the last sample only: an unpaced burst would lose frames, and with them dwell and timing).
    if (lock_step && !ceac::test::eventually([&] { return states.size() > before; }, 2s)) {
      ADD_FAILURE() << "frame " << frame_no << " was not answered with a state";
      lock_step = false;  // fail fast rather than wait on every frame
    }
  };

  // --- drawing ---
  const uint64_t load = command(A::kLoad, "d1", "drawing", "small_square");
  ASSERT_TRUE(ceac::test::eventually([&] { return states.has("d1", E::kLoaded, load); }, 5s));
  const uint64_t start = command(A::kStart, "d1", "", "");
  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        return states.any([&](const msg::TaskState& s) {
          return s.request_id() == start && s.phase() == msg::TASK_WAITING;
        });
      },
      5s));
  const ceac::tasks::Path square =
      ceac::tasks::parse_path(ceac::test::read_file(dir.file("small_square.csv")), "sq.csv");
  for (int i = 0; i < 10; ++i) pen(0.0, -0.05, 0.0);  // resting on the start
  for (double a = 0; a <= square.length_m(); a += 0.002) {
    const Eigen::Vector2d xy = ceac::tasks::point_at(square, a);
    // An excursion 3 cm outside the zone half-way round (on the top edge, y = 0.05).
    const double off_y = (a > 0.19 && a < 0.21) ? 0.03 : 0.0;
    pen(xy.x(), xy.y() + off_y, 0.0);
  }
  for (int i = 0; i < 60; ++i) pen(0.0, -0.05, 0.0);  // back at the line, still for 1 s
  ASSERT_TRUE(ceac::test::eventually([&] { return states.has("d1", E::kFinished); }, 5s))
      << "no finished state; events seen: " << testing::PrintToString(states.events("d1"));
  EXPECT_EQ(states.events("d1"),
            (std::vector<std::optional<E>>{E::kLoaded, E::kStarted, E::kFinished}));
  EXPECT_TRUE(states.any([](const msg::TaskState& s) {
    return s.trial_id() == "d1" && s.phase() == msg::TASK_RUNNING && s.in_zone() &&
           s.distance_to_path_m() < 0.01 && s.pen_down();
  }));
  EXPECT_TRUE(states.any([](const msg::TaskState& s) {
    return s.trial_id() == "d1" && s.phase() == msg::TASK_RUNNING && !s.in_zone() &&
           s.distance_to_path_m() > 0.02;
  }));
  EXPECT_TRUE(states.any([](const msg::TaskState& s) {
    // 0.4 m at 2 mm per 60 Hz sample: ~3.3 s of sample time.
    return s.trial_id() == "d1" && contracts::is(s.event(), E::kFinished) &&
           s.phase() == msg::TASK_FINISHED && s.elapsed_s() > 3.0 && s.elapsed_s() < 3.6;
  }));

  // --- reaching: nine targets, dwell 0.2 s each ---
  const uint64_t rload = command(A::kLoad, "r1", "reaching", "reaching_main");
  ASSERT_TRUE(ceac::test::eventually([&] { return states.has("r1", E::kLoaded, rload); }, 5s));
  command(A::kStart, "r1", "", "");
  ASSERT_TRUE(ceac::test::eventually([&] { return states.has("r1", E::kStarted); }, 5s));
  EXPECT_TRUE(states.any([](const msg::TaskState& s) {
    return s.trial_id() == "r1" && contracts::is(s.event(), E::kStarted) && s.active_target() == 1;
  }));
  const auto layout =
      ceac::tasks::load_layout(ceac::test::source("experiment/layouts/reaching_main.csv"));
  for (const auto& target : layout.targets) {
    const Eigen::Vector3d c = target.centre_m();
    for (int i = 0; i < 20; ++i) pen(c.x() + 0.003, c.y(), c.z());  // 0.33 s inside the sphere
    pen(c.x(), c.y(), c.z() + 0.05);                                // lift away
  }
  ASSERT_TRUE(ceac::test::eventually([&] { return states.has("r1", E::kFinished); }, 5s))
      << testing::PrintToString(states.events("r1"));
  std::vector<std::optional<E>> expected{E::kLoaded, E::kStarted};
  for (int i = 0; i < 9; ++i) expected.push_back(E::kTargetAcquired);
  expected.push_back(E::kFinished);
  EXPECT_EQ(states.events("r1"), expected);
  EXPECT_TRUE(states.any([](const msg::TaskState& s) {
    return s.trial_id() == "r1" && s.active_target() == 5 && s.dwell_remaining_s() > 0 &&
           s.dwell_remaining_s() < 0.2;
  }));

  // --- abort, and a rejected command ---
  command(A::kLoad, "d2", "drawing", "small_square");
  command(A::kStart, "d2", "", "");
  const uint64_t abort = command(A::kAbort, "d2", "", "");
  ASSERT_TRUE(ceac::test::eventually([&] { return states.has("d2", E::kAborted, abort); }, 5s));
  const uint64_t bad = command(A::kLoad, "d3", "drawing", "no_such_path");
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return states.has("", E::kRejected, bad) || states.has("d2", E::kRejected, bad); },
      5s));

  EXPECT_EQ(server.stop(), 0);
  EXPECT_GT(std::filesystem::file_size(out + "/d1.avi"), 1000u);
  EXPECT_TRUE(std::filesystem::exists(out + "/d1_finished.png"));
  EXPECT_TRUE(std::filesystem::exists(out + "/r1_target_9.png"));
  const std::string report = ceac::test::read_file(dir.file("latency.json"));
  EXPECT_NE(report.find("\"receive_to_frame_ms\""), std::string::npos) << report;
  EXPECT_EQ(report.find("\"count\": 0,"), std::string::npos) << report;
}
