#pragma once
// YAML configuration into plain structs. Every error names the file, the key and the bad value.
//
//   ConfigReader r(yaml_node, "controller.yaml");
//   cfg.period_s = r.get("loop.period_s", cfg.period_s, positive);   // optional with default
//   cfg.mode = r.require<std::string>("mode");                         // required
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace ceac::util {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A rule on a value: empty if fine, else what it must be ("must be > 0").
template <typename T>
using Rule = std::function<std::optional<std::string>(const T&)>;

Rule<double> positive();
Rule<double> non_negative();
Rule<double> in_range(double lo, double hi);
Rule<std::string> one_of(std::vector<std::string> choices);

/// Throws ConfigError if any mapping in the document has a key twice ("source: duplicate key
/// 'limits.max_velocity_deg_s' at line 9 (first at line 4)"). yaml-cpp 0.7 keeps both entries
/// and `node[key]` answers the first, so the second was silently not the one in force.
void reject_duplicate_keys(const YAML::Node& root, const std::string& source);

class ConfigReader {
 public:
  ConfigReader(const YAML::Node& root, std::string source);
  /// A reader of a node inside a file whose keys are reported under `prefix` ("processes[2]").
  ConfigReader(const YAML::Node& root, std::string source, std::string prefix);
  /// Loads a YAML file. Throws ConfigError naming the file on I/O or syntax errors, and on a key
  /// given twice in one mapping (reject_duplicate_keys).
  static ConfigReader from_file(const std::string& path);

  bool has(const std::string& dotted_key) const;

  template <typename T>
  T get(const std::string& dotted_key, const T& fallback, const Rule<T>& rule = {}) const {
    YAML::Node node = find(dotted_key);
    if (!node) return fallback;
    return convert<T>(node, dotted_key, rule);
  }

  template <typename T>
  T require(const std::string& dotted_key, const Rule<T>& rule = {}) const {
    YAML::Node node = find(dotted_key);
    if (!node) throw ConfigError(source_ + ": missing required key '" + dotted_key + "'");
    return convert<T>(node, dotted_key, rule);
  }

  /// A sub-tree as its own reader (keys reported with their full path).
  ConfigReader child(const std::string& dotted_key) const;
  YAML::Node node(const std::string& dotted_key) const { return find(dotted_key); }
  const std::string& source() const { return source_; }

  /// Throws if the mapping at `dotted_key` ("" = root) has keys not in `known` (typo guard).
  void reject_unknown(const std::string& dotted_key, const std::vector<std::string>& known) const;

 private:
  YAML::Node find(const std::string& dotted_key) const;
  std::string full(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }

  template <typename T>
  T convert(const YAML::Node& node, const std::string& key, const Rule<T>& rule) const {
    T value;
    try {
      value = node.as<T>();
    } catch (const YAML::Exception&) {
      throw ConfigError(source_ + ": key '" + full(key) + "': value '" + scalar_text(node) +
                        "' is not a valid " + type_name<T>());
    }
    // No setting of the platform means anything at .inf or .nan (YAML accepts both as floats);
    // a limit of .inf would disable the limit.
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value))
        throw ConfigError(source_ + ": key '" + full(key) + "': value '" + scalar_text(node) +
                          "' is not a finite number");
    }
    if (rule) {
      if (auto why = rule(value))
        throw ConfigError(source_ + ": key '" + full(key) + "': value '" + scalar_text(node) +
                          "' " + *why);
    }
    return value;
  }

  static std::string scalar_text(const YAML::Node& node);
  template <typename T>
  static const char* type_name() {
    return "value of the expected type";
  }

  YAML::Node root_;
  std::string source_;
  std::string prefix_;
};

template <>
inline const char* ConfigReader::type_name<double>() {
  return "number";
}
template <>
inline const char* ConfigReader::type_name<int>() {
  return "integer";
}
template <>
inline const char* ConfigReader::type_name<unsigned>() {
  return "non-negative integer";
}
template <>
inline const char* ConfigReader::type_name<bool>() {
  return "boolean (true/false)";
}
template <>
inline const char* ConfigReader::type_name<std::string>() {
  return "string";
}
template <>
inline const char* ConfigReader::type_name<std::vector<double>>() {
  return "list of numbers";
}

}  // namespace ceac::util
