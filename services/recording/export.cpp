#include "recording/export.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "contracts/contracts.hpp"
#include "protocol/tlx.hpp"
#include "recording/build_info.hpp"
#include "recording/clock_correction.hpp"
#include "recording/codec.hpp"
#include "recording/data_dictionary.hpp"
#include "recording/store.hpp"

namespace ceac::recording {

namespace fs = std::filesystem;
using contracts::SessionEventKind;
using nlohmann::json;

namespace {

// NOLINTNEXTLINE(bugprone-exception-escape): see TopicDecoder in dump.cpp.
struct TrialSpan {
  std::string trial_id;
  int64_t start_ns = 0, end_ns = 0;
  json detail;  // trial_start detail, updated with trial_end's keys
};

json parse_detail(const std::string& text) {
  if (text.empty()) return json::object();
  json j = json::parse(text, nullptr, false);
  return j.is_object() ? j : json::object();
}

std::string str(const json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) return "";
  if (it->is_string()) return it->get<std::string>();
  return it->dump();
}

// CSV cells: no quoting in the trial format, so commas / newlines are replaced.
std::string cell(std::string s) {
  for (char& c : s)
    if (c == ',' || c == '\n' || c == '\r') c = ';';
  return s;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::string iso_now() {
  const std::time_t t = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&t, &utc);  // std::gmtime returns a buffer shared between threads
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return b;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
  if (!out) throw std::runtime_error("cannot write '" + p.string() + "'");
}

/// The controller's states (published on the Pi) whose time, on the reference clock, falls in
/// [from_ns, to_ns], in that time's order: the Pi's clock may be off the laptop's (ClockOffset).
std::vector<std::pair<int64_t, msg::ControllerState>> controller_states_on_reference_clock(
    const StoreReader& store, const ClockCorrection& clocks, int64_t from_ns, int64_t to_ns) {
  SampleQuery q;
  q.topics = {dds::ControllerStateTopic::name};
  q.order_by_receipt = false;
  q.from_source_ns = from_ns - clocks.max_abs_offset_ns();
  q.to_source_ns = to_ns + clocks.max_abs_offset_ns();
  Codec<dds::ControllerStateTopic> codec;
  std::vector<std::pair<int64_t, msg::ControllerState>> out;
  store.for_each(q, [&](const TopicRow&, const Record& r) {
    const int64_t t = clocks.to_reference_ns(r.writer_guid, r.source_ns);
    msg::ControllerState s;
    if (t >= from_ns && t <= to_ns && codec.deserialize(r.payload, s)) out.emplace_back(t, s);
    return true;
  });
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

// Who may write the session's events: the runner that opened the session (the writer of the
// first session_start), and a runner that resumed it (a later session_start by another writer,
// once every authorised writer has gone quiet). Anyone else on the domain - a forger writing
// trial_start / trial_end, a second runner - is ignored. Without any session_start (a recording
// made without `ceac session`), nothing can be checked.
struct EventWriters {
  bool checked = false;
  std::set<std::string> authorised;
  std::map<std::string, uint64_t> ignored;  // writer -> events ignored
};

EventWriters session_event_writers(const StoreReader& store, const SampleQuery& query) {
  struct Seen {
    std::string writer;
    int64_t source_ns;
    bool start;
  };
  std::vector<Seen> events;
  Codec<dds::SessionEventTopic> codec;
  store.for_each(query, [&](const TopicRow&, const Record& r) {
    msg::SessionEvent e;
    const bool start =
        codec.deserialize(r.payload, e) && contracts::is(e.kind(), SessionEventKind::kSessionStart);
    events.push_back({r.writer_guid, r.source_ns, start});
    return true;
  });
  EventWriters w;
  std::map<std::string, int64_t> last_ns;  // last event of each writer
  for (const auto& e : events) last_ns[e.writer] = std::max(last_ns[e.writer], e.source_ns);
  int64_t authorised_until = INT64_MIN;  // last event of the authorised writers so far
  for (const auto& e : events) {
    if (!e.start || w.authorised.count(e.writer)) continue;
    if (w.checked && e.source_ns <= authorised_until) continue;  // overlaps the runner: not it
    w.checked = true;
    w.authorised.insert(e.writer);
    authorised_until = std::max(authorised_until, last_ns[e.writer]);
  }
  if (!w.checked) return w;
  for (const auto& e : events)
    if (!w.authorised.count(e.writer)) ++w.ignored[e.writer];
  return w;
}
json read_session_json(const fs::path& file, std::vector<std::string>& warnings) {
  if (!fs::exists(file)) return nullptr;
  std::ifstream in(file);
  json session = json::parse(in, nullptr, false);
  if (session.is_discarded()) {
    warnings.push_back("session.json is not valid JSON");
    return nullptr;
  }
  return session;
}

// The session this export is of: session.json's id, else the first session_start's, else the
// first event's. Events of any other session (a second session on the same domain, a replay) are
// not this session's trials.
std::string expected_session_id(const StoreReader& store, const json& session) {
  if (session.is_object() && !str(session, "session_id").empty()) return str(session, "session_id");
  Codec<dds::SessionEventTopic> codec;
  std::string first, first_start;
  SampleQuery q;
  q.topics = {dds::SessionEventTopic::name};
  q.order_by_receipt = false;
  store.for_each(q, [&](const TopicRow&, const Record& r) {
    msg::SessionEvent e;
    if (!codec.deserialize(r.payload, e)) return true;
    if (first.empty()) first = e.session_id();
    if (contracts::is(e.kind(), SessionEventKind::kSessionStart)) {
      first_start = e.session_id();
      return false;
    }
    return true;
  });
  return first_start.empty() ? first : first_start;
}

// An attempt that began (trial_start) and never ended before the next trial_start of the same
// trial or the next session_start: the session was killed (or lost its link) during it.
json killed_attempt(const TrialSpan& span, const std::string& why) {
  return {{"trial_id", span.trial_id},
          {"kind", "killed"},
          {"reason", why},
          {"attempt", span.detail.value("attempt", json())},
          {"time_ns", span.start_ns}};
}

// Logger runs that began inside [start, end]: the logger was (re)started during the trial, so
// samples are missing between the previous run's end (or the trial start) and that start.
json recording_gaps(const std::vector<LoggerRun>& runs, const TrialSpan& span) {
  json gaps = json::array();
  for (size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].start_ns <= span.start_ns || runs[i].start_ns > span.end_ns) continue;
    int64_t from = span.start_ns;
    if (i > 0 && runs[i - 1].stop_ns > 0) from = std::max(from, runs[i - 1].stop_ns);
    gaps.push_back({{"logger_start_ns", runs[i].start_ns},
                    {"previous_logger_stopped_cleanly", i > 0 && runs[i - 1].stop_ns > 0},
                    {"at_most_s", (runs[i].start_ns - from) * 1e-9}});
  }
  return gaps;
}

