#include "protocol/protocol.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"

namespace fs = std::filesystem;

namespace ceac::protocol {
namespace {

const std::vector<std::string> kArms{"natural", "prosthesis"};
const std::vector<std::string> kSpeeds{"SLOW", "MEDIUM", "FAST"};
const std::vector<std::string> kSizes{"large", "small"};
const std::vector<std::string> kModes{"ceac", "ccc", "locked"};
// Upper bounds: a protocol past them is a typo, not a study (the paper: 4 repetitions, 3 rounds).
constexpr int kMaxCount = 100;           // repetitions, rounds
constexpr double kMaxDuration_s = 3600;  // a training item, a trial's time-out
// A reaching target must be one the screen shows (ids 1..9, TaskState.active_target) and lie
// within reach above the screen: |x|, |y| <= 0.5 m from its centre, 0 <= depth <= 0.5 m.
constexpr int kMaxTargetId = 9;
constexpr double kMaxTargetOffset_m = 0.5;

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Every error says: file, key (full dotted path, list indices in brackets), value, reason.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const YAML::Node& node,
                         const std::string& why) const {
    std::string msg = source_ + ": key '" + key + "'";
    if (node && node.IsScalar()) msg += ": value '" + node.Scalar() + "'";
    throw ProtocolError(msg + ": " + why);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw ProtocolError(source_ + ": key '" + key + "': " + why);
  }

  void map_keys(const YAML::Node& node, const std::string& key,
                const std::vector<std::string>& known) const {
    if (!node.IsMap()) fail(key.empty() ? "<root>" : key, node, "must be a mapping");
    std::map<std::string, int> lines;  // yaml-cpp keeps duplicates and reads the first: refuse
    for (const auto& item : node) {
      const std::string k = item.first.as<std::string>();
      const std::string full = key.empty() ? k : key + "." + k;
      if (std::find(known.begin(), known.end(), k) == known.end())
        fail(full, "unknown key (known: " + join(known) + ")");
      const int line = item.first.Mark().line + 1;
      if (const auto [it, fresh] = lines.emplace(k, line); !fresh)
        fail(full, "duplicate key (lines " + std::to_string(it->second) + " and " +
                       std::to_string(line) + "); give each key once");
    }
  }

  template <typename T>
  T scalar(const YAML::Node& node, const std::string& key, const char* type) const {
    if (!node.IsScalar()) fail(key, node, std::string("must be a ") + type);
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      fail(key, node, std::string("is not a valid ") + type);
    }
  }
  std::string string_in(const YAML::Node& node, const std::string& key,
                        const std::vector<std::string>& choices) const {
    auto v = scalar<std::string>(node, key, "string");
    if (std::find(choices.begin(), choices.end(), v) == choices.end())
      fail(key, node, "must be one of: " + join(choices));
    return v;
  }
  int count(const YAML::Node& node, const std::string& key, int min) const {
    const int v = scalar<int>(node, key, "integer");
    if (v < min) fail(key, node, "must be >= " + std::to_string(min));
    if (v > kMaxCount)
      fail(key, node,
           "must be <= " + std::to_string(kMaxCount) + " (more makes a session of days)");
    return v;
  }
  double number(const YAML::Node& node, const std::string& key, double min_exclusive,
                bool allow_equal) const {
    const double v = scalar<double>(node, key, "number");
    if (!(allow_equal ? v >= min_exclusive : v > min_exclusive))
      fail(key, node, std::string("must be ") + (allow_equal ? ">= " : "> ") + fmt(min_exclusive));
    return v;
  }
  bool boolean(const YAML::Node& node, const std::string& key) const {
    return scalar<bool>(node, key, "boolean (true/false)");
  }
  void sequence(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence()) fail(key, node, "must be a list");
  }
  static std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

 private:
  std::string source_;
};

std::string idx(const std::string& key, size_t i) { return key + "[" + std::to_string(i) + "]"; }

std::vector<std::string> arm_list(const Reader& r, const YAML::Node& node, const std::string& key,
                                  bool both_required) {
  r.sequence(node, key);
  std::vector<std::string> arms;
  for (size_t i = 0; i < node.size(); ++i) {
    const auto arm = r.string_in(node[i], idx(key, i), kArms);
    if (std::find(arms.begin(), arms.end(), arm) != arms.end())
      r.fail(idx(key, i), node[i], "arm listed twice");
    arms.push_back(arm);
  }
  if (both_required && arms.size() != 2) r.fail(key, "must list both arms: natural, prosthesis");
  return arms;
}

