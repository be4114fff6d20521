// The CMSDK APB UART (ARM DDI 0479C, Cortex-M System Design Kit TRM, §4.3)
// as the serial link: interrupt-driven receive into a byte ring, interrupt-
// driven transmit out of another, so try_send() takes a whole batch or
// nothing and never waits, like the STM32 link's DMA.
//
// Registers (offsets from the UART's base):
//   DATA 0x00       received byte (read) / byte to send (write)
//   STATE 0x04      bit 0 TX buffer full, 1 RX buffer full, 2/3 TX/RX overrun (write 1 to clear)
//   CTRL 0x08       bit 0 TX enable, 1 RX enable, 2 TX interrupt, 3 RX interrupt,
//                   4/5 TX/RX overrun interrupt
//   INTSTATUS 0x0C  bit 0 TX, 1 RX, 2/3 overruns (write 1 to clear)
//   BAUDDIV 0x10    APB clock / baud, at least 16
// The UART has a one-byte buffer each way and no FIFO. QEMU's model takes
// the next byte from its character device only once DATA has been read, and
// sends a written byte at once (no baud timing), raising the TX interrupt
// when the buffer empties again.
//
// Flow control: when the receive ring is full the RX handler leaves the byte
// in DATA and masks its interrupt; receive() takes it once there is room.
// The UART then holds its sender back (under QEMU the host's writes wait in
// the pipe), so a host that sends faster than the firmware decodes loses
// nothing. A byte the UART itself overran is still counted.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/hal/serial_link.hpp"
#include "hmcl/hal/spsc_byte_ring.hpp"
#include "hmcl/stm32f7/cortex_m7.hpp"
#include "hmcl/stm32f7/register.hpp"

namespace hmcl::mps2 {

using stm32f7::bit;
using stm32f7::Register;

namespace uart_state {
inline constexpr std::uint32_t tx_full = bit(0);
inline constexpr std::uint32_t rx_full = bit(1);
inline constexpr std::uint32_t tx_overrun = bit(2);
inline constexpr std::uint32_t rx_overrun = bit(3);
}  // namespace uart_state
namespace uart_ctrl {
inline constexpr std::uint32_t tx_enable = bit(0);
inline constexpr std::uint32_t rx_enable = bit(1);
inline constexpr std::uint32_t tx_interrupt = bit(2);
inline constexpr std::uint32_t rx_interrupt = bit(3);
inline constexpr std::uint32_t rx_overrun_interrupt = bit(5);
}  // namespace uart_ctrl
namespace uart_intstatus {
inline constexpr std::uint32_t tx = bit(0);
inline constexpr std::uint32_t rx = bit(1);
inline constexpr std::uint32_t rx_overrun = bit(3);
}  // namespace uart_intstatus
inline constexpr std::uint32_t kMinimumBaudDivider = 16;

template <std::uintptr_t Base>
struct CmsdkUart {
  using DATA = Register<Base + 0x00>;
  using STATE = Register<Base + 0x04>;
  using CTRL = Register<Base + 0x08>;
  using INTSTATUS = Register<Base + 0x0C>;
  using BAUDDIV = Register<Base + 0x10>;

  static constexpr std::uint32_t divider_for(std::uint32_t apb_clock_hz, std::uint32_t baud) {
    const std::uint32_t divider = (apb_clock_hz + baud / 2u) / baud;
    return divider < kMinimumBaudDivider ? kMinimumBaudDivider : divider;
  }

  // Blocking byte output for the fault path only, where interrupts are off
  // and the rings may be in any state. Bounded: a stuck UART must not hang
  // the path that is trying to report and exit.
  static void write_polled(std::uint8_t byte) {
    for (std::uint32_t poll = 0; poll < 100'000 && STATE::any(uart_state::tx_full); ++poll) {
    }
    DATA::write(byte);
  }
};

template <typename Uart, std::size_t RxCapacity, std::size_t TxCapacity>
class CmsdkUartLink {
 public:
  void start(std::uint32_t apb_clock_hz, std::uint32_t baud) {
    Uart::CTRL::write(0);
    Uart::INTSTATUS::write(uart_intstatus::tx | uart_intstatus::rx | uart_intstatus::rx_overrun);
    Uart::BAUDDIV::write(Uart::divider_for(apb_clock_hz, baud));
    Uart::CTRL::write(uart_ctrl::tx_enable | uart_ctrl::rx_enable | uart_ctrl::tx_interrupt |
                      uart_ctrl::rx_interrupt | uart_ctrl::rx_overrun_interrupt);
  }

