#include "protocol/session_store.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "util/names.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace ceac::protocol {
namespace {

// strerror_r (GNU: returns the message): strerror may share one buffer between threads.
std::string errno_text() {
  char buf[256];
  return ::strerror_r(errno, buf, sizeof buf);
}

json read_json(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ProtocolError(file + ": cannot open");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw ProtocolError(file + ": not valid JSON: " + e.what());
  }
}

/// `obj[key]` as T, `fallback` if absent; a wrong type is a ProtocolError naming the file and the
/// key (nlohmann's own message, "type must be number, but is string", names neither).
template <typename T>
T field(const json& obj, const std::string& key, const T& fallback, const std::string& file,
        const std::string& where) {
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return fallback;
  try {
    return it->get<T>();
  } catch (const json::exception&) {
    throw ProtocolError(file + ": key '" + where + key + "': value " + it->dump() +
                        " has the wrong type (" + json(fallback).type_name() +
                        " expected); fix or restore the file");
  }
}

/// Takes the session's lock (session.lock in its directory) or says who holds it. flock, not a
/// pid file: the kernel drops it when the holder exits, however it exits (kill -9 included), so a
/// crashed run never blocks the resume.
std::shared_ptr<const int> lock_session(const std::string& dir, const std::string& session_id) {
  const std::string file = dir + "/session.lock";
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw ProtocolError(file + ": cannot create the session lock: " + errno_text());
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const bool held = errno == EWOULDBLOCK;
    const std::string why = errno_text();
    char pid[32] = {0};
    const ssize_t n = ::pread(fd, pid, sizeof pid - 1, 0);
    ::close(fd);
    if (!held) throw ProtocolError(file + ": cannot lock the session: " + why);
    throw ProtocolError("session '" + session_id + "' is open in another ceac session (pid " +
                        (n > 0 ? std::string(pid, static_cast<size_t>(n)) : std::string("?")) +
                        ", " + file + "): one run of a session at a time; let it end first");
  }
  const std::string me = std::to_string(::getpid());
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, me.data(), me.size(), 0) < 0) {
    // Only the message of a later refusal would lack the pid: not worth failing the session.
  }
  return std::shared_ptr<const int>(new int(fd), [](const int* p) {
    ::close(*p);
    delete p;
  });
}

json controller_json(const ControllerSettings& c) {
  return {{"mode", c.mode},
          {"deadzone_deg", c.deadzone_deg},
          {"cutoff_hz", c.cutoff_hz},
          {"gain_per_s", c.gain_per_s}};
}

}  // namespace

std::string protocol_hash(const Protocol& protocol, const std::vector<Trial>& trials) {
  // Everything a trial runs with: its conditions, the content of its path / layout file, the
  // controllers and the time-out. Comments and formatting of the YAML do not count.
  json canonical = {{"controller",
                     {{"prosthesis", controller_json(protocol.prosthesis)},
                      {"natural", controller_json(protocol.natural)}}},
                    {"trial_timeout_s", protocol.trial_timeout_s}};
  json list = json::array();
  for (const auto& t : trials) {
    json j = trial_json(t, "");
    j["zone_feedback"] = t.zone_feedback;
    j["duration_s"] = t.duration_s;
    std::ifstream in(t.file, std::ios::binary);
    std::stringstream content;
    content << in.rdbuf();
    j["file_content"] = content.str();
    list.push_back(j);
  }
  canonical["trials"] = list;
  // FNV-1a, 64 bit: a change detector, not a security measure.
  uint64_t h = 1469598103934665603ULL;
  for (const unsigned char c : canonical.dump()) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string("fnv1a64:") + hex;
}

bool is_finished(const std::string& status) { return status == "done" || status == "skipped"; }

std::string iso8601_utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

namespace {
/// Ids become directory and file names (util::is_safe_file_name).
void require_file_name(const std::string& what, const std::string& id) {
  if (id.empty()) throw ProtocolError(what + " must not be empty");
  if (!util::is_safe_file_name(id))
    throw ProtocolError(what + " '" + id +
                        "': only letters, digits, '-', '_' and '.' are allowed (no '..', no "
                        "leading '.', at most 128)");
}
}  // namespace

std::string session_id_for(const std::string& participant, const Protocol& protocol) {
  require_file_name("participant id", participant);
  return participant + "-" + protocol.name;
}

void write_file_atomic(const std::string& file, const std::string& text) {
  const fs::path target(file);
  const std::string tmp =
      (target.parent_path() / ("." + target.filename().string() + ".tmp")).string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error(tmp + ": cannot create: " + errno_text());
  size_t off = 0;
  while (off < text.size()) {
    const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = errno_text();
      ::close(fd);
      ::unlink(tmp.c_str());
      std::string what = tmp;
      throw std::runtime_error(what.append(": cannot write: ").append(why));
    }
    off += static_cast<size_t>(n);
  }
  // fsync before rename: otherwise a power cut can leave the new name on empty content.
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw std::runtime_error(tmp + ": cannot flush: " + why);
  }
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw std::runtime_error(file + ": cannot replace: " + why);
  }
  const std::string dir = target.parent_path().empty() ? "." : target.parent_path().string();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

