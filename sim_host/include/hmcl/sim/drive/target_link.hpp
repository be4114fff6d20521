// The byte link between hmcl-sim and a target running the firmware in
// lockstep: the firmware under QEMU (two FIFOs it reads and writes by
// semihosting, or its UART on QEMU's stdin/stdout), or a real board on a
// serial port. Errors are LinkError (a RunError), with a
// message that says what happened and what to do.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "hmcl/sim/drive/run_error.hpp"

namespace hmcl::sim {

class LinkError : public RunError {
 public:
  using RunError::RunError;
};

class ByteLink {
 public:
  virtual ~ByteLink() = default;
  // Sends every byte or throws (the target is gone, or it stopped reading).
  virtual void write(std::span<const std::uint8_t> bytes) = 0;
  // Waits at most `timeout` for bytes and returns how many it read, 0 if
  // none came in time. Throws when the link closed (e.g. QEMU exited).
  virtual std::size_t read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) = 0;
  // "QEMU (qemu-system-arm, image ...)" or "serial port /dev/ttyACM0 at 921600 baud".
  virtual std::string describe() const = 0;
};

// What `--target` names: the host core (no link), the firmware under QEMU,
// or a board on a serial port ("serial:/dev/ttyACM0" or "serial:PATH@BAUD").
struct TargetSpec {
  enum class Kind { host, qemu, serial } kind = Kind::host;
  std::string serial_device;
  std::uint32_t serial_baud = 921'600;  // the STM32 board's link (boards/stm32f746g-disco/board.hpp)
};
// Throws std::invalid_argument with a message naming what is wrong.
TargetSpec parse_target(const std::string& text);

// How the emulated board's link reaches QEMU (boards/qemu-mps2-an500, board.hpp):
// semihosting: two FIFOs this process creates, which the firmware reads and
//   writes whole frames at a time (SYS_READ, SYS_WRITE);
// uart: CMSDK UART 0 on QEMU's stdin/stdout, one byte per interrupt.
enum class QemuLink { semihosting, uart };
// "semihosting" or "uart"; throws std::invalid_argument naming the choices.
QemuLink parse_qemu_link(const std::string& text);

struct QemuOptions {
  std::string program = "qemu-system-arm";  // a name looked up on PATH, or a path
  std::string image;                        // the lockstep firmware ELF
  unsigned icount_shift = 7;                // must match the image's (hal/mps2/.../systick.hpp)
  QemuLink link = QemuLink::semihosting;
};
// Why `image` cannot be run (missing, unreadable); empty if it can.
std::optional<std::string> qemu_image_problem(const std::string& image);

// Starts `qemu-system-arm -M mps2-an500 -nographic -kernel <image>` with
// -icount shift=N (deterministic instruction counts), semihosting (the exit
// status, and the semihosting link's FIFOs on its command line), no
// monitor, and UART 0 on QEMU's stdin/stdout (pipes to us) for the uart
// link. QEMU is killed when the link is destroyed, and dies with this process.
std::unique_ptr<ByteLink> start_qemu(const QemuOptions& options);

// Opens a serial port in raw mode (8N1, no flow control) at `baud`.
std::unique_ptr<ByteLink> open_serial_port(const std::string& device, std::uint32_t baud);

}  // namespace hmcl::sim
