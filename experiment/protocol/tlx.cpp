#include "protocol/tlx.hpp"

#include <cmath>
#include <cstdio>
#include <istream>
#include <map>
#include <ostream>

namespace ceac::protocol {

const std::array<const char*, kTlxScales>& tlx_scale_names() {
  static const std::array<const char*, kTlxScales> names = {
      "mental", "physical", "temporal", "performance", "effort", "frustration"};
  return names;
}

double TlxResponse::raw_score() const {
  double s = 0;
  for (int r : rating) s += r;
  return s / kTlxScales;
}

double TlxResponse::weighted_score() const {
  if (!weighted) return raw_score();
  double s = 0;
  for (int i = 0; i < kTlxScales; ++i) s += weight[i] * rating[i];
  return s / 15.0;
}

nlohmann::json TlxResponse::to_json() const {
  nlohmann::json j = {{"condition", condition}, {"raw_score", raw_score()}};
  for (int i = 0; i < kTlxScales; ++i) j["rating"][tlx_scale_names()[i]] = rating[i];
  if (weighted) {
    for (int i = 0; i < kTlxScales; ++i) j["weight"][tlx_scale_names()[i]] = weight[i];
    j["weighted_score"] = weighted_score();
  }
  return j;
}

std::string tlx_csv(const std::vector<std::pair<std::string, TlxResponse>>& rows) {
  std::string out = "participant,condition";
  for (const char* n : tlx_scale_names()) out += std::string(",") + n;
  for (const char* n : tlx_scale_names()) out += std::string(",weight_") + n;
  out += ",raw_score,weighted_score\n";
  char num[32];
  for (const auto& [participant, r] : rows) {
    out += participant + "," + r.condition;
    for (int v : r.rating) out += "," + std::to_string(v);
    for (int v : r.weight) out += r.weighted ? "," + std::to_string(v) : std::string(",");
    std::snprintf(num, sizeof num, ",%.4f", r.raw_score());
    out += num;
    if (r.weighted) {
      std::snprintf(num, sizeof num, ",%.4f", r.weighted_score());
      out += num;
    } else {
      out += ",";
    }
    out += "\n";
  }
  return out;
}

nlohmann::json tlx_statistics(const std::vector<TlxResponse>& responses) {
  std::map<std::string, std::map<std::string, std::vector<double>>> v;
  for (const TlxResponse& r : responses) {
    auto& c = v[r.condition];
    for (int i = 0; i < kTlxScales; ++i) c[tlx_scale_names()[i]].push_back(r.rating[i]);
    c["raw_score"].push_back(r.raw_score());
    if (r.weighted) c["weighted_score"].push_back(r.weighted_score());
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [condition, by_name] : v)
    for (const auto& [name, xs] : by_name) {
      double m = 0, q = 0;
      for (double x : xs) m += x;
      m /= static_cast<double>(xs.size());
      for (double x : xs) q += (x - m) * (x - m);
      const double sd = xs.size() > 1 ? std::sqrt(q / static_cast<double>(xs.size() - 1)) : 0.0;
      out[condition][name] = {{"n", xs.size()}, {"mean", m}, {"sd", sd}};
    }
  return out;
}

namespace {
// One answer line; nullopt at the end of the input.
std::optional<std::string> answer(std::istream& in) {
  std::string line;
  if (!std::getline(in, line)) return std::nullopt;
  const auto b = line.find_first_not_of(" \t\r"), e = line.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : line.substr(b, e - b + 1);
}

std::optional<int> to_int(const std::string& s) {
  if (s.empty() || s.size() > 3) return std::nullopt;
  for (char c : s)
    if (c < '0' || c > '9') return std::nullopt;
  return std::stoi(s);
}
}  // namespace

std::optional<TlxResponse> ask_tlx(std::istream& in, std::ostream& out,
                                   const std::string& condition, bool weights) {
  TlxResponse r;
  r.condition = condition;
  out << "NASA-TLX after the " << condition << " condition\n";
  for (int i = 0; i < kTlxScales; ++i)
    for (;;) {
      out << "  " << tlx_scale_names()[i] << " (0-100, steps of 5): " << std::flush;
      const auto a = answer(in);
      if (!a) return std::nullopt;
      const auto v = to_int(*a);
      if (v && *v <= 100 && *v % 5 == 0) {
        r.rating[i] = *v;
        break;
      }
      out << "  '" << *a << "' refused: a multiple of 5 between 0 and 100\n";
    }
  if (!weights) return r;
  r.weighted = true;
  out << "Which contributed more to your workload? (1 or 2)\n";
  for (int i = 0; i < kTlxScales; ++i)
    for (int k = i + 1; k < kTlxScales; ++k)
      for (;;) {
        out << "  1) " << tlx_scale_names()[i] << "  2) " << tlx_scale_names()[k] << ": "
            << std::flush;
        const auto a = answer(in);
        if (!a) return std::nullopt;
        if (*a == "1" || *a == "2") {
          ++r.weight[*a == "1" ? i : k];
          break;
        }
        out << "  '" << *a << "' refused: 1 or 2\n";
      }
  return r;
}

}  // namespace ceac::protocol
