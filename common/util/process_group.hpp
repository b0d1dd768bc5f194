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

/// When `ceac launch` starts a process again after it exited on its own.
enum class RestartPolicy { kNever, kOnFailure, kAlways };

struct ProcessSpec {
  std::string name;                        ///< prefix of its log lines
  std::vector<std::string> command;        ///< argv; argv[0] resolved on PATH or as given
  std::map<std::string, std::string> env;  ///< added to the environment
  bool required = true;                    ///< if it exits on its own, stop everything
  double start_delay_s = 0.0;              ///< wait before starting it (s)
  /// on-failure: after a non-zero exit or a signal (kill -9); always: after any exit.
  RestartPolicy restart = RestartPolicy::kNever;
  double restart_backoff_s = 1.0;       ///< wait before the first restart; doubles each time (s)
  double restart_backoff_max_s = 30.0;  ///< the longest wait (s)
  int max_restarts = 5;                 ///< restarts allowed within restart_window_s; then it
  double restart_window_s = 60.0;       ///< counts as stopped (required: everything stops)
};

class ProcessGroup {
 public:
  explicit ProcessGroup(std::ostream& out) : out_(out) {}
  ~ProcessGroup();

  /// Starts a process. Throws std::runtime_error if it cannot be started.
  void start(const ProcessSpec& spec);
  /// Pumps output, reaps exits and restarts processes by their policy, for up to timeout_ms.
  /// Returns the name of a required process that exited on its own and is not restarted, or "".
  std::string poll(int timeout_ms);
  /// SIGTERM to all (in reverse start order), SIGKILL to those left after timeout_s.
  /// Returns true if every process exited with status 0 after SIGTERM.
  bool stop_all(double timeout_s);
  size_t running() const;
  /// Restarts of `name` so far.
  int restarts(const std::string& name) const;

 private:
  struct Child {
    ProcessSpec spec;
    pid_t pid = -1;
    int out_fd = -1;
    std::string partial;
    bool exited = false;
    int status = 0;
    int restarts = 0;
    std::vector<double> restart_times_s;  // monotonic, within the window
    double restart_at_s = -1.0;           // a restart is due then (monotonic s); -1 none
  };
  void spawn(Child& c);
  /// A child exited: schedule its restart (true) or not (false).
  bool schedule_restart(Child& c);
  void pump(Child& c);
  void reap();

  std::ostream& out_;
  std::vector<Child> children_;
  bool stopping_ = false;
};

}  // namespace ceac::util
