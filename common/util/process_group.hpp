#pragma once
// Starts a set of processes, prefixes every line they print with their name, and stops them all
// cleanly (SIGTERM, then SIGKILL after a timeout). The core of `ceac launch`.
#include <sys/types.h>

#include <functional>
#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace ceac::util {

struct ProcessSpec {
  std::string name;                        ///< prefix of its log lines
  std::vector<std::string> command;        ///< argv; argv[0] resolved on PATH or as given
  std::map<std::string, std::string> env;  ///< added to the environment
  bool required = true;                    ///< if it exits on its own, stop everything
  double start_delay_s = 0.0;              ///< wait before starting it (s)
};

class ProcessGroup {
 public:
  explicit ProcessGroup(std::ostream& out) : out_(out) {}
  ~ProcessGroup();

  /// Starts a process. Throws std::runtime_error if it cannot be started.
  void start(const ProcessSpec& spec);
  /// Pumps output and reaps exits for up to timeout_ms. Returns the name of a required process
  /// that exited on its own, or "" if none.
  std::string poll(int timeout_ms);
  /// SIGTERM to all (in reverse start order), SIGKILL to those left after timeout_s.
  /// Returns true if every process exited with status 0 after SIGTERM.
  bool stop_all(double timeout_s);
  size_t running() const;

 private:
  struct Child {
    ProcessSpec spec;
    pid_t pid = -1;
    int out_fd = -1;
    std::string partial;
    bool exited = false;
    int status = 0;
  };
  void pump(Child& c);
  void reap();

  std::ostream& out_;
  std::vector<Child> children_;
};

}  // namespace ceac::util
