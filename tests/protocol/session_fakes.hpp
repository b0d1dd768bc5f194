#pragma once
// Fakes for the `ceac session` tests: a participant in the test process that draws the loaded path
// and touches the cued targets (what ceac-sim does, in a few lines), and a recorder of the session
// events the runner publishes.
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds_support.hpp"
#include "support.hpp"
#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"
#include "util/clock.hpp"

namespace ceac::test {

namespace cdds = ceac::dds;
namespace msg = ceac::msg;
using nlohmann::json;

struct Event {
  std::optional<contracts::SessionEventKind> kind;  ///< nothing: a word outside the contract
  std::string trial_id;
  json detail;
};

// Draws the loaded path when a drawing trial waits for its start; sits in the cued target.
class FakeParticipant {
 public:
  explicit FakeParticipant(cdds::Participant& p)
      : health_(p, "ceac-sim", 0.2),
        frames_(p),
        commands_in_(p,
                     [this](const msg::TaskCommand& c, const cdds::fdds::SampleInfo&) {
                       if (!contracts::is(c.action(), contracts::TaskAction::kLoad)) return;
                       std::lock_guard<std::mutex> lock(mutex_);
                       files_[c.trial_id()] = c.path();
                     }),
        states_in_(p,
                   [this](const msg::TaskState& s, const cdds::fdds::SampleInfo&) {
                     std::lock_guard<std::mutex> lock(mutex_);
                     // Placed at once (as ceac-sim says once it is at the trial's start).
                     if (s.phase() == msg::TASK_LOADED)
                       health_.set_status(msg::SERVICE_OK, "ready " + s.trial_id());
                     if (s.task() == "drawing" && s.phase() == msg::TASK_WAITING &&
                         done_starts_.insert(s.request_id()).second)
                       pending_drawing_ = s.trial_id();
                     if (s.task() == "reaching" && s.phase() == msg::TASK_RUNNING) {
                       reaching_trial_ = s.trial_id();
                       target_ = static_cast<int>(s.active_target());
                     }
                     if (s.phase() != msg::TASK_RUNNING && s.trial_id() == reaching_trial_)
                       target_ = 0;
                   }),
        thread_([this] { run(); }) {}
  ~FakeParticipant() {
    stop_ = true;
    thread_.join();
  }
  bool matched() const { return frames_.matched() > 0 && states_in_.matched() > 0; }
  /// Paused, it ignores the trials started meanwhile and hovers (the trial runs until aborted).
  void pause(bool paused) {
    std::lock_guard<std::mutex> lock(mutex_);
    paused_ = paused;
    pending_drawing_.clear();
    target_ = 0;
  }

