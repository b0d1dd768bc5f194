#include "util/process_group.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "util/errno_text.hpp"

namespace ceac::util {

ProcessGroup::~ProcessGroup() {
  try {
    stop_all(2.0);
  } catch (const std::exception& e) {
    // A destructor must not throw; the children got SIGTERM/SIGKILL as far as stop_all came.
    std::fprintf(stderr, "stopping the process group: %s\n", e.what());
  }
}

namespace {
double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

void ProcessGroup::start(const ProcessSpec& spec) {
  if (spec.command.empty()) throw std::runtime_error("process '" + spec.name + "' has no command");
  if (spec.start_delay_s > 0)
    std::this_thread::sleep_for(std::chrono::duration<double>(spec.start_delay_s));
  Child c;
  c.spec = spec;
  spawn(c);
  children_.push_back(std::move(c));
}

void ProcessGroup::spawn(Child& c) {
  const ProcessSpec& spec = c.spec;
  int pipe_fd[2];
  if (pipe2(pipe_fd, O_CLOEXEC) != 0) throw std::runtime_error("pipe: " + util::errno_text(errno));
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork: " + util::errno_text(errno));
  if (pid == 0) {
    setpgid(0, 0);  // its own group: a Ctrl-C in the terminal goes to us, we stop it in order
    dup2(pipe_fd[1], 1);
    dup2(pipe_fd[1], 2);
    // The forked child is single-threaded until exec: setenv and strerror are safe here.
    for (const auto& [k, v] : spec.env)
      setenv(k.c_str(), v.c_str(), 1);  // NOLINT(concurrency-mt-unsafe)
    std::vector<char*> argv;
    std::vector<std::string> copy = spec.command;
    argv.reserve(copy.size() + 1);
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    fprintf(stderr, "cannot start '%s': %s\n", spec.command[0].c_str(),
            strerror(errno));  // NOLINT(concurrency-mt-unsafe)
    _exit(127);
  }
  close(pipe_fd[1]);
  fcntl(pipe_fd[0], F_SETFL, O_NONBLOCK);
  c.pid = pid;
  c.out_fd = pipe_fd[0];
  c.exited = false;
  c.status = 0;
  c.partial.clear();
  out_ << "[launch] " << (c.restarts ? "restarted " : "started ") << spec.name << " (pid " << pid
       << (c.restarts ? ", restart " + std::to_string(c.restarts) : std::string()) << "):";
  for (const auto& a : spec.command) out_ << " " << a;
  out_ << std::endl;
}

bool ProcessGroup::schedule_restart(Child& c) {
  const ProcessSpec& s = c.spec;
  const bool failed = !WIFEXITED(c.status) || WEXITSTATUS(c.status) != 0;
  if (s.restart == RestartPolicy::kNever || (s.restart == RestartPolicy::kOnFailure && !failed))
    return false;
  const double now = now_s();
  auto& times = c.restart_times_s;
  times.erase(std::remove_if(times.begin(), times.end(),
                             [&](double t) { return now - t > s.restart_window_s; }),
              times.end());
  if (static_cast<int>(times.size()) >= s.max_restarts) {
    out_ << "[launch] " << s.name << ": " << times.size() << " restarts within "
         << s.restart_window_s << " s, not restarted again" << std::endl;
    return false;
  }
  // Backoff doubles with each restart still in the window: a crash loop slows down.
  const double backoff =
      std::min(s.restart_backoff_max_s,
               s.restart_backoff_s * std::pow(2.0, static_cast<double>(times.size())));
  times.push_back(now + backoff);
  c.restart_at_s = now + backoff;
  out_ << "[launch] " << s.name << ": restarting in " << backoff << " s (policy "
       << (s.restart == RestartPolicy::kAlways ? "always" : "on-failure") << ")" << std::endl;
  return true;
}

void ProcessGroup::pump(Child& c) {
  if (c.out_fd < 0) return;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(c.out_fd, buffer, sizeof(buffer));
    if (n > 0) {
      c.partial.append(buffer, static_cast<size_t>(n));
      size_t nl;
      while ((nl = c.partial.find('\n')) != std::string::npos) {
        out_ << "[" << c.spec.name << "] " << c.partial.substr(0, nl) << "\n";
        c.partial.erase(0, nl + 1);
      }
      continue;
    }
    if (n == 0) {  // EOF: the child closed its output
      if (!c.partial.empty()) out_ << "[" << c.spec.name << "] " << c.partial << "\n";
      c.partial.clear();
      close(c.out_fd);
      c.out_fd = -1;
    }
    break;
  }
  out_.flush();
}

void ProcessGroup::reap() {
  for (auto& c : children_) {
    if (c.exited) continue;
    int status = 0;
    if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
      c.exited = true;
      c.status = status;
      pump(c);
      if (WIFEXITED(status))
        out_ << "[launch] " << c.spec.name << " exited with status " << WEXITSTATUS(status)
             << std::endl;
      else if (WIFSIGNALED(status))
        out_ << "[launch] " << c.spec.name << " killed by signal " << WTERMSIG(status) << std::endl;
    }
  }
}

