#include "util/config.hpp"

#include <algorithm>
#include <filesystem>
#include <ios>
#include <map>
#include <sstream>

namespace ceac::util {

Rule<double> positive() {
  return [](const double& v) -> std::optional<std::string> {
    if (!(v > 0.0)) return std::string("must be > 0");
    return std::nullopt;
  };
}

Rule<double> non_negative() {
  return [](const double& v) -> std::optional<std::string> {
    if (!(v >= 0.0)) return std::string("must be >= 0");
    return std::nullopt;
  };
}

Rule<double> in_range(double lo, double hi) {
  return [lo, hi](const double& v) -> std::optional<std::string> {
    if (!(v >= lo && v <= hi)) {
      std::ostringstream out;
      out << "must be in [" << lo << ", " << hi << "]";
      return out.str();
    }
    return std::nullopt;
  };
}

Rule<std::string> one_of(std::vector<std::string> choices) {
  return [choices = std::move(choices)](const std::string& v) -> std::optional<std::string> {
    if (std::find(choices.begin(), choices.end(), v) != choices.end()) return std::nullopt;
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    return "must be one of: " + list;
  };
}

namespace {
// Line numbers are 1-based in messages (yaml-cpp's Mark is 0-based).
int line_of(const YAML::Node& node) { return node.Mark().line + 1; }

void check_duplicates(const YAML::Node& node, const std::string& path, const std::string& source) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      check_duplicates(node[i], path + "[" + std::to_string(i) + "]", source);
  } else if (node.IsMap()) {
    std::map<std::string, int> first_line;  // key -> the line it was first given on
    for (const auto& item : node) {
      // A non-scalar key (`? [a, b]`) is compared by its text; no config uses one.
      const std::string key = item.first.IsScalar() ? item.first.Scalar() : YAML::Dump(item.first);
      const std::string where = path.empty() ? key : path + "." + key;
      const auto [it, inserted] = first_line.emplace(key, line_of(item.first));
      if (!inserted)
        throw ConfigError(source + ": duplicate key '" + where + "' at line " +
                          std::to_string(line_of(item.first)) + " (first at line " +
                          std::to_string(it->second) + ")");
      check_duplicates(item.second, where, source);
    }
  }
}
}  // namespace

void reject_duplicate_keys(const YAML::Node& root, const std::string& source) {
  check_duplicates(root, "", source);
}

ConfigReader::ConfigReader(const YAML::Node& root, std::string source)
    : root_(root), source_(std::move(source)) {}

ConfigReader::ConfigReader(const YAML::Node& root, std::string source, std::string prefix)
    : root_(root), source_(std::move(source)), prefix_(std::move(prefix)) {}

ConfigReader ConfigReader::from_file(const std::string& path) {
  // A directory opens as a stream and fails on the first read with an error that names no file.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a directory, not a configuration file (give the YAML file)");
  try {
    YAML::Node root = YAML::LoadFile(path);
    reject_duplicate_keys(root, path);
    return ConfigReader(root, path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open the configuration file");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                      ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  } catch (const std::ios_base::failure& e) {
    throw ConfigError(path + ": cannot read the configuration file: " + e.what());
  }
}

YAML::Node ConfigReader::find(const std::string& dotted_key) const {
  // Clone-free walk: YAML::Node assignment rebinds, so walk with fresh handles.
  std::vector<YAML::Node> chain{root_};
  std::stringstream keys(dotted_key);
  std::string part;
  while (std::getline(keys, part, '.')) {
    const YAML::Node& current = chain.back();
    if (!current || !current.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    YAML::Node next = current[part];
    if (!next) return YAML::Node(YAML::NodeType::Undefined);
    chain.push_back(next);
  }
  return chain.back();
}

bool ConfigReader::has(const std::string& dotted_key) const {
  return static_cast<bool>(find(dotted_key));
}

ConfigReader ConfigReader::child(const std::string& dotted_key) const {
  ConfigReader reader(find(dotted_key), source_);
  reader.prefix_ = full(dotted_key);
  return reader;
}

void ConfigReader::reject_unknown(const std::string& dotted_key,
                                  const std::vector<std::string>& known) const {
  YAML::Node map = dotted_key.empty() ? root_ : find(dotted_key);
  if (!map || map.IsNull()) return;
  // A section given as a list or a scalar (limits: 5) left every key at its default, unseen.
  if (!map.IsMap())
    throw ConfigError(source_ + ": key '" +
                      (dotted_key.empty() ? std::string("(the file)") : full(dotted_key)) +
                      "' must be a mapping, not " + scalar_text(map));
  for (const auto& item : map) {
    const auto key = item.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      const std::string where = dotted_key.empty() ? key : dotted_key + "." + key;
      throw ConfigError(source_ + ": unknown key '" + full(where) + "'");
    }
  }
}

std::string ConfigReader::scalar_text(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  if (node.IsSequence()) return "<sequence>";
  if (node.IsMap()) return "<mapping>";
  return "<null>";
}

}  // namespace ceac::util
