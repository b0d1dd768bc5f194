#pragma once
// The task-session set-up the renderer, feedback and recorder tests share: the shipped path and
// layout files, one 60 Hz frame, and a trial loaded and started.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "contracts/contracts.hpp"
#include "support.hpp"
#include "tasks/session.hpp"

namespace ceac::test {

constexpr int64_t kFrame = 16'666'667;  ///< one 60 Hz frame (ns)

/// A session reading the repository's experiment/paths and experiment/layouts.
inline tasks::SessionConfig shipped() {
  tasks::SessionConfig cfg;
  cfg.paths_dir = source("experiment/paths");
  cfg.layouts_dir = source("experiment/layouts");
  return cfg;
}

/// Loads `task` on `path` (a path or layout name) at `speed` and starts it, at time `t` (ns).
inline void load(tasks::TaskSession& s, const std::string& task, const std::string& path,
                 const std::string& speed = "SLOW", int64_t t = 1'000'000'000) {
  tasks::Command c{1, "load", "t1", task, path, speed, true};
  ASSERT_EQ(s.handle(c, t).event, contracts::TaskEvent::kLoaded);
  tasks::Command st{2, "start", "", "", "", "", true};
  s.handle(st, t);
}

}  // namespace ceac::test