// The topics a trial's data come from: the tracker input, the controller and elbow, the pen
// (motion capture). A gap of one of them (or of the logger) overlapping the trial is listed.
bool trial_depends_on(const GapRecord& g) {
  static const std::set<std::string> topics = {
      dds::TrackerPoseTopic::name, dds::TrunkAngleTopic::name,   dds::ControllerStateTopic::name,
      dds::ElbowStateTopic::name,  dds::ElbowCommandTopic::name, dds::MocapFrameTopic::name};
  return g.kind == "logger" || topics.count(g.topic) > 0;
}

// Gap records (table `gaps`, on the logger's clock) that overlap [start, end] (the session
// runner's clock: both are the laptop's).
json stream_gaps(const std::vector<GapRecord>& gaps, const TrialSpan& span) {
  json list = json::array();
  for (const GapRecord& g : gaps) {
    if (!trial_depends_on(g) || g.start_ns >= span.end_ns || g.end_ns <= span.start_ns) continue;
    const int64_t overlap_ns =
        std::min(g.end_ns, span.end_ns) - std::max(g.start_ns, span.start_ns);
    list.push_back({{"kind", g.kind},
                    {"topic", g.topic},
                    {"service", g.service},
                    {"host", g.host},
                    {"writer_guid", g.writer_guid},
                    {"start_ns", g.start_ns},
                    {"end_ns", g.end_ns},
                    {"duration_s", g.duration_s()},
                    {"in_trial_s", overlap_ns * 1e-9},
                    {"samples_lost", g.samples_lost}});
  }
  return list;
}

// The runner's own record (progress.json) against the recording: a trial exported only if both
// say it was completed; every protocol trial neither exported nor listed gets a not_exported
// entry (never started, or missing from the recording).
void reconcile_with_progress(const fs::path& progress_file, std::vector<TrialSpan>& done,
                             json& not_exported, std::vector<std::string>& warnings) {
  if (!fs::exists(progress_file)) return;
  std::ifstream in(progress_file);
  const json progress = json::parse(in, nullptr, false);
  if (!progress.is_object() || !progress.contains("trials")) {
    warnings.push_back("progress.json is not valid: the export uses the recording alone");
    return;
  }
  const json& trials = progress["trials"];
  std::set<std::string> listed;
  for (const auto& n : not_exported) listed.insert(n["trial_id"].get<std::string>());
  for (auto d = done.begin(); d != done.end();) {
    const json entry = trials.value(d->trial_id, json::object());
    const std::string status = entry.value("status", "");
    if (!status.empty() && status != "done") {
      warnings.push_back("trial '" + d->trial_id +
                         "': recorded as completed, but progress.json says '" + status +
                         "': not exported");
      not_exported.push_back(
          {{"trial_id", d->trial_id},
           {"kind", "progress_disagrees"},
           {"reason", "progress.json status '" + status + "'" +
                          (entry.value("reason", "").empty() ? std::string()
                                                             : ": " + entry.value("reason", ""))},
           {"attempt", d->detail.value("attempt", json())},
           {"time_ns", d->start_ns}});
      listed.insert(d->trial_id);
      d = done.erase(d);
    } else {
      ++d;
    }
  }
  std::set<std::string> exported;
  for (const auto& d : done) exported.insert(d.trial_id);
  const json order = progress.value("order", json::array());
  for (const auto& id_json : order) {
    const std::string id = id_json.get<std::string>();
    if (exported.count(id)) continue;
    const json entry = trials.value(id, json::object());
    const std::string status = entry.value("status", "pending");
    if (status == "done") {
      warnings.push_back("trial '" + id +
                         "': progress.json says done, but the recording has no completed attempt");
      not_exported.push_back(
          {{"trial_id", id},
           {"kind", "missing_from_recording"},
           {"reason", "done in progress.json, no trial_start/trial_end pair recorded"},
           {"attempt", entry.value("attempts", 0)},
           {"time_ns", nullptr}});
    } else if (!listed.count(id)) {
      const int attempts = entry.value("attempts", 0);
      not_exported.push_back(
          {{"trial_id", id},
           {"kind", attempts == 0 ? "not_started" : status},
           {"reason", attempts == 0 ? "never started (progress.json: " + status + ")"
                                    : entry.value("reason", "")},
           {"attempt", attempts},
           {"time_ns", nullptr}});
    }
  }
}

