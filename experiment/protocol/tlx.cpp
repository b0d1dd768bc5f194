#include "protocol/tlx.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <map>
#include <ostream>
#include <stdexcept>

#include "protocol/session_store.hpp"

namespace ceac::protocol {

using nlohmann::json;

const std::array<const char*, kTlxScales>& tlx_scale_names() {
  static const std::array<const char*, kTlxScales> names = {
      "mental", "physical", "temporal", "performance", "effort", "frustration"};
  return names;
}

namespace {

// The NASA-TLX questions and their scale ends (Hart & Staveland 1988; NASA TLX paper-and-pencil
// form). Performance runs from good to poor, so that a high number is a high workload on every
// subscale.
struct Question {
  const char* title;
  const char* question;
  const char* low;
  const char* high;
};
const std::array<Question, kTlxScales>& questions() {
  static const std::array<Question, kTlxScales> q = {{
      {"Mental demand", "How mentally demanding was the task?", "very low", "very high"},
      {"Physical demand", "How physically demanding was the task?", "very low", "very high"},
      {"Temporal demand", "How hurried or rushed was the pace of the task?", "very low",
       "very high"},
      {"Performance", "How successful were you in accomplishing what you were asked to do?",
       "perfect", "failure"},
      {"Effort", "How hard did you have to work to accomplish your level of performance?",
       "very low", "very high"},
      {"Frustration", "How insecure, discouraged, irritated, stressed and annoyed were you?",
       "very low", "very high"},
  }};
  return q;
}

std::string trimmed(const std::string& line) {
  const auto b = line.find_first_not_of(" \t\r"), e = line.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : line.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::optional<int> to_int(const std::string& s) {
  if (s.empty() || s.size() > 3) return std::nullopt;
  for (char c : s)
    if (c < '0' || c > '9') return std::nullopt;
  return std::stoi(s);
}

std::string fmt4(double v) {
  char num[32];
  std::snprintf(num, sizeof num, "%.4f", v);
  return num;
}

// No quoting in the project's CSV reader (util/csv.hpp): a free-text cell loses its separators.
std::string plain_cell(std::string s) {
  for (char& c : s)
    if (c == ',' || c == '"' || c == '\n' || c == '\r') c = ';';
  return s;
}

int checked_int(const json& j, const std::string& key, int lo, int hi, int step) {
  if (!j.is_number_integer()) throw std::runtime_error("'" + key + "' is not an integer");
  const int v = j.get<int>();
  if (v < lo || v > hi || v % step != 0)
    throw std::runtime_error("'" + key + "' = " + std::to_string(v) + " out of range");
  return v;
}

}  // namespace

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

json TlxResponse::to_json() const {
  json j = {{"condition", condition}, {"raw_score", raw_score()}};
  for (int i = 0; i < kTlxScales; ++i) j["rating"][tlx_scale_names()[i]] = rating[i];
  if (weighted) {
    for (int i = 0; i < kTlxScales; ++i) j["weight"][tlx_scale_names()[i]] = weight[i];
    j["weighted_score"] = weighted_score();
  }
  return j;
}

TlxOutcome run_tlx(const TlxAsk& ask, const TlxSay& say, const std::string& condition,
                   bool weights) {
  TlxOutcome o;
  o.response.condition = condition;
  // One answer: the value, or the end of the questionnaire (skip / quit / no input).
  auto answer = [&](const std::string& prompt) -> std::optional<std::string> {
    const auto line = ask(prompt);
    if (!line) {
      o.end = TlxEnd::kNoInput;
      return std::nullopt;
    }
    const std::string a = trimmed(*line);
    if (lower(a) == "quit" || lower(a) == "q") {
      o.end = TlxEnd::kQuit;
      return std::nullopt;
    }
    if (lower(a) == "skip") {
      o.end = TlxEnd::kSkipped;
      const auto why = ask("  skip the NASA-TLX of the " + condition + " condition - reason: ");
      o.reason = why ? trimmed(*why) : "";
      if (o.reason.empty()) o.reason = "skipped by the operator";
      return std::nullopt;
    }
    return a;
  };
  say("NASA-TLX after the " + condition +
      " condition (answer each line; 'skip' to leave it out, 'quit' to stop the session)");
  for (int i = 0; i < kTlxScales; ++i) {
    const Question& q = questions()[i];
    for (;;) {
      const auto a = answer("  " + std::string(q.title) + " - " + q.question + " (0 " + q.low +
                            " .. 100 " + q.high + ", steps of 5): ");
      if (!a) return o;
      const auto v = to_int(*a);
      if (v && *v <= 100 && *v % 5 == 0) {
        o.response.rating[i] = *v;
        break;
      }
      say("  '" + *a + "' refused: " + tlx_scale_names()[i] +
          " needs a multiple of 5 between 0 and 100 (or skip / quit)");
    }
  }
  if (weights) {
    o.response.weighted = true;
    say("Which of the two contributed more to the workload of the " + condition +
        " condition? (1 or 2)");
    for (int i = 0; i < kTlxScales; ++i)
      for (int k = i + 1; k < kTlxScales; ++k)
        for (;;) {
          const auto a = answer("  1) " + std::string(questions()[i].title) + "  2) " +
                                questions()[k].title + ": ");
          if (!a) return o;
          if (*a == "1" || *a == "2") {
            ++o.response.weight[*a == "1" ? i : k];
            break;
          }
          say("  '" + *a + "' refused: 1 or 2 (or skip / quit)");
        }
  }
  o.end = TlxEnd::kRated;
  return o;
}

std::optional<TlxResponse> ask_tlx(std::istream& in, std::ostream& out,
                                   const std::string& condition, bool weights) {
  const auto o = run_tlx(
      [&](const std::string& prompt) -> std::optional<std::string> {
        out << prompt << std::flush;
        std::string line;
        if (!std::getline(in, line)) return std::nullopt;
        return line;
      },
      [&](const std::string& text) { out << text << "\n"; }, condition, weights);
  if (o.end != TlxEnd::kRated) return std::nullopt;
  return o.response;
}

json TlxRecord::to_json() const {
  json j = {{"participant", participant}, {"session_id", session_id}, {"arm", arm},
            {"time_utc", time_utc},       {"status", status},         {"reason", reason}};
  if (status == "rated") {
    const json r = response.to_json();
    j["weighted"] = response.weighted;
    j["rating"] = r["rating"];
    j["raw_score"] = r["raw_score"];
    if (response.weighted) {
      j["weight"] = r["weight"];
      j["weighted_score"] = r["weighted_score"];
    }
  }
  return j;
}

TlxRecord TlxRecord::from_json(const json& j) {
  if (!j.is_object()) throw std::runtime_error("not a JSON object");
  TlxRecord r;
  auto str = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_string())
      throw std::runtime_error(std::string("'") + key + "' missing or not a string");
    return j[key].get<std::string>();
  };
  r.participant = str("participant");
  r.session_id = j.value("session_id", "");
  r.arm = str("arm");
  r.time_utc = j.value("time_utc", "");
  r.status = str("status");
  r.reason = j.value("reason", "");
  if (r.status != "rated" && r.status != "skipped" && r.status != "quit")
    throw std::runtime_error("status '" + r.status + "' is not rated, skipped or quit");
  r.response.condition = r.arm;
  if (r.status != "rated") return r;
  if (!j.contains("rating") || !j["rating"].is_object())
    throw std::runtime_error("a rated record without 'rating'");
  r.response.weighted = j.value("weighted", false);
  int sum = 0;
  for (int i = 0; i < kTlxScales; ++i) {
    const std::string n = tlx_scale_names()[i];
    r.response.rating[i] = checked_int(j["rating"].value(n, json()), "rating." + n, 0, 100, 5);
    if (r.response.weighted) {
      if (!j.contains("weight")) throw std::runtime_error("a weighted record without 'weight'");
      r.response.weight[i] = checked_int(j["weight"].value(n, json()), "weight." + n, 0, 5, 1);
      sum += r.response.weight[i];
    }
  }
  if (r.response.weighted && sum != 15)
    throw std::runtime_error("the weights sum to " + std::to_string(sum) + ", not 15");
  return r;
}