json trial_json(const Trial& t, const std::string& participant) {
  return {{"trial_id", t.id}, {"participant", participant}, {"arm", t.arm},
          {"task", t.task},   {"block", t.block},           {"size", t.size},
          {"speed", t.speed}, {"repetition", t.repetition}, {"path", t.path}};
}

SessionStore SessionStore::open(const SessionRequest& req, const Protocol& protocol) {
  SessionStore s;
  if (!req.session_id.empty()) {
    require_file_name("session id", req.session_id);
    require_file_name("participant id", req.participant);
  }
  s.session_id_ =
      req.session_id.empty() ? session_id_for(req.participant, protocol) : req.session_id;
  s.dir_ = (fs::path(req.sessions_root) / s.session_id_).string();
  const std::string session_file = s.dir_ + "/session.json";
  const std::string progress_file = s.dir_ + "/progress.json";
  std::error_code ec;
  if (fs::is_directory(s.dir_, ec)) s.lock_ = lock_session(s.dir_, s.session_id_);
  if (fs::exists(session_file, ec)) {
    s.resumed_ = true;
    s.session_ = read_json(session_file);
    if (!s.session_.is_object())
      throw ProtocolError(session_file + ": not a session record (a JSON object expected)");
    auto refuse = [&](const std::string& field, const std::string& stored, const std::string& now) {
      throw ProtocolError("cannot resume session '" + s.session_id_ + "' (" + session_file +
                          "): " + field + " is '" + stored + "' there, '" + now +
                          "' now; use another --sessions directory or the original " + field);
    };
    const std::string participant =
        field<std::string>(s.session_, "participant", "", session_file, "");
    if (participant != req.participant) refuse("participant", participant, req.participant);
    const double stature = field(s.session_, "stature_m", 0.0, session_file, "");
    if (std::fabs(stature - req.stature_m) > 1e-6) {
      std::ostringstream a, b;
      a << stature;
      b << req.stature_m;
      refuse("stature_m", a.str(), b.str());
    }
    s.arm_order_ = field(s.session_, "arm_order", std::vector<std::string>{}, session_file, "");
    if (!req.arm_order.empty() && req.arm_order != s.arm_order_) {
      auto j = [](const std::vector<std::string>& v) {
        return v.size() == 2 ? v[0] + "," + v[1] : std::string("?");
      };
      refuse("arm_order", j(s.arm_order_), j(req.arm_order));
    }
  } else {
    s.arm_order_ = arm_order_for(protocol, req.participant, req.arm_order);
  }
  s.trials_ = expand(protocol, s.arm_order_);

  if (s.resumed_) {
    std::vector<std::string> stored_ids;
    const json stored = field(s.session_, "trials", json::array(), session_file, "");
    if (!stored.is_array())
      throw ProtocolError(session_file + ": key 'trials': a list of trials expected");
    for (size_t i = 0; i < stored.size(); ++i) {
      if (!stored[i].is_object())
        throw ProtocolError(session_file + ": key 'trials[" + std::to_string(i) +
                            "]': a trial object expected");
      stored_ids.push_back(field<std::string>(stored[i], "trial_id", "", session_file,
                                              "trials[" + std::to_string(i) + "]."));
    }
    std::vector<std::string> ids;
    for (const auto& t : s.trials_) ids.push_back(t.id);
    if (ids != stored_ids)
      throw ProtocolError("cannot resume session '" + s.session_id_ + "': the protocol " +
                          req.protocol_file +
                          " now expands to other trials than when the session "
                          "was created (" +
                          std::to_string(stored_ids.size()) + " stored, " +
                          std::to_string(ids.size()) + " now); start a new session");
    // Same trial ids, other content (a speed, a path file, the controller, ...): the trials
    // already recorded would not be comparable with the rest.
    const std::string hash = protocol_hash(protocol, s.trials_);
    if (!s.session_["protocol"].is_object()) s.session_["protocol"] = json::object();
    const std::string stored_hash =
        field<std::string>(s.session_["protocol"], "hash", "", session_file, "protocol.");
    if (!stored_hash.empty() && stored_hash != hash)
      throw ProtocolError("cannot resume session '" + s.session_id_ + "': the protocol " +
                          req.protocol_file +
                          " (or a path / layout file it names) was edited since the session "
                          "was created (" +
                          stored_hash + " stored, " + hash + " now); start a new session");
    if (stored_hash.empty()) s.session_["protocol"]["hash"] = hash;  // made before hashes
    if (fs::exists(progress_file, ec)) {
      // Refused rather than read as "all pending": the next save would overwrite the record of
      // the trials already done with nothing.
      const json p = read_json(progress_file);
      if (!p.is_object() || !p.contains("trials") || !p["trials"].is_object())
        throw ProtocolError(progress_file +
                            ": not a progress record (no 'trials' object); fix or restore the "
                            "file (docs/protocol.md)");
      const json entries = p["trials"];  // a named copy: items() views it
      for (const auto& [id, entry] : entries.items()) {
        const std::string at = "trials." + id + ".";
        if (!entry.is_object())
          throw ProtocolError(progress_file + ": key 'trials." + id + "': an object expected");
        TrialProgress tp;
        tp.status = field<std::string>(entry, "status", "pending", progress_file, at);
        if (tp.status != "pending" && tp.status != "done" && tp.status != "aborted" &&
            tp.status != "skipped" && tp.status != "redo")
          throw ProtocolError(progress_file + ": key '" + at + "status': value '" + tp.status +
                              "': must be one of: pending, done, aborted, skipped, redo");
        tp.reason = field<std::string>(entry, "reason", "", progress_file, at);
        tp.attempts = field(entry, "attempts", 0, progress_file, at);
        tp.completion_time_s = field(entry, "completion_time_s", -1.0, progress_file, at);
        tp.updated = field<std::string>(entry, "updated", "", progress_file, at);
        s.progress_[id] = tp;
      }
    }
    s.session_["updated"] = iso8601_utc_now();
    s.session_["resumes"] = field(s.session_, "resumes", 0, session_file, "") + 1;
  } else {
    fs::create_directories(s.dir_, ec);
    if (ec) throw ProtocolError(s.dir_ + ": cannot create the session directory: " + ec.message());
    if (!s.lock_) s.lock_ = lock_session(s.dir_, s.session_id_);
    if (fs::exists(session_file, ec))  // created meanwhile by a run that has ended since
      throw ProtocolError("session '" + s.session_id_ + "' was created by another run meanwhile (" +
                          session_file + "): run the command again to resume it");
    const std::string now = iso8601_utc_now();
    json trials = json::array();
    for (const auto& t : s.trials_) {
      json j = trial_json(t, req.participant);
      j["zone_feedback"] = t.zone_feedback;
      j["duration_s"] = t.duration_s;
      trials.push_back(j);
    }
    s.session_ = {{"session_id", s.session_id_},
                  {"participant", req.participant},
                  {"stature_m", req.stature_m},
                  {"arm_order", s.arm_order_},
                  {"protocol",
                   {{"file", req.protocol_file},
                    {"name", protocol.name},
                    {"description", protocol.description},
                    {"content", req.protocol_text},
                    {"hash", protocol_hash(protocol, s.trials_)}}},
                  {"controller",
                   {{"prosthesis", controller_json(protocol.prosthesis)},
                    {"natural", controller_json(protocol.natural)}}},
                  {"software_version", CEAC_VERSION},
                  {"created", now},
                  {"updated", now},
                  {"resumes", 0},
                  {"trials", trials}};
  }
  for (const auto& t : s.trials_) s.progress_.try_emplace(t.id);
  s.save_session();
  s.save_progress();
  return s;
}

