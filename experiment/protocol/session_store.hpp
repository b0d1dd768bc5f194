#pragma once
// A participant's session directory (docs/protocol.md "session directory"):
//   <sessions_root>/<session_id>/session.json   metadata, written at creation, updated on resume
//   <sessions_root>/<session_id>/progress.json  per trial: status, reason, attempts (crash-safe)
// Both written to a temporary file, flushed, then renamed over the old one: a crash leaves the old
// or the new file, never a torn one. Pure file I/O: no DDS.
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "protocol/protocol.hpp"

namespace ceac::protocol {

/// pending | done | aborted | skipped | redo. Finished = done or skipped.
struct TrialProgress {
  std::string status = "pending";
  std::string reason;             ///< why skipped / aborted / redone
  int attempts = 0;               ///< started runs of this trial (all sessions)
  double completion_time_s = -1;  ///< from the task server, -1 = none
  std::string updated;            ///< ISO 8601 UTC of the last change
};

bool is_finished(const std::string& status);

/// Session id of a participant under a protocol: "<participant>-<protocol name>". Throws
/// ProtocolError if the participant id is not a plain word ([A-Za-z0-9._-]).
std::string session_id_for(const std::string& participant, const Protocol& protocol);

/// Writes `text` to `file` atomically (temp file in the same directory, fsync, rename, fsync dir).
/// Throws std::runtime_error with the file and errno text on failure.
void write_file_atomic(const std::string& file, const std::string& text);

struct SessionRequest {
  std::string sessions_root;  ///< e.g. runs/sessions
  std::string session_id;     ///< "" = session_id_for(participant, protocol)
  std::string participant;
  double stature_m = 0.0;
  std::vector<std::string> arm_order;  ///< empty = the protocol's rule (or the stored order)
  std::string protocol_file;           ///< as given on the command line
  std::string protocol_text;           ///< the file's content, stored in session.json
};

// The implicit move constructor's noexcept is deduced from the members, so no exception escapes
// through it: clang-tidy 14's bugprone-exception-escape flags it wrongly.
class SessionStore {  // NOLINT(bugprone-exception-escape)
 public:
  /// Creates the session, or resumes it if session.json exists. A resume is refused (ProtocolError
  /// naming the field) if the participant, stature, arm order or the expanded trial ids differ.
  /// Refused as well while another store (another `ceac session`) has the session open: two runs
  /// would each overwrite the other's progress.
  static SessionStore open(const SessionRequest& request, const Protocol& protocol);

  bool resumed() const { return resumed_; }
  const std::string& session_id() const { return session_id_; }
  const std::string& directory() const { return dir_; }
  const std::vector<std::string>& arm_order() const { return arm_order_; }
  const std::vector<Trial>& trials() const { return trials_; }
  const nlohmann::json& metadata() const { return session_; }

  /// Index of the first trial not done / skipped; trials().size() if all are.
  size_t first_unfinished() const;
  size_t count(const std::string& status) const;
  const TrialProgress& progress(const std::string& trial_id) const;

  /// A run of the trial begins: attempts + 1 (status unchanged). Saved.
  void begin_attempt(const std::string& trial_id);
  /// Sets the status (and reason / completion time). Saved at once.
  void mark(const std::string& trial_id, const std::string& status, const std::string& reason = "",
            double completion_time_s = -1);

  /// progress.json as written.
  nlohmann::json progress_json() const;

 private:
  void save_progress() const;
  void save_session() const;

  std::string dir_;
  std::string session_id_;
  std::vector<std::string> arm_order_;
  std::vector<Trial> trials_;
  std::map<std::string, TrialProgress> progress_;
  nlohmann::json session_;
  bool resumed_ = false;
  /// The session directory's session.lock, flock'ed while this store lives (closed, and so
  /// released, by the last copy; the kernel releases it if the process dies).
  std::shared_ptr<const int> lock_;
};

/// A hash of what the trials run with (conditions, path / layout file contents, controllers,
/// time-out), stored in session.json `protocol.hash`: a resume with a different one is refused.
std::string protocol_hash(const Protocol& protocol, const std::vector<Trial>& trials);

/// The trial's conditions as the JSON of the SessionEvent detail (contract keys).
nlohmann::json trial_json(const Trial& trial, const std::string& participant);

std::string iso8601_utc_now();

}  // namespace ceac::protocol
