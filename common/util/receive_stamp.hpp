#pragma once
// The kernel's receive stamp of a UDP datagram (SO_TIMESTAMPNS): when it reached the socket,
// before this process woke up to read it. ceac-tracker stamps its rows with it, and the latency
// benchmark's raw-UDP baseline must stamp the same instant.
#include <sys/socket.h>

#include <cstdint>
#include <cstring>
#include <ctime>

namespace ceac::util {

/// Bytes of a recvmsg() control buffer with room for the stamp.
constexpr size_t kReceiveStampControlBytes = CMSG_SPACE(sizeof(timespec));

/// The stamp (wall clock, ns since the Unix epoch) in the control data recvmsg() filled `msg`
/// with, or `fallback_ns` if there is none (SO_TIMESTAMPNS not set on the socket).
inline int64_t kernel_receive_ns(msghdr& msg, int64_t fallback_ns) {
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c))
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    }
  return fallback_ns;
}

}  // namespace ceac::util
