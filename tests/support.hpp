#pragma once
// Test helpers: temporary directories, running the real executables, the test's DDS domain.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ceac::test {

inline std::string bin(const std::string& name) { return std::string(CEAC_BIN_DIR) + "/" + name; }
inline std::string source(const std::string& rel) {
  return std::string(CEAC_SOURCE_DIR) + "/" + rel;
}

/// The DDS domain ctest assigned to this test executable (CEAC_TEST_DOMAIN), or `fallback`.
inline int test_domain(int fallback = 77) {
  const char* v = std::getenv("CEAC_TEST_DOMAIN");
  return v ? std::atoi(v) : fallback;
}

/// A fresh directory, removed at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "ceac-test-XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct CommandResult {
  int exit_code;
  std::string output;  ///< stdout and stderr together
};

/// Runs a shell command line, capturing its output.
inline CommandResult run(const std::string& command) {
  CommandResult result{-1, {}};
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace ceac::test

// ---- processes and UDP, for the service tests ----
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace ceac::test {

/// A child process of the test: exit status, signals, killed at scope exit.
class ChildProcess {
 public:
  ChildProcess() = default;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (running()) {
      kill(SIGKILL);
      wait();
    }
  }
  pid_t pid() const { return pid_; }
  void kill(int sig) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  bool running() {
    if (pid_ <= 0 || exited_) return false;
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exited_ = true;
      status_ = status;
      return false;
    }
    return true;
  }
  /// Waits for exit (up to timeout); returns the exit code, or -1 (killed by a signal / timeout).
  int wait(std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (running() && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!exited_) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }

 protected:
  /// In the child: replaces it with exe + args (exit 127 if that fails).
  [[noreturn]] static void exec(const std::string& exe, const std::vector<std::string>& args) {
    std::vector<char*> argv;
    std::string exe_copy = exe;
    argv.push_back(exe_copy.data());
    std::vector<std::string> copies = args;
    for (auto& a : copies) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  pid_t pid_ = -1;

 private:
  bool exited_ = false;
  int status_ = 0;
};

/// A real executable started for a test; its stdout+stderr go to a log file.
class Process : public ChildProcess {
 public:
  /// `env`: variables set for the child only (the test's own environment is never changed, so
  /// no thread of the test can read it while it changes).
  Process(const std::string& exe, const std::vector<std::string>& args, const std::string& log_path,
          const std::vector<std::pair<std::string, std::string>>& env = {})
      : log_(log_path) {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
      }
      // The forked child has one thread: nothing reads the environment concurrently.
      for (const auto& [name, value] : env)
        setenv(name.c_str(), value.c_str(), 1);  // NOLINT(concurrency-mt-unsafe)
      exec(exe, args);
    }
  }
  std::string log() const { return read_file(log_); }

 private:
  std::string log_;
};

/// A real executable on a pseudo-terminal, as an operator runs it: type() reaches its stdin as
/// key presses, its output is collected. A thread drains the terminal so that the child never
/// blocks on a full buffer.
class TerminalProcess : public ChildProcess {
 public:
  TerminalProcess(const std::string& exe, const std::vector<std::string>& args) {
    pid_ = forkpty(&master_, nullptr, nullptr, nullptr);
    if (pid_ == 0) exec(exe, args);
    if (pid_ > 0) reader_ = std::thread([this] { drain(); });
  }
  ~TerminalProcess() {
    if (running()) {
      kill(SIGKILL);
      wait();
    }
    stop_ = true;
    if (reader_.joinable()) reader_.join();
    if (master_ >= 0) ::close(master_);
  }
  void type(const std::string& keys) const {
    if (master_ >= 0) (void)!::write(master_, keys.data(), keys.size());
  }
  std::string output() {
    std::lock_guard<std::mutex> lock(mutex_);
    return output_;
  }
  /// Waits until `text` appears in the output at or after `from`; returns where it starts
  /// (std::string::npos on timeout).
  size_t wait_for_output(const std::string& text, std::chrono::milliseconds timeout,
                         size_t from = 0) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const size_t at = output().find(text, from);
      if (at != std::string::npos || std::chrono::steady_clock::now() >= end) return at;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

 private:
  void drain() {
    char buf[4096];
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::read(master_, buf, sizeof(buf));
      if (n <= 0) {  // EIO once the child has gone
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      output_.append(buf, static_cast<size_t>(n));
    }
  }
  int master_ = -1;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::string output_;
  std::thread reader_;
};

/// Sends datagrams to 127.0.0.1:port.
class UdpSender {
 public:
  explicit UdpSender(int port) {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    addr_.sin_family = AF_INET;
    addr_.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &addr_.sin_addr);
  }
  ~UdpSender() { close(fd_); }
  void send(const std::string& payload) const {
    sendto(fd_, payload.data(), payload.size(), 0, reinterpret_cast<const sockaddr*>(&addr_),
           sizeof(addr_));
  }

 private:
  int fd_;
  sockaddr_in addr_{};
};

/// Polls `pred` until true or timeout.
template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

}  // namespace ceac::test