ControllerSettings controller(const Reader& r, const YAML::Node& node, const std::string& key,
                              ControllerSettings c) {
  r.map_keys(node, key, {"mode", "deadzone_deg", "cutoff_hz", "gain_per_s"});
  if (node["mode"]) c.mode = r.string_in(node["mode"], key + ".mode", kModes);
  if (node["deadzone_deg"])
    c.deadzone_deg = r.number(node["deadzone_deg"], key + ".deadzone_deg", 0, true);
  if (node["cutoff_hz"]) c.cutoff_hz = r.number(node["cutoff_hz"], key + ".cutoff_hz", 0, false);
  if (node["gain_per_s"]) c.gain_per_s = r.number(node["gain_per_s"], key + ".gain_per_s", 0, true);
  return c;
}

// A geometry file must exist and parse (the task server would reject it mid-session otherwise).
std::string checked_file(const Reader& r, const Protocol& p, const YAML::Node& node,
                         const std::string& key, bool layout) {
  auto path = r.scalar<std::string>(node, key, "string");
  if (path.empty()) r.fail(key, node, "must not be empty");
  const std::string file = p.resolve(path);
  if (!fs::is_regular_file(file)) r.fail(key, node, "file not found: " + file);
  try {
    if (layout) {
      const auto l = tasks::load_layout(file);
      for (const auto& t : l.targets) {
        if (t.id > kMaxTargetId)
          r.fail(key, node,
                 "layout target " + std::to_string(t.id) + " out of range: ids are 1.." +
                     std::to_string(kMaxTargetId) + " (the screen shows one digit)");
        if (std::fabs(t.screen_m.x()) > kMaxTargetOffset_m ||
            std::fabs(t.screen_m.y()) > kMaxTargetOffset_m || t.depth_m > kMaxTargetOffset_m)
          r.fail(key, node,
                 "layout target " + std::to_string(t.id) +
                     " out of range: x, y and depth_m must lie within 0.5 m of the screen centre");
      }
    } else
      tasks::load_path(file);
  } catch (const ProtocolError&) {
    throw;
  } catch (const std::exception& e) {
    r.fail(key, node, std::string("unreadable ") + (layout ? "layout" : "path") + ": " + e.what());
  }
  return path;
}

}  // namespace

std::string Protocol::resolve(const std::string& path) const {
  const fs::path p(path);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (fs::path(root) / p).lexically_normal().string();
}

