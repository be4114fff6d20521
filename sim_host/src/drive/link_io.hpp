// Poll and write on a link's non-blocking descriptors (the QEMU pipes and
// FIFOs, a serial port), each failure a LinkError. Private to src/drive/.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "hmcl/sim/drive/target_link.hpp"

namespace hmcl::sim::link_io {

inline std::string errno_text() { return std::strerror(errno); }

// poll() on one descriptor; returns its revents, 0 on timeout.
inline short wait_for(int fd, short events, std::chrono::milliseconds timeout) {
  pollfd entry{fd, events, 0};
  for (;;) {
    const int ready = ::poll(&entry, 1, static_cast<int>(timeout.count()));
    if (ready > 0) return entry.revents;
    if (ready == 0) return 0;
    if (errno != EINTR) throw LinkError("poll on the link failed: " + errno_text());
  }
}

// Writes everything to a non-blocking descriptor, waiting for room at most
// `timeout` each time the other side is not reading.
inline void write_all(int fd, std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout, const std::string& who) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n > 0) {
      bytes = bytes.subspan(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EPIPE) throw LinkError("the target closed the link");  // (no reader left: it exited)
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      if (wait_for(fd, POLLOUT, timeout) == 0) {
        throw LinkError(who + " stopped taking bytes (nothing read for " + std::to_string(timeout.count()) + " ms)");
      }
      continue;
    }
    throw LinkError("writing to " + who + " failed: " + (n < 0 ? errno_text() : std::string("no progress")));
  }
}

inline void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

}  // namespace hmcl::sim::link_io
