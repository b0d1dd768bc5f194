#include "tasks/session.hpp"

#include <exception>

#include "util/names.hpp"

namespace ceac::tasks {

using contracts::TaskAction;
using contracts::TaskEvent;

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::kIdle:
      return "idle";
    case Phase::kLoaded:
      return "loaded";
    case Phase::kWaiting:
      return "waiting";
    case Phase::kRunning:
      return "running";
    case Phase::kFinished:
      return "finished";
    case Phase::kAborted:
      return "aborted";
  }
  return "?";
}

std::string TaskSession::resolve(const std::string& dir, const std::string& name_or_file) {
  const bool is_file =
      name_or_file.find('/') != std::string::npos ||
      (name_or_file.size() > 4 && name_or_file.compare(name_or_file.size() - 4, 4, ".csv") == 0);
  if (is_file || dir.empty()) return name_or_file;
  return dir + "/" + name_or_file + ".csv";
}

double TaskSession::elapsed_at(int64_t t_ns) const {
  if (phase_ == Phase::kFinished || phase_ == Phase::kAborted) return final_elapsed_s_;
  if (phase_ != Phase::kRunning) return 0.0;
  return (t_ns - trial_start_ns_) * 1e-9;
}

bool TaskSession::background_green() const {
  if (task_ != "drawing" || !zone_feedback_ || !path_ || !pen_) return false;
  return feedback_.green();
}

Status TaskSession::status() const {
  Status s;
  s.request_id = request_id_;
  s.trial_id = trial_id_;
  s.task = task_;
  s.phase = phase_;
  s.elapsed_s = elapsed_at(last_ns_);
  s.in_zone = in_zone_;
  s.distance_to_path_m = distance_m_;
  s.pen_down = pen_down_;
  if (round_) {
    s.active_target = round_->active_target();
    s.dwell_remaining_s =
        round_->started() && !round_->finished() ? round_->dwell_remaining_s() : 0;
  }
  return s;
}

Status TaskSession::reject(const Command& command, const std::string& why) {
  request_id_ = command.request_id;
  Status s = status();
  s.event = TaskEvent::kRejected;
  s.error = command.action + " " + command.trial_id + ": " + why;
  return s;
}

Status TaskSession::handle(const Command& command, int64_t t_ns) {
  const bool busy = phase_ == Phase::kWaiting || phase_ == Phase::kRunning;
  const std::optional<TaskAction> action = contracts::parse_task_action(command.action);
  if (action == TaskAction::kLoad) {
    if (busy) return reject(command, "a trial is in progress (abort it first)");
    if (!util::is_safe_file_name(command.trial_id))
      return reject(command, "trial_id '" + command.trial_id +
                                 "' is not a file name (letters, digits, _ - ., at most 128)");
    std::unique_ptr<Path> path;
    std::unique_ptr<Layout> layout;
    try {
      if (command.task == "drawing") {
        path = std::make_unique<Path>(load_path(resolve(config_.paths_dir, command.path)));
      } else if (command.task == "reaching") {
        layout = std::make_unique<Layout>(load_layout(resolve(config_.layouts_dir, command.path)));
      } else {
        return reject(command, "unknown task '" + command.task + "' (drawing or reaching)");
      }
    } catch (const std::exception& e) {
      return reject(command, e.what());
    }
    if (command.task == "drawing" && !command.speed.empty() && command.speed != "SLOW" &&
        command.speed != "MEDIUM" && command.speed != "FAST")
      return reject(command, "unknown speed '" + command.speed + "' (SLOW, MEDIUM or FAST)");
    detector_.reset();
    round_.reset();
    path_ = std::move(path);
    layout_ = std::move(layout);
    if (path_) detector_ = std::make_unique<DrawingTrialDetector>(*path_, config_.drawing);
    if (layout_) round_ = std::make_unique<ReachingRound>(*layout_, config_.reaching);
    trial_id_ = command.trial_id;
    task_ = command.task;
    speed_ = command.speed;
    zone_feedback_ = command.zone_feedback;
    strokes_.clear();
    ++trace_generation_;
    feedback_.reset();
    was_down_ = false;
    in_zone_ = false;
    distance_m_ = 0.0;
    final_elapsed_s_ = 0.0;
    phase_ = Phase::kLoaded;
    clock_from_frames_ = false;
    request_id_ = command.request_id;
    last_ns_ = t_ns;
    Status s = status();
    s.event = TaskEvent::kLoaded;
    return s;
  }
  if (action == TaskAction::kStart) {
    if (phase_ != Phase::kLoaded)
      return reject(command, std::string("no trial loaded (phase ") + phase_name(phase_) + ")");
    if (!command.trial_id.empty() && command.trial_id != trial_id_)
      return reject(command, "loaded trial is '" + trial_id_ + "'");
    request_id_ = command.request_id;
    last_ns_ = t_ns;
    strokes_.clear();
    ++trace_generation_;
    feedback_.reset();
    was_down_ = false;
    if (round_) {
      // Reaching: the first target appears now; completion time counts from here.
      // The round's clock is the frames' (the completion time ends on a frame time): it starts
      // on the next frame, whose source may run on another host's clock.
      round_->start(t_ns);
      trial_start_ns_ = t_ns;
      clock_from_frames_ = true;
      phase_ = Phase::kRunning;
      Status s = status();
      s.event = TaskEvent::kStarted;
      return s;
    }
    phase_ = Phase::kWaiting;  // drawing: starts at the first displacement beyond the line
    return status();
  }
  if (action == TaskAction::kAbort) {
    if (!busy && phase_ != Phase::kLoaded)
      return reject(command, std::string("nothing to abort (phase ") + phase_name(phase_) + ")");
    final_elapsed_s_ = elapsed_at(t_ns);
    phase_ = Phase::kAborted;
    request_id_ = command.request_id;
    last_ns_ = t_ns;
    Status s = status();
    s.event = TaskEvent::kAborted;
    return s;
  }
  return reject(command, "unknown action '" + command.action + "' (load, start, abort)");
}

