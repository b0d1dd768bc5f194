#pragma once
// NASA-TLX (Hart & Staveland 1988) after an arm condition: six subscales rated 0-100 in steps of
// 5, optionally weighted by the 15 pairwise comparisons (weight = times a subscale was chosen,
// 0-5, summing to 15). Pure: the questionnaire asks through any line source (the operator's
// terminal, or a script in tests). The session's record is `tlx.jsonl` in the session directory
// (TlxLog); `ceac export` writes it as tlx.csv, `ceac report` shows it (docs/protocol.md
// "Workload").
#include <array>
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace ceac::protocol {

constexpr int kTlxScales = 6;
/// mental, physical, temporal, performance, effort, frustration.
const std::array<const char*, kTlxScales>& tlx_scale_names();

struct TlxResponse {
  std::string condition;                 ///< the arm condition, e.g. "prosthesis"
  std::array<int, kTlxScales> rating{};  ///< 0..100, multiples of 5
  bool weighted = false;
  std::array<int, kTlxScales> weight{};  ///< 0..5, sum 15 (weighted only)
  double raw_score() const;              ///< mean of the ratings (Raw TLX)
  double weighted_score() const;         ///< sum(w r) / 15; the raw score if not weighted
  nlohmann::json to_json() const;
};

/// One line typed after `prompt`; nullopt if none can come (input closed, interrupted).
using TlxAsk = std::function<std::optional<std::string>(const std::string& prompt)>;
/// One line shown to whoever answers.
using TlxSay = std::function<void(const std::string& text)>;

/// How a questionnaire ended. Only kRated carries scores: a skip or a quit is never a score.
enum class TlxEnd {
  kRated,    ///< all answers given
  kSkipped,  ///< "skip": no questionnaire for this condition (reason asked)
  kQuit,     ///< "quit": the operator stops the session here
  kNoInput,  ///< the input ended (or an interrupt) before the last answer
};
struct TlxOutcome {
  TlxEnd end = TlxEnd::kNoInput;
  TlxResponse response;  ///< valid for kRated
  std::string reason;    ///< kSkipped: the reason typed (or a default)
};

/// Asks the six ratings (and, if `weights`, the 15 comparisons), one answer per line. A bad
/// answer (not a multiple of 5 in 0..100, not 1 / 2) is refused with the reason and asked again;
/// "skip" or "quit" (any case) at any question ends the questionnaire as such.
TlxOutcome run_tlx(const TlxAsk& ask, const TlxSay& say, const std::string& condition,
                   bool weights);

/// run_tlx on streams: prompts on `out`, answers from `in`; the response if rated, else nullopt.
std::optional<TlxResponse> ask_tlx(std::istream& in, std::ostream& out,
                                   const std::string& condition, bool weights);

/// One line of tlx.jsonl: a questionnaire's outcome for a participant's arm condition.
struct TlxRecord {
  std::string participant, session_id, arm;
  std::string time_utc;  ///< ISO 8601 UTC when it ended
  std::string status;    ///< "rated" | "skipped" | "quit"
  std::string reason;    ///< skipped / quit: why
  TlxResponse response;  ///< rated only
  /// Rated or skipped: the condition is settled and not asked again on a resume.
  bool settled() const { return status == "rated" || status == "skipped"; }
  nlohmann::json to_json() const;
  /// Throws std::runtime_error naming what is wrong (status, a rating out of range, ...).
  static TlxRecord from_json(const nlohmann::json& j);
};

/// A session's tlx.jsonl: every questionnaire outcome in order (a quit, then the rating of the
/// resume, are both kept). Rewritten atomically on each append: never a torn line.
class TlxLog {
 public:
  /// Reads `file` if it exists. Throws std::runtime_error with file:line on a malformed line.
  explicit TlxLog(std::string file);
  const std::string& file() const { return file_; }
  const std::vector<TlxRecord>& records() const { return records_; }
  /// The settling record of (participant, arm), if any (the last one).
  const TlxRecord* settled(const std::string& participant, const std::string& arm) const;
  void append(const TlxRecord& record);

 private:
  std::string file_;
  std::vector<TlxRecord> records_;
};

/// Per participant and arm, the record that counts: the settling one, else the last (a quit).
std::vector<TlxRecord> tlx_final(const std::vector<TlxRecord>& records);

/// The export (tlx.csv), one row per record given: participant,arm,status,time_utc,<6 ratings>,
/// <6 weights>,raw_score,weighted_score,reason; scores empty unless rated, weights empty unless
/// weighted (docs/data-formats.md).
std::string tlx_csv(const std::vector<TlxRecord>& records);

/// `ceac export`: SESSION_DIR/tlx.jsonl -> SESSION_DIR/tlx.csv (the tlx_final rows). The rows
/// written; nullopt, and nothing written, if the session has no tlx.jsonl. Throws
/// std::runtime_error naming file:line on a malformed tlx.jsonl.
std::optional<size_t> export_tlx(const std::string& session_dir);

/// Per condition: n, mean and SD (n - 1) of each subscale and of both scores (rated only).
nlohmann::json tlx_statistics(const std::vector<TlxResponse>& responses);

}  // namespace ceac::protocol