// Reaching layouts are copied next to the export like drawing paths (`layouts/`): the session
// keeps the exact targets it ran, whatever happens to the repository.
std::string copy_layout(const std::string& layout, const std::string& source_dir,
                        const fs::path& dir, const std::string& trial_id,
                        std::vector<std::string>& warnings) {
  if (layout.empty()) return layout;
  const fs::path src =
      fs::path(layout).is_absolute() ? fs::path(layout) : fs::path(source_dir) / layout;
  if (fs::exists(dir / layout)) return layout;
  if (!fs::exists(src)) {
    warnings.push_back("trial '" + trial_id + "': layout file '" + src.string() + "' not found");
    return layout;
  }
  fs::create_directories(dir / "layouts");
  fs::copy_file(src, dir / "layouts" / src.filename(), fs::copy_options::overwrite_existing);
  return "layouts/" + src.filename().string();
}

// The tracker's calibration during a trial (TrunkAngle.calibration_id: +1 at every
// re-calibration): phi_deg is relative to it, so a re-calibration inside a trial moves its zero.
class TrunkCalibration {
 public:
  void add(const msg::TrunkAngle& a) {
    ++samples_;
    if (!a.valid()) ++invalid_;
    if (std::find(ids_.begin(), ids_.end(), a.calibration_id()) == ids_.end())
      ids_.push_back(a.calibration_id());
  }
  json to_json() const {
    if (samples_ == 0) return nullptr;
    return {{"source", "ceac/trunk/angle"},
            {"calibration_ids", ids_},
            {"recalibrated_during_trial", ids_.size() > 1},
            {"samples", samples_},
            {"invalid_samples", invalid_}};
  }

 private:
  std::vector<uint32_t> ids_;
  size_t samples_ = 0, invalid_ = 0;
};

// The names of ControllerStatus in export.json.
const char* status_name(msg::ControllerStatus st) {
  switch (st) {
    case msg::CONTROLLER_RUNNING:
      return "running";
    case msg::CONTROLLER_STOPPED_NO_INPUT:
      return "stopped_no_input";
    case msg::CONTROLLER_STOPPED_INVALID:
      return "stopped_invalid";
    case msg::CONTROLLER_LOCKED:
      return "locked";
    case msg::CONTROLLER_FAULT:
      return "fault";
  }
  return "unknown";
}

// What the controller reported running during a trial (ControllerState: mode and parameters in
// use), not what was requested: the state in force at trial_start, then every state in the trial.
class ControllerInForce {
 public:
  void at_start(const msg::ControllerState& s) { last_before_ = s; }
  void during(const msg::ControllerState& s) {
    if (!seen_ && last_before_) add(*last_before_);
    seen_ = true;
    add(s);
  }
  /// null when the controller reported nothing around the trial.
  json to_json() {
    if (!seen_ && last_before_) add(*last_before_);
    if (settings_.empty()) return nullptr;
    const auto most = std::max_element(settings_.begin(), settings_.end(),
                                       [](const auto& a, const auto& b) { return a.n < b.n; });
    json seen = json::array();
    for (const auto& c : settings_)
      seen.push_back({{"mode", c.mode},
                      {"deadzone_deg", c.deadzone_deg},
                      {"cutoff_hz", c.cutoff_hz},
                      {"gain_per_s", c.gain_per_s},
                      {"states", c.n}});
    return {{"source", "ceac/controller/state (reported, in use)"},
            {"mode", most->mode},
            {"deadzone_deg", most->deadzone_deg},
            {"cutoff_hz", most->cutoff_hz},
            {"gain_per_s", most->gain_per_s},
            {"changed_during_trial", settings_.size() > 1},
            {"settings_seen", seen},
            {"statuses", statuses_}};
  }

 private:
  struct Setting {
    std::string mode;
    double deadzone_deg, cutoff_hz, gain_per_s;
    size_t n;
  };
  void add(const msg::ControllerState& s) {
    statuses_[status_name(s.status())] = statuses_.value(status_name(s.status()), 0) + 1;
    for (auto& c : settings_)
      if (c.mode == s.mode() && c.deadzone_deg == s.deadzone_deg() &&
          c.cutoff_hz == s.cutoff_hz() && c.gain_per_s == s.gain_per_s()) {
        ++c.n;
        return;
      }
    settings_.push_back({s.mode(), s.deadzone_deg(), s.cutoff_hz(), s.gain_per_s(), 1});
  }
  std::optional<msg::ControllerState> last_before_;
  bool seen_ = false;
  std::vector<Setting> settings_;
  json statuses_ = json::object();
};