std::vector<Status> TaskSession::update(const PenSample& sample) {
  last_ns_ = sample.t_ns;
  // Time the pen was not seen never counts as time inside the target or still at the end.
  auto lose_track = [&] {
    if (round_) round_->lose_track();
    if (detector_) detector_->lose_track();
  };
  if (!sample.valid) {
    // An untracked pen lifts the trace (no jump across the gap) and shows no feedback.
    was_down_ = false;
    pen_down_ = false;
    in_zone_ = false;
    feedback_.update(sample.t_ns, false, distance_m_, config_.zone_half_width_m);
    lose_track();
    return {status()};
  }
  const double gap_s = (sample.t_ns - last_valid_ns_) * 1e-9;
  if (last_valid_ns_ != 0 && (gap_s < 0.0 || gap_s > config_.max_frame_gap_s)) lose_track();
  last_valid_ns_ = sample.t_ns;
  if (clock_from_frames_ && round_) {
    round_->start(sample.t_ns);
    trial_start_ns_ = sample.t_ns;
    clock_from_frames_ = false;
  }
  pen_ = sample.pen_m;
  pen_down_ = pen_down(sample.pen_m.z(), config_.pen_down_m);
  const Eigen::Vector2d xy = sample.pen_m.head<2>();
  if (path_) {
    distance_m_ = distance_to_path(*path_, xy);
    in_zone_ = distance_m_ <= config_.zone_half_width_m;
    feedback_.update(sample.t_ns,
                     zone_feedback_ && (pen_down_ || !config_.feedback_requires_pen_down),
                     distance_m_, config_.zone_half_width_m);
  }
  const bool live = phase_ == Phase::kWaiting || phase_ == Phase::kRunning;
  if (live && task_ == "drawing") {
    if (pen_down_) {
      if (!was_down_) strokes_.emplace_back();
      strokes_.back().push_back(xy);
    }
    was_down_ = pen_down_;
  }
  TaskEvent event = TaskEvent::kNone;
  if (live && detector_) {
    switch (detector_->update(sample.t_ns, xy, pen_down_)) {
      case DrawingEvent::kStarted:
        phase_ = Phase::kRunning;
        trial_start_ns_ = detector_->start_ns();
        event = TaskEvent::kStarted;
        break;
      case DrawingEvent::kFinished:
        final_elapsed_s_ = detector_->completion_s();
        phase_ = Phase::kFinished;
        event = TaskEvent::kFinished;
        break;
      case DrawingEvent::kNone:
        break;
    }
  }
  if (live && round_) {
    switch (round_->update(sample.t_ns, sample.pen_m)) {
      case ReachingEvent::kAcquired:
        event = TaskEvent::kTargetAcquired;
        break;
      case ReachingEvent::kFinished: {
        // The last acquisition is reported like the others, then the end of the round.
        Status acquired = status();
        acquired.event = TaskEvent::kTargetAcquired;
        final_elapsed_s_ = round_->completion_s();
        phase_ = Phase::kFinished;
        Status done = status();
        done.event = TaskEvent::kFinished;
        return {acquired, done};
      }
      default:
        break;
    }
  }
  Status s = status();
  s.event = event;
  return {s};
}

}  // namespace ceac::tasks