Protocol parse_protocol(const std::string& yaml_text, const std::string& source,
                        const std::string& dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ProtocolError(source + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                        ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  const Reader r(source);
  if (!root || root.IsNull()) throw ProtocolError(source + ": empty protocol file");
  r.map_keys(root, "",
             {"name", "description", "root", "arms", "controller", "training", "drawing",
              "reaching", "trial_timeout_s", "workload"});
  Protocol p;
  p.source = source;
  if (!root["name"]) r.fail("name", "missing required key");
  p.name = r.scalar<std::string>(root["name"], "name", "string");
  if (p.name.empty() || p.name.find_first_of("/ \t") != std::string::npos)
    r.fail("name", root["name"], "must be a non-empty word (no '/' or spaces)");
  if (root["description"])
    p.description = r.scalar<std::string>(root["description"], "description", "string");

  // Relative `root` is relative to the protocol file; default: the source tree, so that the
  // paths the recording carries are repository-relative ("experiment/paths/...").
  p.root = CEAC_SOURCE_DIR;
  if (root["root"]) {
    const fs::path rp(r.scalar<std::string>(root["root"], "root", "string"));
    p.root = (rp.is_absolute() ? rp : fs::path(dir) / rp).lexically_normal().string();
    if (!fs::is_directory(p.root)) r.fail("root", root["root"], "not a directory: " + p.root);
  }

  if (const auto arms = root["arms"]) {
    r.map_keys(arms, "arms", {"order", "first"});
    if (arms["order"])
      p.arm_order_rule = r.string_in(arms["order"], "arms.order", {"alternate", "fixed"});
    if (arms["first"]) p.first_arm_order = arm_list(r, arms["first"], "arms.first", true);
  }
  if (const auto c = root["controller"]) {
    r.map_keys(c, "controller", {"prosthesis", "natural"});
    if (c["prosthesis"])
      p.prosthesis = controller(r, c["prosthesis"], "controller.prosthesis", p.prosthesis);
    if (c["natural"]) p.natural = controller(r, c["natural"], "controller.natural", p.natural);
  }
  if (root["trial_timeout_s"])
    p.trial_timeout_s = r.number(root["trial_timeout_s"], "trial_timeout_s", 0, false);
  if (p.trial_timeout_s > kMaxDuration_s)
    r.fail("trial_timeout_s", root["trial_timeout_s"], "must be <= 3600 s");
  if (const auto w = root["workload"]) {
    r.map_keys(w, "workload", {"tlx", "weights"});
    if (w["tlx"]) p.workload_tlx = r.boolean(w["tlx"], "workload.tlx");
    if (w["weights"]) p.workload_weights = r.boolean(w["weights"], "workload.weights");
    if (p.workload_weights && !p.workload_tlx)
      r.fail("workload.weights", w["weights"], "needs workload.tlx: true (weights of what?)");
  }

  if (const auto t = root["training"]) {
    r.map_keys(t, "training", {"arms", "speed", "zone_feedback", "drawing", "reaching"});
    if (t["arms"]) p.training_arms = arm_list(r, t["arms"], "training.arms", false);
    if (t["speed"]) {
      std::vector<std::string> choices = kSpeeds;
      choices.push_back("");
      p.training_speed = r.string_in(t["speed"], "training.speed", choices);
    }
    if (t["zone_feedback"])
      p.training_zone_feedback = r.boolean(t["zone_feedback"], "training.zone_feedback");
    for (const char* task : {"drawing", "reaching"}) {
      const std::string key = std::string("training.") + task;
      const auto list = t[task];
      if (!list) continue;
      r.sequence(list, key);
      const char* file_key = std::string(task) == "drawing" ? "path" : "layout";
      for (size_t i = 0; i < list.size(); ++i) {
        const std::string k = idx(key, i);
        r.map_keys(list[i], k, {file_key, "duration_s"});
        if (!list[i][file_key]) r.fail(k + "." + file_key, "missing required key");
        if (!list[i]["duration_s"]) r.fail(k + ".duration_s", "missing required key");
        TrainingItem item;
        item.task = task;
        item.path =
            checked_file(r, p, list[i][file_key], k + "." + file_key, item.task == "reaching");
        item.duration_s = r.number(list[i]["duration_s"], k + ".duration_s", 0, false);
        if (item.duration_s > kMaxDuration_s)
          r.fail(k + ".duration_s", list[i]["duration_s"], "must be <= 3600 s");
        p.training.push_back(item);
      }
    }
  }

  if (const auto d = root["drawing"]) {
    r.map_keys(d, "drawing", {"sizes", "speeds", "repetitions", "zone_feedback"});
    for (const char* k : {"sizes", "speeds"})
      if (!d[k]) r.fail(std::string("drawing.") + k, "missing required key");
    r.sequence(d["sizes"], "drawing.sizes");
    if (d["sizes"].size() == 0) r.fail("drawing.sizes", "must not be empty");
    for (size_t i = 0; i < d["sizes"].size(); ++i) {
      const auto item = d["sizes"][i];
      const std::string k = idx("drawing.sizes", i);
      r.map_keys(item, k, {"size", "path"});
      if (!item["size"]) r.fail(k + ".size", "missing required key");
      if (!item["path"]) r.fail(k + ".path", "missing required key");
      DrawingSize s;
      s.size = r.string_in(item["size"], k + ".size", kSizes);
      for (const auto& other : p.drawing_sizes)
        if (other.size == s.size) r.fail(k + ".size", item["size"], "size listed twice");
      s.path = checked_file(r, p, item["path"], k + ".path", false);
      p.drawing_sizes.push_back(s);
    }
    r.sequence(d["speeds"], "drawing.speeds");
    if (d["speeds"].size() == 0) r.fail("drawing.speeds", "must not be empty");
    for (size_t i = 0; i < d["speeds"].size(); ++i) {
      const auto s = r.string_in(d["speeds"][i], idx("drawing.speeds", i), kSpeeds);
      if (std::find(p.drawing_speeds.begin(), p.drawing_speeds.end(), s) != p.drawing_speeds.end())
        r.fail(idx("drawing.speeds", i), d["speeds"][i], "speed listed twice");
      p.drawing_speeds.push_back(s);
    }
    if (d["repetitions"])
      p.drawing_repetitions = r.count(d["repetitions"], "drawing.repetitions", 1);
    if (d["zone_feedback"])
      p.drawing_zone_feedback = r.boolean(d["zone_feedback"], "drawing.zone_feedback");
  }

  if (const auto re = root["reaching"]) {
    r.map_keys(re, "reaching", {"practice", "recorded"});
    auto part = [&](const char* name, std::string& layout, int& rounds, int min_rounds) {
      const auto node = re[name];
      if (!node) return;
      const std::string k = std::string("reaching.") + name;
      r.map_keys(node, k, {"layout", "rounds"});
      if (!node["layout"]) r.fail(k + ".layout", "missing required key");
      if (!node["rounds"]) r.fail(k + ".rounds", "missing required key");
      layout = checked_file(r, p, node["layout"], k + ".layout", true);
      rounds = r.count(node["rounds"], k + ".rounds", min_rounds);
    };
    part("practice", p.reaching_practice_layout, p.reaching_practice_rounds, 0);
    part("recorded", p.reaching_layout, p.reaching_rounds, 1);
  }

  if (p.drawing_sizes.empty() && p.reaching_rounds == 0 && p.training.empty())
    throw ProtocolError(source + ": the protocol has no trials (no training, drawing or reaching)");
  // E.g. training only, for no arm (training.arms: []): nothing to run.
  if (expand(p, kArms).empty())
    throw ProtocolError(source + ": the protocol expands to zero trials");
  return p;
}

Protocol load_protocol(const std::string& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw ProtocolError(file + ": cannot open the protocol file");
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) throw ProtocolError(file + ": cannot read the protocol file");
  const fs::path abs = fs::absolute(file);
  return parse_protocol(text.str(), file, abs.parent_path().string());
}

