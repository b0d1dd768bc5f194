#pragma once
// The vocabulary of the task and session topics as enums. On the wire these fields stay strings
// (recorded sessions and the export are read by these words); this file is the one place that
// spells them. The IDL declares the same words as constants (TASK_ACTION_*, TASK_EVENT_*,
// SESSION_EVENT_*), and a test checks that both agree and that every value round-trips.
#include <optional>
#include <string>
#include <string_view>

namespace ceac::contracts {

/// TaskCommand.action.
enum class TaskAction { kLoad, kStart, kAbort };
inline constexpr TaskAction kAllTaskActions[] = {TaskAction::kLoad, TaskAction::kStart,
                                                 TaskAction::kAbort};

/// TaskState.event. kNone (the empty string) is a state without an event.
enum class TaskEvent {
  kNone,
  kLoaded,
  kStarted,
  kTargetAcquired,
  kFinished,
  kAborted,
  kRejected,  ///< a command that could not be applied (TaskState.error says why)
};
inline constexpr TaskEvent kAllTaskEvents[] = {
    TaskEvent::kNone,     TaskEvent::kLoaded,  TaskEvent::kStarted, TaskEvent::kTargetAcquired,
    TaskEvent::kFinished, TaskEvent::kAborted, TaskEvent::kRejected};

/// SessionEvent.kind.
enum class SessionEventKind {
  kSessionStart,
  kTrialLoad,  ///< announces a trial (and its arm) before the task server loads it
  kTrialStart,
  kTrialEnd,
  kTrialAbort,
  kTrialSkip,
  kSessionEnd,
};
inline constexpr SessionEventKind kAllSessionEventKinds[] = {
    SessionEventKind::kSessionStart, SessionEventKind::kTrialLoad,  SessionEventKind::kTrialStart,
    SessionEventKind::kTrialEnd,     SessionEventKind::kTrialAbort, SessionEventKind::kTrialSkip,
    SessionEventKind::kSessionEnd};

/// The wire spelling ("load", "target_acquired", "trial_start", ...).
const char* to_string(TaskAction action);
const char* to_string(TaskEvent event);
const char* to_string(SessionEventKind kind);

/// The value a wire string spells, or nothing for a word that is not in the contract.
std::optional<TaskAction> parse_task_action(std::string_view text);
std::optional<TaskEvent> parse_task_event(std::string_view text);
std::optional<SessionEventKind> parse_session_event_kind(std::string_view text);

/// The controller's heartbeat detail while it runs: "control running", and after a stop
/// "control running; last stop: <reason>", so that an operator whose link was down while the
/// elbow stopped still reads why when it returns (ceac monitor's link events).
std::string running_detail(std::string_view last_stop_reason);
/// The reason in a running_detail(), or nothing when there is none.
std::optional<std::string> last_stop_of(std::string_view detail);

/// ceac-task's heartbeat counters that say what the participant saw: its display and the screen
/// calibration it applies. They do not change while it runs and are in every beat, so that the
/// logger records them whenever it joins and wherever ceac-task runs; `ceac export` writes them
/// as export.json `display` / `screen_calibration`. Counters are integers: px/m is sent as px/km,
/// residuals in nm; flags are 0 / 1.
namespace task_heartbeat {
inline constexpr const char* kDisplayWidthPx = "display_width_px";
inline constexpr const char* kDisplayHeightPx = "display_height_px";
inline constexpr const char* kDisplayPxPerKm = "display_px_per_km";
inline constexpr const char* kDisplayHeadless = "display_headless";
inline constexpr const char* kDisplayFullscreen = "display_fullscreen";
inline constexpr const char* kDisplayVsync = "display_vsync";  ///< the window's, as presented
inline constexpr const char* kCalibrationPoints = "screen_calibration_points";  ///< 0 = none
inline constexpr const char* kCalibrationRmsNm = "screen_calibration_rms_residual_nm";
inline constexpr const char* kCalibrationMaxNm = "screen_calibration_max_residual_nm";
}  // namespace task_heartbeat

/// `text` spells `value` (a convenience for code that holds the wire string).
inline bool is(std::string_view text, TaskAction value) { return text == to_string(value); }
inline bool is(std::string_view text, TaskEvent value) { return text == to_string(value); }
inline bool is(std::string_view text, SessionEventKind value) { return text == to_string(value); }

}  // namespace ceac::contracts
