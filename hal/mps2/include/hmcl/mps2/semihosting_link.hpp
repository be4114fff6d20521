// The serial link over two host files, by semihosting (semihosting.hpp):
// under QEMU one SYS_WRITE per batch and one SYS_READ for whatever the host
// has sent, instead of one UART interrupt per byte. The files are FIFOs the
// host created; QEMU's read() and write() on them block, so the emulated
// CPU stops (and its instruction count with it) while it waits.
//
// open() takes the file the target writes first, then the one it reads: a
// host that holds the first one's reading end open can tell, once its own
// open of the second for writing succeeds, that the target is connected.
//
// try_send() never refuses a batch (the write waits for the host instead),
// so the transmit room is always the whole capacity and nothing is ever
// dropped; receive() never waits; wait_for_bytes() does, in SYS_READ.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "hmcl/hal/serial_link.hpp"
#include "hmcl/mps2/semihosting.hpp"

namespace hmcl::mps2 {

template <std::size_t RxCapacity, std::size_t TxCapacity>
class SemihostingLink {
 public:
  // False if either file cannot be opened.
  bool open(std::string_view to_host, std::string_view from_host) {
    to_host_ = semihosting::open(to_host, semihosting::kOpenWriteBinary);
    if (to_host_ < 0) return false;
    from_host_ = semihosting::open(from_host, semihosting::kOpenReadBinary);
    return from_host_ >= 0;
  }
  std::int32_t transmit_handle() const { return to_host_; }

  // --- SerialLink ---
  bool try_send(std::span<const std::uint8_t> frame) {
    return !frame.empty() && semihosting::write(to_host_, frame) == frame.size();
  }
  std::size_t receive(std::span<std::uint8_t> buffer) {
    std::size_t n = 0;
    for (; n < buffer.size() && next_ < end_; ++n) buffer[n] = received_[next_++];
    return n;
  }
  std::uint32_t receive_overruns() const { return 0; }  // the host's writes wait instead
  std::size_t transmit_room() const { return TxCapacity; }

  bool receive_pending() const { return next_ != end_; }
  // Waits for the host's next bytes unless some are still unread. Returns
  // false when the host closed its end (no bytes will ever come).
  bool wait_for_bytes() {
    if (receive_pending()) return true;
    next_ = 0;
    end_ = semihosting::read(from_host_, received_);
    return end_ != 0;
  }

 private:
  // (Zero until open(): a link object that is all zeros stays in .bss,
  // rather than taking its initial image, receive buffer included, in flash.)
  std::int32_t to_host_ = 0;
  std::int32_t from_host_ = 0;
  std::array<std::uint8_t, RxCapacity> received_{};
  std::size_t next_ = 0;
  std::size_t end_ = 0;
};

}  // namespace hmcl::mps2