// What the participant saw: ceac-task's display and the screen calibration it applied, from its
// heartbeats in the recording (contracts::task_heartbeat; they travel with the session over DDS,
// wherever ceac-task runs), and the calibration procedure's record when it was run into the session
// folder (`ceac-task --calibrate SESSION_DIR`: screen_calibration.json). Absent facts are null,
// with the reason beside them.
// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json's destructor (see dump.cpp).
struct ScreenFacts {
  json display = nullptr, display_reason = nullptr;
  json calibration = nullptr, calibration_reason = nullptr;
};

ScreenFacts screen_facts(const StoreReader& store, const fs::path& dir,
                         std::vector<std::string>& warnings) {
  namespace hb = contracts::task_heartbeat;
  // Distinct settings seen (a ceac-task restarted with another configuration) -> beats.
  std::map<std::vector<uint64_t>, size_t> seen;
  size_t beats = 0;
  Codec<dds::HeartbeatTopic> codec;
  SampleQuery q;
  q.topics = {dds::HeartbeatTopic::name};
  store.for_each(q, [&](const TopicRow&, const Record& r) {
    msg::Heartbeat h;
    if (!codec.deserialize(r.payload, h) || h.service() != "ceac-task") return true;
    ++beats;
    std::map<std::string, uint64_t> c;
    for (const auto& counter : h.counters()) c[counter.name()] = counter.value();
    std::vector<uint64_t> key;
    for (const char* name :
         {hb::kDisplayWidthPx, hb::kDisplayHeightPx, hb::kDisplayPxPerKm, hb::kDisplayHeadless,
          hb::kDisplayFullscreen, hb::kDisplayVsync, hb::kCalibrationPoints, hb::kCalibrationRmsNm,
          hb::kCalibrationMaxNm}) {
      const auto it = c.find(name);
      if (it == c.end()) return true;  // a ceac-task that did not report them
      key.push_back(it->second);
    }
    ++seen[key];
    return true;
  });
  ScreenFacts f;
  std::optional<std::vector<uint64_t>> v;  // the setting of most beats
  size_t most = 0;
  for (const auto& [key, n] : seen)
    if (n > most) most = n, v = key;
  if (seen.size() > 1)
    warnings.push_back("ceac-task ran with " + std::to_string(seen.size()) +
                       " display / calibration settings during the recording; export.json "
                       "display has the one of most heartbeats");
  if (v) {
    const double px_per_m = static_cast<double>((*v)[2]) * 1e-3;
    f.display = {{"source", "ceac-task heartbeat (its configuration and window)"},
                 {"width_px", (*v)[0]},
                 {"height_px", (*v)[1]},
                 {"px_per_m", px_per_m},
                 {"width_m", px_per_m > 0 ? static_cast<double>((*v)[0]) / px_per_m : 0.0},
                 {"height_m", px_per_m > 0 ? static_cast<double>((*v)[1]) / px_per_m : 0.0},
                 {"headless", (*v)[3] != 0},
                 {"fullscreen", (*v)[4] != 0},
                 {"vsync", (*v)[5] != 0},
                 {"heartbeats", most},
                 {"settings_seen", seen.size()}};
  } else {
    f.display_reason = beats == 0 ? "no ceac-task heartbeat in the recording"
                                  : "ceac-task's heartbeats carry no display counters (a "
                                    "ceac-task older than the display record)";
  }
  json record = nullptr;
  const fs::path record_file = dir / "screen_calibration.json";
  if (fs::exists(record_file)) {
    std::ifstream in(record_file);
    record = json::parse(in, nullptr, false);
    if (!record.is_object()) {
      warnings.push_back("screen_calibration.json is not a JSON object: ignored");
      record = nullptr;
    }
  }
  if (v && (*v)[6] > 0) {
    f.calibration = {{"source",
                      "ceac-task heartbeat: its calibration.points_file, fitted and accepted at "
                      "its start-up and applied to every pen frame"},
                     {"applied_by_task_server", true},
                     {"accepted", true},
                     {"points", (*v)[6]},
                     {"rms_residual_m", static_cast<double>((*v)[7]) * 1e-9},
                     {"max_residual_m", static_cast<double>((*v)[8]) * 1e-9},
                     {"source_file", nullptr},
                     {"session_record", record}};
  } else if (!record.is_null()) {
    f.calibration = {{"source", "screen_calibration.json (ceac-task --calibrate SESSION_DIR)"},
                     {"applied_by_task_server", v ? json(false) : json(nullptr)},
                     {"accepted", record.value("accepted", json())},
                     {"points", record.value("points", json())},
                     {"rms_residual_m", record.value("rms_residual_m", json())},
                     {"max_residual_m", record.value("max_residual_m", json())},
                     {"source_file", "screen_calibration.json"},
                     {"session_record", record}};
  } else {
    f.calibration_reason =
        v ? "ceac-task applied no screen calibration (calibration.points_file empty) and the "
            "session folder has no screen_calibration.json; a transform applied in ceac-mocap is "
            "not recorded"
          : "no screen_calibration.json in the session folder, and no ceac-task heartbeat with "
            "calibration counters in the recording";
  }
  return f;
}

}  // namespace

