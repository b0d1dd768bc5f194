#include "recording/dump.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <stdexcept>

#include "recording/codec.hpp"
#include "recording/fields.hpp"

namespace ceac::recording {

namespace {

using fields::Json;

// Decodes one topic's payload into its fields; one Codec per topic (not thread-safe, like Codec).
// clang-tidy 14 flags the implicit destructor: nlohmann::json's destructor grows a std::vector,
// whose catch (...) { throw; } it counts as an exception; only bad_alloc could come out.
// NOLINTNEXTLINE(bugprone-exception-escape)
struct TopicDecoder {
  std::string type;
  std::function<bool(const std::vector<uint8_t>&, Json&)> decode;
  Json defaults;  // a default-constructed sample: fixes the CSV columns
};

std::map<std::string, TopicDecoder> make_decoders() {
  std::map<std::string, TopicDecoder> decoders;
  for_each_topic([&](auto tag) {
    using Tag = decltype(tag);
    auto codec = std::make_shared<Codec<Tag>>();
    TopicDecoder d;
    d.type = codec->type_name();
    d.decode = [codec](const std::vector<uint8_t>& bytes, Json& out) {
      typename Tag::type sample;
      if (!codec->deserialize(bytes, sample)) return false;
      out = fields::to_json(sample);
      return true;
    };
    d.defaults = fields::to_json(typename Tag::type{});
    decoders.emplace(Tag::name, std::move(d));
  });
  return decoders;
}

const TopicDecoder& decoder_for(std::map<std::string, TopicDecoder>& decoders,
                                const std::string& topic) {
  auto it = decoders.find(topic);
  if (it == decoders.end())
    throw std::invalid_argument("unknown topic '" + topic + "' (ceac dump --list-topics)");
  return it->second;
}

// Flattened (column, value) pairs of a sample, in field order.
void flatten(const std::string& prefix, const Json& j,
             std::vector<std::pair<std::string, Json>>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      flatten(prefix.empty() ? it.key() : prefix + "." + it.key(), it.value(), out);
  } else if (j.is_array() && !j.empty() && j.front().is_primitive()) {
    for (size_t i = 0; i < j.size(); ++i)
      out.emplace_back(prefix + "[" + std::to_string(i) + "]", j[i]);
  } else {
    out.emplace_back(prefix, j);  // a primitive, or a sequence of structs (one JSON cell)
  }
}

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

// A cell: strings as they are (quoted if needed), numbers in their shortest exact form, NaN as
// "nan" (which Python's float() and pandas read), booleans as 0 / 1, structs as JSON.
std::string csv_cell(const Json& v) {
  if (v.is_string()) return csv_quote(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isnan(d)) return "nan";
    if (std::isinf(d)) return d > 0 ? "inf" : "-inf";
  }
  if (v.is_null()) return "";
  return csv_quote(v.dump());
}

}  // namespace

std::vector<std::string> dumpable_topics() {
  std::vector<std::string> names;
  for_each_topic([&](auto tag) { names.push_back(decltype(tag)::name); });
  return names;
}

DumpResult dump_jsonl(const StoreReader& store, const std::vector<std::string>& topics,
                      std::ostream& out) {
  auto decoders = make_decoders();
  DumpResult result;
  SampleQuery q;
  q.topics = topics;
  q.order_by_receipt = false;
  store.for_each(q, [&](const TopicRow& t, const Record& r) {
    auto it = decoders.find(t.name);
    if (it == decoders.end()) {
      ++result.unknown_topic;
      return true;
    }
    Json line = {{"topic", t.name},
                 {"type", t.type},
                 {"source_ns", r.source_ns},
                 {"receipt_ns", r.receipt_ns},
                 {"writer_guid", r.writer_guid},
                 {"seq", r.seq}};
    Json data;
    if (it->second.decode(r.payload, data)) {
      line["data"] = std::move(data);
    } else {
      line["data"] = nullptr;
      line["error"] = "undecodable payload";
      ++result.undecodable;
    }
    // NaN (e.g. an untracked joint angle) is written as null: JSON has no NaN.
    out << line.dump(-1, ' ', false, Json::error_handler_t::replace) << '\n';
    ++result.samples[t.name];
    return true;
  });
  if (!out) throw std::runtime_error("cannot write the dump");
  return result;
}

std::vector<std::string> csv_columns(const std::string& topic) {
  auto decoders = make_decoders();
  std::vector<std::pair<std::string, Json>> cells;
  flatten("", decoder_for(decoders, topic).defaults, cells);
  std::vector<std::string> columns{"source_ns", "receipt_ns", "writer_guid", "seq"};
  for (auto& [name, value] : cells) columns.push_back(name);
  return columns;
}

DumpResult dump_csv(const StoreReader& store, const std::string& topic, std::ostream& out) {
  auto decoders = make_decoders();
  const TopicDecoder& decoder = decoder_for(decoders, topic);
  const std::vector<std::string> columns = csv_columns(topic);
  for (size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << '\n';
  DumpResult result;
  SampleQuery q;
  q.topics = {topic};
  q.order_by_receipt = false;
  std::vector<std::pair<std::string, Json>> cells;
  store.for_each(q, [&](const TopicRow&, const Record& r) {
    Json data;
    out << r.source_ns << ',' << r.receipt_ns << ',' << r.writer_guid << ',' << r.seq;
    if (!decoder.decode(r.payload, data)) {
      ++result.undecodable;
      for (size_t i = 4; i < columns.size(); ++i) out << ',';  // an empty row says "undecodable"
    } else {
      cells.clear();
      flatten("", data, cells);
      for (const auto& [name, value] : cells) out << ',' << csv_cell(value);
    }
    out << '\n';
    ++result.samples[topic];
    return true;
  });
  if (!out) throw std::runtime_error("cannot write the dump");
  return result;
}

std::vector<std::string> dumpable_tables() { return {"gaps", "logger_runs"}; }

uint64_t dump_table(const StoreReader& store, const std::string& table, bool csv,
                    std::ostream& out) {
  std::vector<std::string> columns;
  std::vector<std::vector<Json>> rows;
  if (table == "gaps") {
    columns = {"id",          "kind",       "topic",     "writer_guid", "service",
               "host",        "start_ns",   "end_ns",    "duration_s",  "period_s",
               "threshold_s", "seq_before", "seq_after", "samples_lost"};
    for (const GapRecord& g : store.gaps())
      rows.push_back({g.id, g.kind, g.topic, g.writer_guid, g.service, g.host, g.start_ns, g.end_ns,
                      g.duration_s(), g.period_s, g.threshold_s, g.seq_before, g.seq_after,
                      g.samples_lost});
  } else if (table == "logger_runs") {
    columns = {"id", "start_ns", "stop_ns", "software_version"};
    for (const LoggerRun& r : store.logger_runs())
      rows.push_back({r.id, r.start_ns, r.stop_ns, r.software_version});
  } else {
    throw std::invalid_argument("no table '" + table + "' to dump (gaps, logger_runs)");
  }
  if (csv) {
    for (size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
    out << '\n';
    for (const auto& row : rows) {
      for (size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << csv_cell(row[i]);
      out << '\n';
    }
  } else {
    for (const auto& row : rows) {
      Json line = Json::object();
      for (size_t i = 0; i < row.size(); ++i) line[columns[i]] = row[i];
      out << line.dump() << '\n';
    }
  }
  if (!out) throw std::runtime_error("cannot write the dump");
  return rows.size();
}

std::string csv_file_name(const std::string& topic) {
  std::string name = topic;
  for (char& c : name)
    if (c == '/') c = '_';
  return name + ".csv";
}

}  // namespace ceac::recording