TlxLog::TlxLog(std::string file) : file_(std::move(file)) {
  std::ifstream in(file_);
  if (!in) return;  // none yet
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (trimmed(line).empty()) continue;
    try {
      records_.push_back(TlxRecord::from_json(json::parse(line)));
    } catch (const std::exception& e) {
      throw std::runtime_error(file_ + ":" + std::to_string(n) + ": " + e.what());
    }
  }
}

const TlxRecord* TlxLog::settled(const std::string& participant, const std::string& arm) const {
  for (auto it = records_.rbegin(); it != records_.rend(); ++it)
    if (it->participant == participant && it->arm == arm && it->settled()) return &*it;
  return nullptr;
}

void TlxLog::append(const TlxRecord& record) {
  std::string text;
  for (const auto& r : records_) text += r.to_json().dump() + "\n";
  text += record.to_json().dump() + "\n";
  write_file_atomic(file_, text);
  records_.push_back(record);
}

std::vector<TlxRecord> tlx_final(const std::vector<TlxRecord>& records) {
  std::vector<TlxRecord> out;  // in order of each (participant, arm)'s first record
  for (const auto& r : records) {
    auto it = std::find_if(out.begin(), out.end(), [&](const TlxRecord& o) {
      return o.participant == r.participant && o.arm == r.arm;
    });
    if (it == out.end())
      out.push_back(r);
    else if (r.settled() || !it->settled())
      *it = r;
  }
  return out;
}

