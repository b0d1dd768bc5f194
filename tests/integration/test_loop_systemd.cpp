// ceac-controller under systemd's notify protocol (Type=notify, WatchdogSec=): the test plays
// systemd's side of the socket. The controller says READY=1 once its loop runs, sends WATCHDOG=1
// keep-alives while the loop iterates, and STOPPING=1 on SIGTERM.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>

#include "loop_fixture.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {

/// systemd's end of $NOTIFY_SOCKET: a datagram socket collecting the notifications.
class NotifySocket {
 public:
  explicit NotifySocket(std::string path) : path_(std::move(path)) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    path_.copy(a.sun_path, sizeof(a.sun_path) - 1);
    bound_ = bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
    timeval tv{0, 100'000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  }
  ~NotifySocket() { close(fd_); }
  bool bound() const { return bound_; }
  /// Every notification received so far (each datagram one string).
  const std::vector<std::string>& poll() {
    char buf[4096];
    for (;;) {
      const ssize_t n = recv(fd_, buf, sizeof(buf), MSG_DONTWAIT);
      if (n <= 0) break;
      messages_.emplace_back(buf, static_cast<size_t>(n));
    }
    return messages_;
  }
  size_t count(const std::string& what) {
    size_t n = 0;
    for (const auto& m : poll()) n += m.find(what) != std::string::npos;
    return n;
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
  std::vector<std::string> messages_;
};

}  // namespace

TEST_F(LoopTest, TheControllerSpeaksSystemdsNotifyProtocolWhileItsLoopRuns) {
  NotifySocket systemd(dir_.file("notify.sock"));
  ASSERT_TRUE(systemd.bound());
  // As systemd sets them for a Type=notify unit with WatchdogSec=0.4 (keep-alive every 0.2 s).
  auto controller = start_controller(
      {}, {{"NOTIFY_SOCKET", dir_.file("notify.sock")}, {"WATCHDOG_USEC", "400000"}});
  ASSERT_TRUE(eventually([&] { return systemd.count("READY=1") == 1; }, 20s)) << logs();
  ASSERT_TRUE(eventually([&] { return systemd.count("WATCHDOG=1") >= 5; }, 20s))
      << systemd.count("WATCHDOG=1") << " keep-alives\n"
      << logs();
  controller->kill(SIGTERM);
  EXPECT_EQ(controller->wait(10s), 0) << logs();
  EXPECT_EQ(systemd.count("STOPPING=1"), 1u);
}