std::string ProcessGroup::poll(int timeout_ms) {
  std::vector<pollfd> fds;
  std::vector<Child*> owners;
  for (auto& c : children_)
    if (c.out_fd >= 0) {
      fds.push_back({c.out_fd, POLLIN, 0});
      owners.push_back(&c);
    }
  if (!fds.empty()) {
    if (::poll(fds.data(), fds.size(), timeout_ms) > 0)
      for (size_t i = 0; i < fds.size(); ++i)
        if (fds[i].revents) pump(*owners[i]);
  } else {
    std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
  }
  std::vector<bool> before;
  for (const auto& c : children_) before.push_back(c.exited);
  reap();
  std::string died;
  for (size_t i = 0; i < children_.size(); ++i) {
    Child& c = children_[i];
    if (!before[i] && c.exited && (stopping_ || !schedule_restart(c)) && c.spec.required &&
        died.empty())
      died = c.spec.name;
  }
  for (auto& c : children_)
    if (c.exited && c.restart_at_s >= 0 && now_s() >= c.restart_at_s) {
      c.restart_at_s = -1.0;
      ++c.restarts;
      spawn(c);
    }
  return died;
}

int ProcessGroup::restarts(const std::string& name) const {
  for (const auto& c : children_)
    if (c.spec.name == name) return c.restarts;
  return 0;
}

size_t ProcessGroup::running() const {
  size_t n = 0;
  for (const auto& c : children_) n += c.exited ? 0 : 1;
  return n;
}

bool ProcessGroup::stop_all(double timeout_s) {
  bool clean = true;
  for (auto& c : children_) c.restart_at_s = -1.0;  // a pending restart is not made
  for (auto it = children_.rbegin(); it != children_.rend(); ++it) {
    if (it->exited) {
      if (!WIFEXITED(it->status) || WEXITSTATUS(it->status) != 0) clean = false;
      continue;
    }
    kill(it->pid, SIGTERM);
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  stopping_ = true;  // poll() below must not restart what SIGTERM stops
  while (running() > 0 && std::chrono::steady_clock::now() < end) poll(20);
  stopping_ = false;
  for (auto& c : children_) {
    if (c.exited) continue;
    out_ << "[launch] " << c.spec.name << " did not stop in " << timeout_s << " s: SIGKILL"
         << std::endl;
    kill(c.pid, SIGKILL);
    waitpid(c.pid, &c.status, 0);
    c.exited = true;
    clean = false;
  }
  for (auto& c : children_) {
    pump(c);
    if (c.out_fd >= 0) {
      close(c.out_fd);
      c.out_fd = -1;
    }
    if (!WIFEXITED(c.status) || WEXITSTATUS(c.status) != 0) clean = false;
  }
  children_.clear();
  return clean;
}

}  // namespace ceac::util