size_t SessionStore::first_unfinished() const {
  for (size_t i = 0; i < trials_.size(); ++i)
    if (!is_finished(progress_.at(trials_[i].id).status)) return i;
  return trials_.size();
}

size_t SessionStore::count(const std::string& status) const {
  size_t n = 0;
  for (const auto& t : trials_) n += progress_.at(t.id).status == status ? 1 : 0;
  return n;
}

const TrialProgress& SessionStore::progress(const std::string& trial_id) const {
  auto it = progress_.find(trial_id);
  if (it == progress_.end()) throw ProtocolError("unknown trial id '" + trial_id + "'");
  return it->second;
}

void SessionStore::begin_attempt(const std::string& trial_id) {
  auto& p = progress_.at(trial_id);
  ++p.attempts;
  p.updated = iso8601_utc_now();
  save_progress();
}

void SessionStore::mark(const std::string& trial_id, const std::string& status,
                        const std::string& reason, double completion_time_s) {
  auto& p = progress_.at(trial_id);
  p.status = status;
  p.reason = reason;
  if (completion_time_s >= 0 || status != "done") p.completion_time_s = completion_time_s;
  p.updated = iso8601_utc_now();
  save_progress();
}

json SessionStore::progress_json() const {
  json trials = json::object();
  json order = json::array();
  for (const auto& t : trials_) {
    const auto& p = progress_.at(t.id);
    json e = {{"status", p.status},
              {"reason", p.reason},
              {"attempts", p.attempts},
              {"updated", p.updated}};
    if (p.completion_time_s >= 0) e["completion_time_s"] = p.completion_time_s;
    trials[t.id] = e;
    order.push_back(t.id);
  }
  return {
      {"session_id", session_id_},
      {"updated", iso8601_utc_now()},
      {"total", trials_.size()},
      {"done", count("done")},
      {"skipped", count("skipped")},
      {"next", first_unfinished() < trials_.size() ? json(trials_[first_unfinished()].id) : json()},
      {"order", order},
      {"trials", trials}};
}

void SessionStore::save_progress() const {
  write_file_atomic(dir_ + "/progress.json", progress_json().dump(2) + "\n");
}

void SessionStore::save_session() const {
  write_file_atomic(dir_ + "/session.json", session_.dump(2) + "\n");
}

}  // namespace ceac::protocol
