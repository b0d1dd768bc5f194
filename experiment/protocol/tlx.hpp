#pragma once
// NASA-TLX (Hart & Staveland 1988) after an arm condition: six subscales rated 0-100 in steps of
// 5, optionally weighted by the 15 pairwise comparisons (weight = times a subscale was chosen,
// 0-5, summing to 15). Pure: the questionnaire reads any std::istream (the operator's terminal,
// or a script in tests) and prompts on any std::ostream. Issue 20; the session runner's hook,
// the export and `ceac report` are not wired yet (docs/simulation.md).
#include <array>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ceac::protocol {

constexpr int kTlxScales = 6;
/// mental, physical, temporal, performance, effort, frustration.
const std::array<const char*, kTlxScales>& tlx_scale_names();

struct TlxResponse {
  std::string condition;                 ///< e.g. "prosthesis"
  std::array<int, kTlxScales> rating{};  ///< 0..100, multiples of 5
  bool weighted = false;
  std::array<int, kTlxScales> weight{};  ///< 0..5, sum 15 (weighted only)
  double raw_score() const;              ///< mean of the ratings (Raw TLX)
  double weighted_score() const;         ///< sum(w r) / 15; the raw score if not weighted
  nlohmann::json to_json() const;
};

/// Asks the six ratings (and, if `weights`, the 15 comparisons) on `out`, reading answers from
/// `in` one per line; a bad answer (not a multiple of 5 in 0..100, not 1 / 2) is refused with the
/// reason and asked again. nullopt if `in` ends first.
/// The export (one row per response): participant,condition,<6 ratings>,<6 weights>,raw,weighted.
std::string tlx_csv(const std::vector<std::pair<std::string, TlxResponse>>& by_participant);

/// Per condition: n, mean and SD (n - 1) of each subscale and of both scores.
nlohmann::json tlx_statistics(const std::vector<TlxResponse>& responses);

std::optional<TlxResponse> ask_tlx(std::istream& in, std::ostream& out,
                                   const std::string& condition, bool weights);

}  // namespace ceac::protocol
