#include "task_msg.hpp"

namespace ceac::tasks {

// Both switches are exhaustive without a default, so -Wswitch names a phase added on one side.
msg::TaskPhase to_msg(Phase phase) {
  switch (phase) {
    case Phase::kIdle:
      return msg::TASK_IDLE;
    case Phase::kLoaded:
      return msg::TASK_LOADED;
    case Phase::kWaiting:
      return msg::TASK_WAITING;
    case Phase::kRunning:
      return msg::TASK_RUNNING;
    case Phase::kFinished:
      return msg::TASK_FINISHED;
    case Phase::kAborted:
      return msg::TASK_ABORTED;
  }
  return msg::TASK_IDLE;
}

Phase from_msg(msg::TaskPhase phase) {
  switch (phase) {
    case msg::TASK_IDLE:
      return Phase::kIdle;
    case msg::TASK_LOADED:
      return Phase::kLoaded;
    case msg::TASK_WAITING:
      return Phase::kWaiting;
    case msg::TASK_RUNNING:
      return Phase::kRunning;
    case msg::TASK_FINISHED:
      return Phase::kFinished;
    case msg::TASK_ABORTED:
      return Phase::kAborted;
  }
  return Phase::kIdle;  // a value outside the enum (a newer writer): nothing loaded
}

}  // namespace ceac::tasks
