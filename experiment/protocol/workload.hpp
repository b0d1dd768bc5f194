#pragma once
// The protocol's `workload` (docs/protocol.md "Workload"): the NASA-TLX of protocol/tlx.hpp asked
// on the operator's terminal after each arm condition, recorded in the session directory's
// tlx.jsonl. Plugged into the session runner as its after_arm_condition hook. Pure: no DDS.
#include <string>

#include "protocol/protocol.hpp"
#include "protocol/session_runner.hpp"
#include "protocol/session_store.hpp"
#include "protocol/tlx.hpp"

namespace ceac::protocol {

/// tlx.jsonl in the session directory.
std::string tlx_file(const std::string& session_dir);

class WorkloadSurvey {
 public:
  /// The references outlive the survey. Reads the session's tlx.jsonl (throws on a malformed
  /// one, naming file:line).
  WorkloadSurvey(const Protocol& protocol, const SessionStore& store, Operator& op,
                 std::string participant);
  /// The questionnaire of `arm`, unless rated or skipped already (a resume does not ask again).
  /// Unattended (no operator to ask): recorded as skipped. False: the operator quit (or the
  /// input ended / Ctrl-C), recorded as quit: a resume asks again.
  bool after_condition(const std::string& arm);
  const TlxLog& log() const { return log_; }

 private:
  void record(const std::string& arm, const std::string& status, const std::string& reason,
              const TlxResponse& response = {});

  const Protocol& protocol_;
  const SessionStore& store_;
  Operator& op_;
  std::string participant_;
  TlxLog log_;
};

}  // namespace ceac::protocol
