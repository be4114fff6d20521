// USART as the telemetry link: DMA transmit of whole frames, interrupt
// receive into a ring buffer. RM0385 Rev 8, §31.8 "USART registers";
// DMA transmission §31.5.15.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "hmcl/hal/serial_link.hpp"
#include "hmcl/hal/spsc_byte_ring.hpp"
#include "hmcl/stm32f7/cortex_m7.hpp"
#include "hmcl/stm32f7/dma.hpp"
#include "hmcl/stm32f7/memory_map.hpp"
#include "hmcl/stm32f7/register.hpp"

namespace hmcl::stm32f7 {

namespace usart_cr1 {
inline constexpr std::uint32_t enable = bit(0);             // UE
inline constexpr std::uint32_t receiver_enable = bit(2);    // RE
inline constexpr std::uint32_t transmitter_enable = bit(3); // TE
inline constexpr std::uint32_t rx_not_empty_interrupt = bit(5);  // RXNEIE (also reports ORE)
}  // namespace usart_cr1
namespace usart_cr3 {
inline constexpr std::uint32_t error_interrupt = bit(0);  // EIE: frame/noise errors
inline constexpr std::uint32_t dma_transmit = bit(7);     // DMAT
}  // namespace usart_cr3
namespace usart_isr {
inline constexpr std::uint32_t parity_error = bit(0);
inline constexpr std::uint32_t framing_error = bit(1);
inline constexpr std::uint32_t noise = bit(2);
inline constexpr std::uint32_t overrun = bit(3);
inline constexpr std::uint32_t rx_not_empty = bit(5);
}  // namespace usart_isr
// ICR clear bits sit at the same positions as the ISR flags they clear.
inline constexpr std::uint32_t kUsartLineErrors =
    usart_isr::parity_error | usart_isr::framing_error | usart_isr::noise | usart_isr::overrun;

template <std::uintptr_t Base>
struct Usart {
  using CR1 = Register<Base + 0x00>;
  using CR3 = Register<Base + 0x08>;
  using BRR = Register<Base + 0x0C>;
  using ISR = Register<Base + 0x1C>;
  using ICR = Register<Base + 0x20>;
  using RDR = Register<Base + 0x24>;
  static constexpr std::uintptr_t transmit_data_address = Base + 0x28;  // TDR

  // Oversampling by 16 (§31.5.4): USARTDIV = f_ck / baud, rounded.
  static constexpr std::uint32_t divider_for(std::uint32_t kernel_clock_hz, std::uint32_t baud) {
    return (kernel_clock_hz + baud / 2u) / baud;
  }
};

template <typename UsartRegs, typename TxStream, std::size_t RxCapacity, std::size_t TxCapacity>
class UsartDmaLink {
 public:
  struct Config {
    std::uint32_t kernel_clock_hz;
    std::uint32_t baud;
    std::uint32_t tx_dma_channel;
  };

  void start(const Config& config) {
    config_ = config;
    UsartRegs::CR1::write(0);
    UsartRegs::BRR::write(UsartRegs::divider_for(config.kernel_clock_hz, config.baud));
    UsartRegs::CR3::write(usart_cr3::dma_transmit | usart_cr3::error_interrupt);
    UsartRegs::CR1::write(usart_cr1::enable | usart_cr1::transmitter_enable | usart_cr1::receiver_enable |
                          usart_cr1::rx_not_empty_interrupt);
  }

  // --- SerialLink ---
  bool try_send(std::span<const std::uint8_t> frame) {
    if (frame.empty() || frame.size() > TxCapacity) return false;
    if (TxStream::busy()) return false;  // EN drops to 0 by itself when the last byte is handed over
    std::memcpy(tx_buffer_.data(), frame.data(), frame.size());
    // The buffer's stores must be done before the DMA, another bus master,
    // is started and reads it (Cortex-M7 may reorder them past the enable's
    // store to the device register otherwise).
    cpu::data_memory_barrier();
    TxStream::clear_flags(dma_flag::all);
    TxStream::PAR::write(static_cast<std::uint32_t>(UsartRegs::transmit_data_address));
    TxStream::M0AR::write(static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(tx_buffer_.data())));
    TxStream::NDTR::write(static_cast<std::uint32_t>(frame.size()));
    TxStream::CR::write(dma_cr::channel(config_.tx_dma_channel) |
                        dma_cr::direction(dma_cr::memory_to_peripheral) | dma_cr::memory_increment |
                        dma_cr::memory_size(dma_cr::size_byte) | dma_cr::peripheral_size(dma_cr::size_byte) |
                        dma_cr::priority(dma_cr::priority_medium));
    TxStream::CR::set(dma_cr::enable);
    return true;
  }
  std::size_t receive(std::span<std::uint8_t> buffer) { return rx_.pop(buffer); }
  std::size_t transmit_room() const { return TxStream::busy() ? 0 : TxCapacity; }
  std::uint32_t receive_overruns() const { return rx_overruns_.load(std::memory_order_relaxed); }
  std::uint32_t line_errors() const { return line_errors_.load(std::memory_order_relaxed); }

  // Call from the USART's IRQ handler.
  void on_interrupt() {
    const std::uint32_t status = UsartRegs::ISR::read();
    if (status & kUsartLineErrors) {
      if (status & usart_isr::overrun) rx_overruns_.fetch_add(1, std::memory_order_relaxed);
      if (status & (usart_isr::parity_error | usart_isr::framing_error | usart_isr::noise)) line_errors_.fetch_add(1, std::memory_order_relaxed);
      UsartRegs::ICR::write(status & kUsartLineErrors);
    }
    if (status & usart_isr::rx_not_empty) {
      const auto byte = static_cast<std::uint8_t>(UsartRegs::RDR::read());
      if (!rx_.push(byte)) rx_overruns_.fetch_add(1, std::memory_order_relaxed);
    }
  }

 private:
  Config config_{};
  // DMA reads this buffer: it must sit in memory the DMA can reach and the
  // D-cache does not hold (DTCM, where the linker script puts .bss).
  alignas(4) std::array<std::uint8_t, TxCapacity> tx_buffer_{};
  hal::SpscByteRing<RxCapacity> rx_;
  std::atomic<std::uint32_t> rx_overruns_{0};
  std::atomic<std::uint32_t> line_errors_{0};
};

}  // namespace hmcl::stm32f7
