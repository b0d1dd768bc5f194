#pragma once
// One data source drives a consumer (the controller's trunk angle, the task server's pen): the
// configured source, or the first one heard. Samples of any other source are refused and counted;
// mixing two sources into one stream resets or drives whatever depends on it. Not thread-safe:
// the caller holds its own lock.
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
    kForeign,     ///< another source, seen before
    kNewForeign,  ///< another source, seen for the first time (worth a log line)
  };

  /// `source_id`: the source to follow; empty = the first one heard.
  explicit SourceLock(std::string source_id = {}) : source_(std::move(source_id)) {}

  Verdict check(const std::string& id) {
    if (source_.empty()) {
      source_ = id;
      return Verdict::kLockedNow;
    }
    if (id == source_) return Verdict::kFollowed;
    ++foreign_;
    // Remembered up to a bound: a flood of made-up ids must not grow memory.
    if (seen_.size() < 16 && std::find(seen_.begin(), seen_.end(), id) == seen_.end()) {
      seen_.push_back(id);
      return Verdict::kNewForeign;
    }
    return Verdict::kForeign;
  }
  static bool accepted(Verdict v) { return v == Verdict::kFollowed || v == Verdict::kLockedNow; }

  const std::string& source() const { return source_; }
  uint64_t foreign() const { return foreign_; }  ///< samples refused

 private:
  std::string source_;
  uint64_t foreign_ = 0;
  std::vector<std::string> seen_;
};

}  // namespace ceac::util
