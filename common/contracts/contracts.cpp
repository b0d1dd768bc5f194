#include "contracts/contracts.hpp"

namespace ceac::contracts {

const char* to_string(TaskAction action) {
  switch (action) {
    case TaskAction::kLoad:
      return "load";
    case TaskAction::kStart:
      return "start";
    case TaskAction::kAbort:
      return "abort";
  }
  return "?";
}

const char* to_string(TaskEvent event) {
  switch (event) {
    case TaskEvent::kNone:
      return "";
    case TaskEvent::kLoaded:
      return "loaded";
    case TaskEvent::kStarted:
      return "started";
    case TaskEvent::kTargetAcquired:
      return "target_acquired";
    case TaskEvent::kFinished:
      return "finished";
    case TaskEvent::kAborted:
      return "aborted";
    case TaskEvent::kRejected:
      return "rejected";
  }
  return "?";
}

const char* to_string(SessionEventKind kind) {
  switch (kind) {
    case SessionEventKind::kSessionStart:
      return "session_start";
    case SessionEventKind::kTrialLoad:
      return "trial_load";
    case SessionEventKind::kTrialStart:
      return "trial_start";
    case SessionEventKind::kTrialEnd:
      return "trial_end";
    case SessionEventKind::kTrialAbort:
      return "trial_abort";
    case SessionEventKind::kTrialSkip:
      return "trial_skip";
    case SessionEventKind::kSessionEnd:
      return "session_end";
  }
  return "?";
}

namespace {
// Parsing is the inverse of to_string over the value lists, so there is no second spelling.
template <typename E, size_t N>
std::optional<E> parse(std::string_view text, const E (&all)[N]) {
  for (E value : all)
    if (text == to_string(value)) return value;
  return std::nullopt;
}
}  // namespace

std::optional<TaskAction> parse_task_action(std::string_view text) {
  return parse(text, kAllTaskActions);
}
std::optional<TaskEvent> parse_task_event(std::string_view text) {
  return parse(text, kAllTaskEvents);
}
std::optional<SessionEventKind> parse_session_event_kind(std::string_view text) {
  return parse(text, kAllSessionEventKinds);
}

namespace {
constexpr std::string_view kRunning = "control running";
constexpr std::string_view kLastStop = "; last stop: ";
}  // namespace

std::string running_detail(std::string_view last_stop_reason) {
  std::string d(kRunning);
  if (!last_stop_reason.empty()) d.append(kLastStop).append(last_stop_reason);
  return d;
}

std::optional<std::string> last_stop_of(std::string_view detail) {
  if (detail.substr(0, kRunning.size()) != kRunning) return std::nullopt;
  const auto rest = detail.substr(kRunning.size());
  if (rest.substr(0, kLastStop.size()) != kLastStop || rest.size() == kLastStop.size())
    return std::nullopt;
  return std::string(rest.substr(kLastStop.size()));
}

}  // namespace ceac::contracts
