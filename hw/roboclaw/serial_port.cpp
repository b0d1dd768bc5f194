#include "roboclaw/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>

#include "util/clock.hpp"
#include "util/errno_text.hpp"

namespace ceac::hw::roboclaw {

namespace {

// Milliseconds left until a monotonic deadline, rounded up so that a short wait still polls.
std::mutex& observer_mutex() {
  static std::mutex m;
  return m;
}
SerialPort::WriteObserver& observer() {
  static SerialPort::WriteObserver o;
  return o;
}

int remaining_ms(int64_t deadline_ns) {
  const int64_t left = deadline_ns - util::monotonic_ns();
  if (left <= 0) return 0;
  return static_cast<int>((left + 999'999) / 1'000'000);
}

}  // namespace

SerialPort::~SerialPort() { close(); }

void SerialPort::set_write_observer(WriteObserver o) {
  std::lock_guard<std::mutex> lock(observer_mutex());
  observer() = std::move(o);
}

unsigned SerialPort::baud_constant(int baud) {
  switch (baud) {
    case 2400:
      return B2400;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
  }
  // The RoboClaw packet serial baud rates, all of which termios has as constants.
  throw SerialError("unsupported baud rate " + std::to_string(baud) +
                    " (RoboClaw: 2400, 9600, 19200, 38400, 57600, 115200, 230400, 460800)");
}

void SerialPort::open(const std::string& device, int baud) {
  close();
  const unsigned speed = baud_constant(baud);
  // O_NONBLOCK so that open() does not wait for carrier detect; reads are bounded by poll().
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0)
    throw SerialError("cannot open serial device '" + device + "': " + util::errno_text(errno));
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    throw SerialError("serial device '" + device + "' is not a terminal: " + util::errno_text(err));
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  tio.c_cflag = (tio.c_cflag & ~CSIZE) | CS8;
  tio.c_iflag &= ~(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  cfsetispeed(&tio, speed);
  cfsetospeed(&tio, speed);
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    throw SerialError("cannot configure serial device '" + device + "' at " + std::to_string(baud) +
                      " baud: " + util::errno_text(err));
  }
  fd_ = fd;
  device_ = device;
  flush_input();
}

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SerialPort::flush_input() {
  if (fd_ < 0) return;
  tcflush(fd_, TCIFLUSH);
  // A pty does not always honour TCIFLUSH for bytes already queued: drain what is there.
  uint8_t sink[256];
  while (::read(fd_, sink, sizeof sink) > 0) {
  }
}

bool SerialPort::write_all(const uint8_t* data, size_t n, int64_t deadline_ns) {
  if (fd_ < 0) return false;
  {
    // Before the bytes can be read on the other side, so that an observer never lags them.
    std::lock_guard<std::mutex> lock(observer_mutex());
    if (observer()) observer()(device_, util::monotonic_ns(), data, n);
  }
  size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd_, data + done, n - done);
    if (w > 0) {
      done += static_cast<size_t>(w);
      continue;
    }
    if (w < 0 && errno != EAGAIN && errno != EINTR) return false;
    pollfd p{fd_, POLLOUT, 0};
    const int ms = remaining_ms(deadline_ns);
    if (ms == 0) return false;
    if (poll(&p, 1, ms) < 0 && errno != EINTR) return false;
  }
  return true;
}

size_t SerialPort::read_exact(uint8_t* data, size_t n, int64_t deadline_ns) {
  if (fd_ < 0) return 0;
  size_t done = 0;
  while (done < n) {
    const ssize_t r = ::read(fd_, data + done, n - done);
    if (r > 0) {
      done += static_cast<size_t>(r);
      continue;
    }
    if (r < 0 && errno != EAGAIN && errno != EINTR) break;
    const int ms = remaining_ms(deadline_ns);
    if (ms == 0) break;
    pollfd p{fd_, POLLIN, 0};
    const int ready = poll(&p, 1, ms);
    if (ready < 0 && errno != EINTR) break;
    if (ready > 0 && (p.revents & (POLLERR | POLLNVAL))) break;
    // POLLHUP on a pty whose master went away: keep waiting until the deadline, then give up.
    if (ready > 0 && (p.revents & POLLHUP) && !(p.revents & POLLIN)) {
      usleep(1000);
    }
  }
  return done;
}

}  // namespace ceac::hw::roboclaw