std::optional<int> participant_number(const std::string& participant) {
  size_t end = participant.size();
  size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(participant[begin - 1]))) --begin;
  if (begin == end || end - begin > 9) return std::nullopt;
  return std::stoi(participant.substr(begin));
}

std::vector<std::string> parse_arm_order(const std::string& text) {
  std::vector<std::string> arms;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (std::find(kArms.begin(), kArms.end(), item) == kArms.end())
      throw ProtocolError("arm order '" + text + "': unknown arm '" + item +
                          "' (natural, prosthesis)");
    if (std::find(arms.begin(), arms.end(), item) != arms.end())
      throw ProtocolError("arm order '" + text + "': arm '" + item + "' listed twice");
    arms.push_back(item);
  }
  if (arms.size() != 2)
    throw ProtocolError("arm order '" + text + "': must name both arms, e.g. natural,prosthesis");
  return arms;
}

std::vector<std::string> arm_order_for(const Protocol& protocol, const std::string& participant,
                                       const std::vector<std::string>& override_order) {
  if (!override_order.empty()) return override_order;
  if (protocol.arm_order_rule == "fixed") return protocol.first_arm_order;
  const auto number = participant_number(participant);
  if (!number)
    throw ProtocolError("participant '" + participant +
                        "' has no number for the alternating arm order (arms.order: alternate); "
                        "name it like P07 or give --arm-order");
  if (*number % 2 == 1) return protocol.first_arm_order;
  return {protocol.first_arm_order[1], protocol.first_arm_order[0]};
}

const ControllerSettings& controller_for(const Protocol& protocol, const std::string& arm) {
  return arm == "prosthesis" ? protocol.prosthesis : protocol.natural;
}

std::vector<Trial> expand(const Protocol& p, const std::vector<std::string>& arm_order) {
  std::vector<Trial> trials;
  auto add = [&](Trial t) {
    t.file = p.resolve(t.path);
    trials.push_back(std::move(t));
  };
  for (const auto& arm : arm_order) {
    if (std::find(p.training_arms.begin(), p.training_arms.end(), arm) != p.training_arms.end()) {
      std::map<std::string, int> seen;  // the same file twice gets repetition 2
      for (const auto& item : p.training) {
        Trial t;
        t.arm = arm;
        t.task = item.task;
        t.block = "training";
        t.speed = item.task == "drawing" ? p.training_speed : "";
        t.path = item.path;
        t.zone_feedback = p.training_zone_feedback;
        t.duration_s = item.duration_s;
        const std::string stem = std::filesystem::path(item.path).stem().string();
        t.repetition = ++seen[item.task + "/" + stem];
        t.id = arm + "-training-" + item.task + "-" + stem + "-" + std::to_string(t.repetition);
        add(t);
      }
    }
    for (const auto& size : p.drawing_sizes)
      for (const auto& speed : p.drawing_speeds)
        for (int rep = 1; rep <= p.drawing_repetitions; ++rep) {
          Trial t;
          t.arm = arm;
          t.task = "drawing";
          t.block = "drawing";
          t.size = size.size;
          t.speed = speed;
          t.repetition = rep;
          t.path = size.path;
          t.zone_feedback = p.drawing_zone_feedback;
          t.id = arm + "-drawing-" + size.size + "-" + speed + "-" + std::to_string(rep);
          add(t);
        }
    auto rounds = [&](const std::string& block, const std::string& layout, int n) {
      for (int rep = 1; rep <= n; ++rep) {
        Trial t;
        t.arm = arm;
        t.task = "reaching";
        t.block = block;
        t.repetition = rep;
        t.path = layout;
        t.id = arm + "-" + block + "-" + std::to_string(rep);
        add(t);
      }
    };
    rounds("reaching_practice", p.reaching_practice_layout, p.reaching_practice_rounds);
    rounds("reaching", p.reaching_layout, p.reaching_rounds);
  }
  return trials;
}

}  // namespace ceac::protocol