std::string tlx_csv(const std::vector<TlxRecord>& records) {
  std::string out = "participant,arm,status,time_utc";
  for (const char* n : tlx_scale_names()) out += std::string(",") + n;
  for (const char* n : tlx_scale_names()) out += std::string(",weight_") + n;
  out += ",raw_score,weighted_score,reason\n";
  for (const auto& rec : records) {
    const TlxResponse& r = rec.response;
    const bool rated = rec.status == "rated";
    out += plain_cell(rec.participant) + "," + plain_cell(rec.arm) + "," + rec.status + "," +
           plain_cell(rec.time_utc);
    for (int v : r.rating) out += rated ? "," + std::to_string(v) : std::string(",");
    for (int v : r.weight) out += rated && r.weighted ? "," + std::to_string(v) : std::string(",");
    out += rated ? "," + fmt4(r.raw_score()) : std::string(",");
    out += rated && r.weighted ? "," + fmt4(r.weighted_score()) : std::string(",");
    out += "," + plain_cell(rec.reason) + "\n";
  }
  return out;
}

std::optional<size_t> export_tlx(const std::string& session_dir) {
  const std::string file = session_dir + "/tlx.jsonl";
  if (!std::ifstream(file)) return std::nullopt;
  const auto rows = tlx_final(TlxLog(file).records());
  write_file_atomic(session_dir + "/tlx.csv", tlx_csv(rows));
  return rows.size();
}

json tlx_statistics(const std::vector<TlxResponse>& responses) {
  std::map<std::string, std::map<std::string, std::vector<double>>> v;
  for (const TlxResponse& r : responses) {
    auto& c = v[r.condition];
    for (int i = 0; i < kTlxScales; ++i) c[tlx_scale_names()[i]].push_back(r.rating[i]);
    c["raw_score"].push_back(r.raw_score());
    if (r.weighted) c["weighted_score"].push_back(r.weighted_score());
  }
  json out = json::object();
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

}  // namespace ceac::protocol