  // --- SerialLink ---
  bool try_send(std::span<const std::uint8_t> frame) {
    if (frame.empty() || frame.size() > TxCapacity - tx_.size()) return false;
    for (const std::uint8_t byte : frame) (void)tx_.push(byte);
    kick_transmitter();
    return true;
  }
  std::size_t receive(std::span<std::uint8_t> buffer) {
    const std::size_t n = rx_.pop(buffer);
    if (rx_paused_.load(std::memory_order_acquire) && n > 0) resume_receiving();
    return n;
  }
  std::uint32_t receive_overruns() const { return rx_overruns_.load(std::memory_order_relaxed); }
  std::size_t transmit_room() const { return TxCapacity - tx_.size(); }

  bool receive_pending() const { return rx_.size() != 0; }
  bool transmit_idle() const { return tx_.size() == 0 && !Uart::STATE::any(uart_state::tx_full); }

  // Call from the RX interrupt handler.
  void on_receive_interrupt() {
    Uart::INTSTATUS::write(uart_intstatus::rx);
    move_received_bytes();
  }
  // Call from the TX interrupt handler: the buffer emptied, send the next byte.
  void on_transmit_interrupt() {
    Uart::INTSTATUS::write(uart_intstatus::tx);
    send_next_byte();
  }
  // Call from the overrun interrupt handler (bytes the UART lost itself).
  void on_overrun_interrupt() {
    if (Uart::STATE::any(uart_state::rx_overrun)) {
      rx_overruns_.fetch_add(1, std::memory_order_relaxed);
      Uart::STATE::write(uart_state::rx_overrun);
    }
    Uart::INTSTATUS::write(uart_intstatus::rx_overrun);
  }

 private:
  // The TX interrupt only fires when a byte leaves the buffer, so the first
  // byte of a batch for an idle UART is written here, with interrupts off so
  // that this and the handler never both take from the ring. (Masking the
  // UART's TX interrupt in CTRL instead would lose the completion event.)
  void kick_transmitter() {
    stm32f7::cpu::disable_interrupts();
    send_next_byte();
    stm32f7::cpu::enable_interrupts();
  }
  // Moves bytes from DATA into the ring until either is empty; with the ring
  // full the byte stays in DATA and the RX interrupt is masked (flow control,
  // above). Runs in the RX handler, or with interrupts off.
  void move_received_bytes() {
    while (Uart::STATE::any(uart_state::rx_full)) {
      if (rx_.size() == RxCapacity) {
        Uart::CTRL::clear(uart_ctrl::rx_interrupt);
        rx_paused_.store(true, std::memory_order_release);
        return;
      }
      (void)rx_.push(static_cast<std::uint8_t>(Uart::DATA::read()));
    }
  }
  // The RX interrupt is unmasked before the held bytes are moved, so a byte
  // arriving after the move raises it again (its handler finds DATA empty
  // or takes the byte), and none is left in DATA unnoticed.
  void resume_receiving() {
    stm32f7::cpu::disable_interrupts();
    rx_paused_.store(false, std::memory_order_relaxed);
    Uart::CTRL::set(uart_ctrl::rx_interrupt);
    move_received_bytes();
    stm32f7::cpu::enable_interrupts();
  }

  // A byte is written only into an empty buffer; if one is still in flight,
  // its completion interrupt sends the next.
  void send_next_byte() {
    if (Uart::STATE::any(uart_state::tx_full)) return;
    std::uint8_t byte = 0;
    if (tx_.pop(std::span<std::uint8_t>{&byte, 1}) == 1) Uart::DATA::write(byte);
  }

  hal::SpscByteRing<RxCapacity> rx_;
  hal::SpscByteRing<TxCapacity> tx_;
  std::atomic<std::uint32_t> rx_overruns_{0};
  std::atomic<bool> rx_paused_{false};
};

}  // namespace hmcl::mps2
