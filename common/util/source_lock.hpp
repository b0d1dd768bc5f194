#pragma once
// One data source drives a consumer (the controller's trunk angle, the task server's pen): the
// configured source, or the first one heard. Samples of any other source are refused and counted;
// mixing two sources into one stream resets or drives whatever depends on it. Not thread-safe:
// the caller holds its own lock (or calls it from one thread).
//
// A source is its id (a data field, which any writer can copy) and, where the transport tells,
// the writer's identity (the DDS publication GUID): a second writer that copies the followed id
// is still foreign. A followed source that has been silent for `release_after_ns` (0 = never)
// is released: the next source heard (matching the configured id, if one is configured) is
// followed instead, so a dead or stray first source cannot lock the real one out for good.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace ceac::util {

class SourceLock {
 public:
  enum class Verdict {
    kFollowed,    ///< the followed source
    kLockedNow,   ///< the first sample heard: its source is followed from now on
    kSwitched,    ///< the followed source was silent past the release time: this one follows
    kForeign,     ///< another source, seen before
    kNewForeign,  ///< another source, seen for the first time (worth a log line)
  };

  /// `source_id`: the source to follow; empty = the first one heard.
  explicit SourceLock(std::string source_id = {}, int64_t release_after_ns = 0)
      : configured_(std::move(source_id)), release_after_ns_(release_after_ns) {}

  /// `writer`: the writer's identity ("" where unknown); `now_ns`: a monotonic time, used for
  /// the release (any constant where release is off).
  Verdict check(const std::string& id, const std::string& writer = {}, int64_t now_ns = 0) {
    const bool id_allowed = configured_.empty() || id == configured_;
    if (!locked_ && id_allowed) {
      follow(id, writer, now_ns);
      return Verdict::kLockedNow;
    }
    if (locked_ && id == source_ && writer == writer_) {
      last_ns_ = now_ns;
      return Verdict::kFollowed;
    }
    if (locked_ && id_allowed && release_after_ns_ > 0 && now_ns - last_ns_ > release_after_ns_) {
      ++switches_;
      follow(id, writer, now_ns);
      return Verdict::kSwitched;
    }
    ++foreign_;
    // Remembered up to a bound: a flood of made-up ids must not grow memory.
    const std::string key = id + '\n' + writer;
    if (seen_.size() < 16 && std::find(seen_.begin(), seen_.end(), key) == seen_.end()) {
      seen_.push_back(key);
      return Verdict::kNewForeign;
    }
    return Verdict::kForeign;
  }
  static bool accepted(Verdict v) {
    return v == Verdict::kFollowed || v == Verdict::kLockedNow || v == Verdict::kSwitched;
  }

  /// The followed source id (the configured one before any sample).
  const std::string& source() const { return locked_ ? source_ : configured_; }
  const std::string& writer() const { return writer_; }  ///< the followed writer ("" = any)
  bool locked() const { return locked_; }
  uint64_t foreign() const { return foreign_; }    ///< samples refused
  uint64_t switches() const { return switches_; }  ///< releases of a silent source

 private:
  void follow(const std::string& id, const std::string& writer, int64_t now_ns) {
    locked_ = true;
    source_ = id;
    writer_ = writer;
    last_ns_ = now_ns;
    seen_.clear();  // the old source, if it comes back, is worth a log line
  }

  std::string configured_;
  int64_t release_after_ns_;
  bool locked_ = false;
  std::string source_;
  std::string writer_;
  int64_t last_ns_ = 0;
  uint64_t foreign_ = 0;
  uint64_t switches_ = 0;
  std::vector<std::string> seen_;
};

}  // namespace ceac::util
