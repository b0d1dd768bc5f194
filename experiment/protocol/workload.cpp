#include "protocol/workload.hpp"

#include <cstdio>
#include <utility>

namespace ceac::protocol {

std::string tlx_file(const std::string& session_dir) { return session_dir + "/tlx.jsonl"; }

WorkloadSurvey::WorkloadSurvey(const Protocol& protocol, const SessionStore& store, Operator& op,
                               std::string participant)
    : protocol_(protocol),
      store_(store),
      op_(op),
      participant_(std::move(participant)),
      log_(tlx_file(store.directory())) {}

bool WorkloadSurvey::after_condition(const std::string& arm) {
  if (!protocol_.workload_tlx) return true;
  if (const TlxRecord* done = log_.settled(participant_, arm)) {
    op_.message("NASA-TLX of the " + arm + " condition: " + done->status + " at " + done->time_utc +
                " (not asked again)");
    return true;
  }
  if (!op_.interactive()) {
    // Nobody to ask (--sim, or stdin not a terminal): said and recorded, never a score.
    record(arm, "skipped", "unattended session: no operator terminal to answer on");
    op_.message("NASA-TLX of the " + arm + " condition: skipped (unattended session)");
    return true;
  }
  const TlxOutcome o = run_tlx([this](const std::string& prompt) { return op_.ask(prompt); },
                               [this](const std::string& text) { op_.message(text); }, arm,
                               protocol_.workload_weights);
  switch (o.end) {
    case TlxEnd::kRated: {
      record(arm, "rated", "", o.response);
      char line[160];
      std::snprintf(line, sizeof line, "NASA-TLX of the %s condition: raw %.1f%s", arm.c_str(),
                    o.response.raw_score(), o.response.weighted ? ", weighted " : "");
      std::string text = line;
      if (o.response.weighted) {
        std::snprintf(line, sizeof line, "%.1f", o.response.weighted_score());
        text += line;
      }
      op_.message(text + " (" + log_.file() + ")");
      return true;
    }
    case TlxEnd::kSkipped:
      record(arm, "skipped", o.reason);
      op_.message("NASA-TLX of the " + arm + " condition: skipped (" + o.reason + ")");
      return true;
    case TlxEnd::kQuit:
      record(arm, "quit", "operator quit in the questionnaire");
      op_.message("NASA-TLX of the " + arm + " condition: quit; a resume asks it again");
      return false;
    case TlxEnd::kNoInput:
      break;
  }
  record(arm, "quit",
         op_.interrupted() ? "interrupted in the questionnaire" : "the operator's input ended");
  op_.message("NASA-TLX of the " + arm + " condition: not answered; a resume asks it again");
  return false;
}

void WorkloadSurvey::record(const std::string& arm, const std::string& status,
                            const std::string& reason, const TlxResponse& response) {
  TlxRecord r;
  r.participant = participant_;
  r.session_id = store_.session_id();
  r.arm = arm;
  r.time_utc = iso8601_utc_now();
  r.status = status;
  r.reason = reason;
  r.response = response;
  r.response.condition = arm;
  log_.append(r);
}

}  // namespace ceac::protocol
