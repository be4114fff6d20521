// A board on a serial port as a ByteLink (hmcl-sim --target serial:DEVICE[@BAUD]):
// the port in raw mode at a termios rate, read and written without blocking.
#include "hmcl/sim/drive/target_link.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <string>

#include "link_io.hpp"

namespace hmcl::sim {
namespace {

using std::chrono::milliseconds;
using namespace link_io;

speed_t termios_speed(std::uint32_t baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 2000000: return B2000000;
    default: throw LinkError("baud rate " + std::to_string(baud) + " is not one termios knows");
  }
}

// A board's serial port (USB VCP or UART adapter): raw 8N1, no flow control.
// Not exercised here (no board attached); the termios setup is the one
// documented for such ports (cfmakeraw, CLOCAL | CREAD, VMIN = VTIME = 0).
class SerialPortLink final : public ByteLink {
 public:
  SerialPortLink(std::string device, std::uint32_t baud) : device_(std::move(device)), baud_(baud) {
    fd_ = ::open(device_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) throw LinkError("cannot open serial port '" + device_ + "': " + errno_text());
    termios settings{};
    if (::tcgetattr(fd_, &settings) != 0) {
      const std::string reason = errno_text();
      ::close(fd_);
      throw LinkError("'" + device_ + "' is not a serial port: " + reason);
    }
    ::cfmakeraw(&settings);
    settings.c_cflag |= CLOCAL | CREAD;
    settings.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
    settings.c_cc[VMIN] = 0;
    settings.c_cc[VTIME] = 0;
    const speed_t speed = termios_speed(baud_);
    ::cfsetispeed(&settings, speed);
    ::cfsetospeed(&settings, speed);
    if (::tcsetattr(fd_, TCSANOW, &settings) != 0) {
      const std::string reason = errno_text();
      ::close(fd_);
      throw LinkError("cannot configure serial port '" + device_ + "': " + reason);
    }
    ::tcflush(fd_, TCIOFLUSH);  // whatever the board sent before we were listening
  }
  ~SerialPortLink() override { ::close(fd_); }

  void write(std::span<const std::uint8_t> bytes) override { write_all(fd_, bytes, milliseconds(2000), describe()); }

  std::size_t read(std::span<std::uint8_t> buffer, milliseconds timeout) override {
    for (;;) {
      const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
        throw LinkError("reading " + describe() + " failed: " + errno_text() + " (board unplugged?)");
      }
      const short events = wait_for(fd_, POLLIN, timeout);
      if (events == 0) return 0;
      if (events & (POLLHUP | POLLERR | POLLNVAL)) throw LinkError(describe() + " closed (board unplugged?)");
    }
  }

  std::string describe() const override {
    return "serial port " + device_ + " at " + std::to_string(baud_) + " baud";
  }

 private:
  std::string device_;
  std::uint32_t baud_;
  int fd_ = -1;
};

}  // namespace

std::unique_ptr<ByteLink> open_serial_port(const std::string& device, std::uint32_t baud) {
  (void)termios_speed(baud);  // an unknown rate fails before the port is touched
  return std::make_unique<SerialPortLink>(device, baud);
}

}  // namespace hmcl::sim