 private:
  void pen(double x, double y, double z) {
    msg::MocapFrame f;
    f.source_id("sim");
    f.frame(++frame_);
    t_ns_ = std::max(t_ns_ + 16'666'667, ceac::util::wall_ns());
    f.sample_time_ns(t_ns_);
    f.publish_time_ns(ceac::util::wall_ns());
    f.pen_m({x, y, z});
    f.pen_valid(true);
    frames_.write(f);
    // The stimulus: a mocap stream faster than real time (not a synchronisation; the tests wait
    // on session events).
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  void run() {
    while (!stop_) {
      std::string drawing, file;
      int target = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (paused_) pending_drawing_.clear();
        drawing.swap(pending_drawing_);
        if (!drawing.empty()) file = files_[drawing];
        target = paused_ ? 0 : target_;
        if (target > 0) file = files_[reaching_trial_];
      }
      if (file.empty()) {  // a load this participant did not see: nothing it can do
        pen(0, -0.3, 0.05);
      } else if (!drawing.empty()) {
        // A straight, fast traversal: 2 mm per 60 Hz frame, then still on the end point.
        const auto path = ceac::tasks::load_path(file);
        const Eigen::Vector2d s = ceac::tasks::point_at(path, 0);
        for (int i = 0; i < 10; ++i) pen(s.x(), s.y(), 0);
        for (double a = 0; a <= path.length_m() && !stop_; a += 0.002) {
          const Eigen::Vector2d xy = ceac::tasks::point_at(path, a);
          pen(xy.x(), xy.y(), 0);
        }
        for (int i = 0; i < 60; ++i) pen(s.x(), s.y(), 0);
      } else if (target > 0) {
        const auto layout = ceac::tasks::load_layout(file);
        const Eigen::Vector3d c = layout.targets.at(target - 1).centre_m();
        pen(c.x() + 0.003, c.y(), c.z());
      } else {
        pen(0, -0.3, 0.05);  // hovering away from everything
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
  }

  // `ceac session --sim` waits for the simulated participant's beat ("ready <trial>" per trial);
  // constructed first: the readers' callbacks use it.
  cdds::HealthReporter health_;
  cdds::Writer<cdds::MocapFrameTopic> frames_;
  std::mutex mutex_;
  std::map<std::string, std::string> files_;
  std::set<uint64_t> done_starts_;
  std::string pending_drawing_, reaching_trial_;
  int target_ = 0;
  bool paused_ = false;
  cdds::Reader<cdds::TaskCommandTopic> commands_in_;
  cdds::Reader<cdds::TaskStateTopic> states_in_;
  std::atomic<bool> stop_{false};
  uint64_t frame_ = 0;
  int64_t t_ns_ = 0;
  std::thread thread_;
};

class Events {
 public:
  explicit Events(cdds::Participant& p)
      : reader_(p, [this](const msg::SessionEvent& e, const cdds::fdds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex_);
          all_.push_back({contracts::parse_session_event_kind(e.kind()), e.trial_id(),
                          json::parse(e.detail())});
        }) {}
  std::vector<Event> all() {
    std::lock_guard<std::mutex> lock(mutex_);
    return all_;
  }
  size_t count(contracts::SessionEventKind kind) {
    size_t n = 0;
    for (const auto& e : all()) n += e.kind == kind;
    return n;
  }

 private:
  std::mutex mutex_;
  std::vector<Event> all_;
  cdds::Reader<cdds::SessionEventTopic> reader_;
};

/// A protocol whose drawing block is the square of kSquarePathCsv (dir/square.csv), prosthesis
/// first; `speeds` is a YAML list, `more` is appended (reaching, trial_timeout_s, ...).
inline std::string square_protocol(const std::string& name, const std::string& dir,
                                   const std::string& speeds, int repetitions,
                                   const std::string& more) {
  return "name: " + name + "\nroot: " + dir +
         "\narms: {order: fixed, first: [prosthesis, natural]}\n"
         "controller:\n  prosthesis: {mode: ceac, deadzone_deg: 2, cutoff_hz: 0.1, gain_per_s: 3}\n"
         "drawing:\n  sizes:\n    - {size: small, path: square.csv}\n  speeds: " +
         speeds + "\n  repetitions: " + std::to_string(repetitions) + "\n" + more;
}

/// ceac-task's config for these tests: paths and layouts from `dir`, a small headless display, no
/// video; `more` (YAML lines, e.g. a reaching section) is inserted before the display.
inline std::string task_yaml(const std::string& dir, const std::string& more = "") {
  return "paths_dir: " + dir + "\nlayouts_dir: " + dir + "\n" + more +
         "display:\n  width_px: 320\n  height_px: 240\n  px_per_m: 500\noutput:\n  video: false\n";
}

/// A 10 cm closed square, drawn from the middle of its near side (task frame, m).
inline const char* kSquarePathCsv =
    "x,y\n0,-0.05\n0.05,-0.05\n0.05,0.05\n-0.05,0.05\n-0.05,-0.05\n0,-0.05\n";

/// The files of a session test in `dir`: square.csv, the protocol `<name>.yaml`
/// (square_protocol) and ceac-task's task.yaml (task_yaml with `task_more`). Returns the
/// protocol's path.
inline std::string write_square_session(const TempDir& dir, const std::string& name,
                                        const std::string& speeds, int repetitions,
                                        const std::string& protocol_more,
                                        const std::string& task_more = "") {
  const std::string root = dir.path().string();
  write_file(dir.file("square.csv"), kSquarePathCsv);
  write_file(dir.file(name + ".yaml"),
             square_protocol(name, root, speeds, repetitions, protocol_more));
  write_file(dir.file("task.yaml"), task_yaml(root, task_more));
  return dir.file(name + ".yaml");
}

/// What `ceac session` talks to in these tests: the real `ceac-task --headless` (configured by
/// dir/task.yaml) and, in this process, the fake participant and the event recorder.
class SessionRig {
 public:
  SessionRig(const TempDir& dir, int domain, const std::string& name)
      : participant_(participant_options(name, domain)),
        events(participant_),
        fake(participant_),
        task(bin("ceac-task"),
             {"--config", dir.file("task.yaml"), "--domain", std::to_string(domain), "--headless",
              "--output", dir.file("out"), "--log-level", "warn"},
             dir.file("task.log")) {}
  /// The fake participant and ceac-task see each other.
  bool ready() {
    return eventually([&] { return fake.matched(); }, std::chrono::seconds(15));
  }
  /// The rig's participant, for a test's own readers.
  cdds::Participant& participant() { return participant_; }

 private:
  cdds::Participant participant_;

 public:
  Events events;
  FakeParticipant fake;
  Process task;
};

}  // namespace ceac::test