ExportResult export_session(const ExportOptions& options) {
  ExportResult result;
  const fs::path dir(options.session_dir);
  const std::string db_path =
      options.db_path.empty() ? (dir / "recording.db").string() : options.db_path;
  StoreReader store(db_path);
  const ClockCorrection clocks = ClockCorrection::load(store);
  for (const auto& host : clocks.unmeasured_hosts())
    result.warnings.push_back("host '" + host +
                              "': no clock offset recorded (ceac-clock); its timestamps are "
                              "used as they are");
  const bool had_session_json = fs::exists(dir / "session.json");
  const json session_file = read_session_json(dir / "session.json", result.warnings);
  const std::string expected_session = expected_session_id(store, session_file);
  std::map<std::string, size_t> other_sessions;  // ignored events per foreign session id

  // ---- session events -> trials ----
  Codec<dds::SessionEventTopic> event_codec;
  std::map<std::string, TrialSpan> open;  // trial_id -> its latest trial_start
  std::vector<TrialSpan> done;
  json not_exported = json::array();
  std::string session_id, participant;
  std::vector<std::string> arms_seen;
  SampleQuery events_query;
  events_query.topics = {dds::SessionEventTopic::name};
  events_query.order_by_receipt = false;
  const EventWriters writers = session_event_writers(store, events_query);
  json ignored_writers = json::array();
  for (const auto& [w, n] : writers.ignored)
    ignored_writers.push_back({{"writer", w}, {"events", n}});
  if (!writers.checked)
    result.warnings.push_back(
        "no session_start event: session event writers not checked (every writer accepted)");
  uint64_t ignored_events = 0;
  for (const auto& [w, n] : writers.ignored) ignored_events += n;
  if (ignored_events > 0)
    result.warnings.push_back(std::to_string(ignored_events) + " session events from " +
                              std::to_string(writers.ignored.size()) +
                              " writer(s) other than the session's runner ignored");
  store.for_each(events_query, [&](const TopicRow&, const Record& r) {
    if (writers.checked && !writers.authorised.count(r.writer_guid)) return true;
    msg::SessionEvent e;
    if (!event_codec.deserialize(r.payload, e)) {
      result.warnings.push_back("undecodable SessionEvent (writer " + r.writer_guid + ", seq " +
                                std::to_string(r.seq) + ")");
      return true;
    }
    if (!expected_session.empty() && e.session_id() != expected_session) {
      ++other_sessions[e.session_id()];
      return true;
    }
    if (session_id.empty()) session_id = e.session_id();
    json detail = parse_detail(e.detail());
    std::string id = e.trial_id().empty() ? str(detail, "trial_id") : e.trial_id();
    if (participant.empty()) participant = str(detail, "participant");
    const std::string& kind = e.kind();
    if (contracts::is(kind, SessionEventKind::kSessionStart)) {
      // A new run of the session: attempts still open were cut off by the end of the last run.
      for (auto& [open_id, span] : open)
        not_exported.push_back(
            killed_attempt(span, "the session was restarted before this attempt ended"));
      open.clear();
    } else if (contracts::is(kind, SessionEventKind::kTrialStart)) {
      if (auto it = open.find(id); it != open.end())
        not_exported.push_back(
            killed_attempt(it->second, "started again before this attempt ended"));
      // The latest attempt decides: it supersedes an earlier completion (an aborted redo is not
      // a completed trial).
      for (auto d = done.begin(); d != done.end(); ++d)
        if (d->trial_id == id) {
          result.warnings.push_back("trial '" + id +
                                    "' started again after it was completed (redo): the later "
                                    "attempt decides");
          done.erase(d);
          break;
        }
      open[id] = TrialSpan{id, r.source_ns, 0, detail};
      const std::string arm = str(detail, "arm");
      if (!arm.empty() && std::find(arms_seen.begin(), arms_seen.end(), arm) == arms_seen.end())
        arms_seen.push_back(arm);
    } else if (contracts::is(kind, SessionEventKind::kTrialEnd)) {
      auto it = open.find(id);
      if (it == open.end()) {
        result.warnings.push_back("trial_end of '" + id + "' without trial_start");
        return true;
      }
      TrialSpan span = it->second;
      open.erase(it);
      span.end_ns = r.source_ns;
      for (auto& [k, v] : detail.items()) span.detail[k] = v;
      // A redone trial (same id ended again) replaces the earlier recording.
      for (auto d = done.begin(); d != done.end(); ++d)
        if (d->trial_id == id) {
          done.erase(d);
          result.warnings.push_back("trial '" + id +
                                    "' ended more than once; the last is exported");
          break;
        }
      done.push_back(std::move(span));
    } else if (contracts::is(kind, SessionEventKind::kTrialAbort) ||
               contracts::is(kind, SessionEventKind::kTrialSkip)) {
      open.erase(id);
      // An abort / skip after an earlier completion (a redo that was aborted, a trial skipped
      // after it ran): the trial is not completed any more.
      for (auto d = done.begin(); d != done.end(); ++d)
        if (d->trial_id == id) {
          result.warnings.push_back("trial '" + id + "': completed, then " + kind +
                                    " on a later attempt: not exported");
          done.erase(d);
          break;
        }
      not_exported.push_back({{"trial_id", id},
                              {"kind", kind},
                              {"reason", str(detail, "reason")},
                              {"attempt", detail.value("attempt", json())},
                              {"time_ns", r.source_ns}});
    }
    return true;
  });
  for (auto& [id, span] : open)
    not_exported.push_back({{"trial_id", id},
                            {"kind", "unfinished"},
                            {"reason", "trial_start without trial_end in the recording"},
                            {"attempt", span.detail.value("attempt", json())},
                            {"time_ns", span.start_ns}});
  for (const auto& [other, n] : other_sessions)
    result.warnings.push_back(std::to_string(n) + " session events of session '" + other +
                              "' ignored (this export is of '" + expected_session + "')");
  reconcile_with_progress(dir / "progress.json", done, not_exported, result.warnings);
  std::set<std::string> exported_ids;
  for (const auto& d : done) exported_ids.insert(d.trial_id);
  for (const auto& n : not_exported) {
    const std::string id = n["trial_id"].get<std::string>();
    if (!exported_ids.count(id) && std::find(result.not_exported.begin(), result.not_exported.end(),
                                             id) == result.not_exported.end())
      result.not_exported.push_back(id);
  }

  // ---- per trial: frames, with the latest task and controller state ----
  fs::create_directories(dir / "trials");
  Codec<dds::MocapFrameTopic> frame_codec;
  Codec<dds::TaskStateTopic> task_codec;
  Codec<dds::TrunkAngleTopic> trunk_codec;
  std::ostringstream index;
  index << "trial_id,participant,arm,task,block,size,speed,repetition,path,layout,attempt,"
           "completion_time_s,samples,start_ns,end_ns,controller_mode,controller_deadzone_deg,"
           "controller_cutoff_hz,controller_gain_per_s,controller_changed,recording_gap,"
           "task_server_completion_time_s,stream_gaps\n";
  const std::vector<LoggerRun> logger_runs = store.logger_runs();
  const std::vector<GapRecord> gap_records = store.gaps();
  json trials_json = json::array();
  for (const TrialSpan& span : done) {
    const std::string task = str(span.detail, "task");
    SampleQuery q;
    q.topics = {dds::MocapFrameTopic::name, dds::TaskStateTopic::name, dds::TrunkAngleTopic::name};
    q.order_by_receipt = false;
    q.from_source_ns = span.start_ns - static_cast<int64_t>(options.state_lookback_s * 1e9);
    q.to_source_ns = span.end_ns;
    // Pass 1: the mocap source with most frames (one source per trial CSV, time must increase).
    std::map<std::string, size_t> per_source;
    store.for_each(q, [&](const TopicRow& t, const Record& r) {
      if (t.name != dds::MocapFrameTopic::name || r.source_ns < span.start_ns) return true;
      msg::MocapFrame f;
      if (frame_codec.deserialize(r.payload, f)) ++per_source[f.source_id()];
      return true;
    });
    std::string source;
    size_t best = 0;
    for (auto& [s, n] : per_source)
      if (n > best) best = n, source = s;
    if (per_source.size() > 1)
      result.warnings.push_back("trial '" + span.trial_id + "': several mocap sources, '" + source +
                                "' exported");

    ExportedTrial out{span.trial_id, 0, 0};
    std::ostringstream csv;
    csv << "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target,elbow_active,phi_deg,"
           "phi_ref_deg,omega_deg_s,in_zone,controller_input_fresh\n";
    std::optional<msg::TaskState> task_state;
    std::optional<msg::ControllerState> controller_state;
    int64_t controller_state_ns = 0;  // its time on the reference clock
    // The controller's states on the laptop's clock (the Pi's may be off it): the one in force
    // at the start and every change during the trial.
    const auto controller_states =
        controller_states_on_reference_clock(store, clocks, *q.from_source_ns, span.end_ns);
    size_t next_state = 0;
    ControllerInForce in_force;
    for (const auto& [t_ns, state] : controller_states) {
      if (t_ns < span.start_ns)
        in_force.at_start(state);
      else
        in_force.during(state);
    }
    TrunkCalibration calibration;
    double last_t = -1e300, max_frame_gap_s = 0;
    store.for_each(q, [&](const TopicRow& t, const Record& r) {
      if (t.name == dds::TaskStateTopic::name) {
        msg::TaskState s;
        if (task_codec.deserialize(r.payload, s)) task_state = s;
        return true;
      }
      if (t.name == dds::TrunkAngleTopic::name) {
        msg::TrunkAngle a;
        if (r.source_ns >= span.start_ns && trunk_codec.deserialize(r.payload, a))
          calibration.add(a);
        return true;
      }
      if (r.source_ns < span.start_ns) return true;
      while (next_state < controller_states.size() &&
             controller_states[next_state].first <= r.source_ns) {
        controller_state_ns = controller_states[next_state].first;
        controller_state = controller_states[next_state++].second;
      }
      msg::MocapFrame f;
      if (!frame_codec.deserialize(r.payload, f) || f.source_id() != source) return true;
      int64_t time_ns = f.sample_time_ns();
      if (time_ns <= 0 ||
          std::fabs(static_cast<double>(time_ns - r.source_ns)) > options.max_clock_offset_s * 1e9)
        time_ns = r.source_ns;
      const double t_s = static_cast<double>(time_ns - span.start_ns) * 1e-9;
      const double values[] = {f.pen_m()[0],  f.pen_m()[1],     f.pen_m()[2],
                               f.trunk_deg(), f.shoulder_deg(), f.elbow_deg()};
      bool finite = std::isfinite(t_s);
      for (double v : values) finite = finite && std::isfinite(v);
      if (!finite || t_s <= last_t) {
        ++out.skipped_frames;
        return true;
      }
      if (last_t > -1e300) max_frame_gap_s = std::max(max_frame_gap_s, t_s - last_t);
      last_t = t_s;
      const long target = (task == "drawing" || !task_state) ? 0 : task_state->active_target();
      csv << fmt(t_s);
      for (double v : values) csv << ',' << fmt(v);
      csv << ',' << target;
      if (controller_state)
        csv << ',' << (std::fabs(controller_state->omega_command_deg_s()) > 0 ? 1 : 0) << ','
            << fmt(controller_state->phi_deg()) << ',' << fmt(controller_state->phi_ref_deg())
            << ',' << fmt(controller_state->omega_command_deg_s());
      else
        csv << ",0,,,";
      csv << ',' << (task_state ? (task_state->in_zone() ? "1" : "0") : "") << ',';
      // controller_input_fresh: 1 if the controller ran on a fresh, valid trunk sample
      // (running, or locked by request), 0 if its loop had stopped on its input or elbow (it
      // halts and re-seeds on the next sample). The controller publishes a state every loop
      // period: one older than max_state_age_s means the recording lost it (link to the Pi cut,
      // controller down), and its held status would claim input nobody saw: 0. A number, not
      // the status name: readers take the trial CSV's cells as numbers.
      if (controller_state) {
        const auto st = controller_state->status();
        const bool stale =
            static_cast<double>(r.source_ns - controller_state_ns) > options.max_state_age_s * 1e9;
        csv << (!stale && (st == msg::CONTROLLER_RUNNING || st == msg::CONTROLLER_LOCKED) ? '1'
                                                                                          : '0');
      }
      csv << '\n';
      ++out.rows;
      return true;
    });
    write_text(dir / "trials" / (span.trial_id + ".csv"), csv.str());
    if (out.skipped_frames)
      result.warnings.push_back("trial '" + span.trial_id +
                                "': " + std::to_string(out.skipped_frames) +
                                " frames skipped (non-finite values or time not increasing)");

    // Drawing paths are copied next to the export: trials.csv paths are relative to it.
    std::string path_rel, layout;
    const std::string path = str(span.detail, "path");
    if (task == "drawing" && !path.empty()) {
      fs::path src =
          fs::path(path).is_absolute() ? fs::path(path) : fs::path(options.source_dir) / path;
      if (fs::exists(dir / path)) {
        path_rel = path;
      } else if (fs::exists(src)) {
        fs::create_directories(dir / "paths");
        fs::copy_file(src, dir / "paths" / src.filename(), fs::copy_options::overwrite_existing);
        path_rel = "paths/" + src.filename().string();
      } else {
        path_rel = path;
        result.warnings.push_back("trial '" + span.trial_id + "': path file '" + src.string() +
                                  "' not found");
      }
    } else {
      layout = copy_layout(path, options.source_dir, dir, span.trial_id, result.warnings);
    }
    index << cell(span.trial_id) << ',' << cell(str(span.detail, "participant")) << ','
          << cell(str(span.detail, "arm")) << ',' << cell(task) << ','
          << cell(str(span.detail, "block")) << ',' << cell(str(span.detail, "size")) << ','
          << cell(str(span.detail, "speed")) << ',' << cell(str(span.detail, "repetition")) << ','
          << cell(path_rel) << ',' << cell(layout) << ',' << cell(str(span.detail, "attempt"))
          << ',' << cell(str(span.detail, "completion_time_s")) << ',' << out.rows << ','
          << span.start_ns << ',' << span.end_ns;
    const json controller = in_force.to_json();
    const json gaps = recording_gaps(logger_runs, span);
    if (!gaps.empty())
      result.warnings.push_back("trial '" + span.trial_id +
                                "': the logger (re)started during the trial; samples are missing "
                                "(export.json trials[].recording_gaps)");
    const json trial_stream_gaps = stream_gaps(gap_records, span);
    if (!trial_stream_gaps.empty())
      result.warnings.push_back("trial '" + span.trial_id +
                                "': " + std::to_string(trial_stream_gaps.size()) +
                                " gap(s) of its input streams (link or service outage) "
                                "(export.json trials[].stream_gaps)");
    if (controller.is_null())
      result.warnings.push_back("trial '" + span.trial_id +
                                "': no ControllerState recorded: the controller in use is unknown");
    // Extension columns (after the contract's): what the controller reported, the gap flag and
    // the task server's completion time under a name that says whose it is.
    index << ',' << (controller.is_null() ? "" : cell(controller["mode"].get<std::string>())) << ','
          << (controller.is_null() ? "" : fmt(controller["deadzone_deg"].get<double>())) << ','
          << (controller.is_null() ? "" : fmt(controller["cutoff_hz"].get<double>())) << ','
          << (controller.is_null() ? "" : fmt(controller["gain_per_s"].get<double>())) << ','
          << (controller.is_null()                             ? ""
              : controller["changed_during_trial"].get<bool>() ? "1"
                                                               : "0")
          << ',' << (gaps.empty() ? 0 : 1) << ',' << cell(str(span.detail, "completion_time_s"))
          << ',' << trial_stream_gaps.size() << '\n';
    trials_json.push_back({{"trial_id", span.trial_id},
                           {"rows", out.rows},
                           {"skipped_frames", out.skipped_frames},
                           {"duration_s", (span.end_ns - span.start_ns) * 1e-9},
                           {"max_frame_gap_s", max_frame_gap_s},
                           {"controller", controller},
                           {"trunk_calibration", calibration.to_json()},
                           {"recording_gaps", gaps},
                           {"stream_gaps", trial_stream_gaps},
                           {"conditions", span.detail}});
    result.trials.push_back(out);
  }
  write_text(dir / "trials.csv", index.str());

  // ---- metadata ----
  json session = session_file;
  const fs::path session_json = dir / "session.json";
  if (!had_session_json) {
    // `ceac report` needs session.json; a recording made without `ceac session` gets a minimal one.
    json minimal = {{"session_id", session_id},
                    {"participant", participant},
                    {"software_version", CEAC_VERSION},
                    {"generated_by", "ceac export (no session.json found)"}};
    write_text(session_json, minimal.dump(2) + "\n");
    result.warnings.push_back("no session.json: a minimal one was written");
  }
  // The last controller parameter request recorded (the prosthesis condition's parameters).
  json recorded_parameters = nullptr;
  {
    Codec<dds::ControllerParametersTopic> codec;
    SampleQuery q;
    q.topics = {dds::ControllerParametersTopic::name};
    store.for_each(q, [&](const TopicRow&, const Record& r) {
      msg::ControllerParameters p;
      if (codec.deserialize(r.payload, p))
        recorded_parameters = {{"request_id", p.request_id()},
                               {"mode", p.mode()},
                               {"deadzone_deg", p.deadzone_deg()},
                               {"cutoff_hz", p.cutoff_hz()},
                               {"gain_per_s", p.gain_per_s()}};
      return true;
    });
  }
  json topic_counts = json::object();
  for (const auto& t : store.topics()) topic_counts[t.name] = store.count(t.name);
  json meta = json::object();
  for (const auto& [k, v] : store.meta()) meta[k] = v;
  json conditions = {{"arms", arms_seen}};
  if (session.is_object()) {
    if (session.contains("arm_order")) conditions["arm_order"] = session["arm_order"];
    if (session.contains("stature_m")) conditions["stature_m"] = session["stature_m"];
  }
  json parameters = {{"recorded_controller_parameters", recorded_parameters}};
  if (session.is_object())
    for (const char* key : {"controller_parameters", "controller", "parameters"})
      if (session.contains(key)) parameters["session"] = session[key];
  const ScreenFacts screen = screen_facts(store, dir, result.warnings);
  if (participant.empty() && session.is_object()) participant = str(session, "participant");
  if (session_id.empty() && session.is_object()) session_id = str(session, "session_id");
  json doc = {{"software_version", CEAC_VERSION},
              {"software",
               {{"version", CEAC_VERSION},
                {"commit", CEAC_GIT_COMMIT},
                {"uncommitted_changes", CEAC_GIT_DIRTY != 0},
                {"of",
                 "the ceac export that wrote this file; the recording's "
                 "logger: recording.meta.software_commit"}}},
              {"exported_at", iso_now()},
              {"session_id", session_id},
              {"participant", participant},
              {"conditions", conditions},
              {"parameters", parameters},
              {"display", screen.display},
              {"display_absent_reason", screen.display_reason},
              {"screen_calibration", screen.calibration},
              {"screen_calibration_absent_reason", screen.calibration_reason},
              {"session", session},
              {"recording",
               {{"db", db_path},
                {"meta", meta},
                {"samples_per_topic", topic_counts},
                {"gaps", gap_records.size()}}},
              {"trials", trials_json},
              {"clocks", clocks.summary()},
              {"not_exported", not_exported},
              {"session_event_writers",
               {{"checked", writers.checked},
                {"authorised", writers.authorised},
                {"ignored", ignored_writers},
                {"rule", "writers of session_start, not overlapping an earlier runner"}}},
              {"warnings", result.warnings}};
  // The NASA-TLX of the session (`ceac session`, protocol `workload`): tlx.csv. A malformed
  // tlx.jsonl is said, not fatal: the trials are exported all the same.
  try {
    protocol::export_tlx(dir.string());
  } catch (const std::exception& e) {
    result.warnings.push_back(std::string("tlx.csv not written: ") + e.what());
    std::error_code ec;
    fs::remove(dir / "tlx.csv", ec);  // an older export's would pass for this one's
    doc["warnings"] = result.warnings;
  }
  write_text(dir / "export.json", doc.dump(2) + "\n");
  write_data_dictionary(dir.string());
  return result;
}

}  // namespace ceac::recording
