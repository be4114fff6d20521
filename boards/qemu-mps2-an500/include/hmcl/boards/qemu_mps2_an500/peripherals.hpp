// The emulated board's peripherals bound to drivers. MCU (QEMU) only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "hmcl/boards/qemu_mps2_an500/board.hpp"
#include "hmcl/hal/control_tick.hpp"
#include "hmcl/hal/pressure_adc.hpp"
#include "hmcl/hal/valve_driver.hpp"
#include "hmcl/hal/watchdog.hpp"
#include "hmcl/mps2/cmsdk_uart.hpp"
#include "hmcl/mps2/memory_map.hpp"
#include "hmcl/mps2/semihosting.hpp"
#include "hmcl/mps2/semihosting_link.hpp"
#include "hmcl/mps2/systick.hpp"
#include "hmcl/stm32f7/cortex_m7.hpp"
#include "hmcl/stm32f7/nvic.hpp"

namespace hmcl::boards::qemu_mps2_an500 {

using Uart0 = mps2::CmsdkUart<mps2::base::uart0>;
using LinkUart = mps2::CmsdkUartLink<Uart0, kLinkRxCapacity, kLinkTxCapacity>;
using LinkFiles = mps2::SemihostingLink<kLinkRxCapacity, kLinkTxCapacity>;
using InstructionCounter = mps2::SysTickInstructionCounter;

// The valves are the host plant's: the application's writes only decide what
// the ValveCommand says (its dac_codes), so the driver just keeps them.
class LinkedValves {
 public:
  void write(const hal::ValveCodes& codes) { applied_ = codes; }
  void enter_safe_state() { applied_ = kSafeValveCodes; }
  const hal::ValveCodes& safe_codes() const { return kSafeValveCodes; }
  const hal::ValveCodes& applied() const { return applied_; }

 private:
  hal::ValveCodes applied_ = kSafeValveCodes;
};
static_assert(hal::ValveDriver<LinkedValves>);

// No ADC and no tick in lockstep: the application takes its samples from
// SensorSample frames (ApplicationConfig::lockstep) and never asks these.
struct NoPressureAdc {
  bool latest(hal::PressureSample&) { return false; }
};
static_assert(hal::PressureAdc<NoPressureAdc>);
struct NoControlTick {
  std::uint32_t count() const { return 0; }
};
static_assert(hal::ControlTick<NoControlTick>);

// No watchdog: the host is the one that notices a target that stopped
// answering (its reply timeout), and a watchdog reset would only hide the
// cause. (The AN500's CMSDK watchdog at 0x4000_8000 is left stopped.)
struct NoWatchdog {
  void feed() {}
};
static_assert(hal::Watchdog<NoWatchdog>);

// Where the fault path (fault_handlers.cpp) sends its FaultRecord: the
// semihosting link's file once LockstepLink::start() chose it, else UART 0.
inline std::int32_t g_fault_report_handle = -1;

inline void write_fault_report(std::span<const std::uint8_t> bytes) {
  if (g_fault_report_handle >= 0) {
    (void)mps2::semihosting::write(g_fault_report_handle, bytes);
    return;
  }
  for (const std::uint8_t byte : bytes) Uart0::write_polled(byte);
}

// The lockstep link, chosen once at boot from QEMU's semihosting command
// line (board.hpp): the host FIFOs, or UART 0. Either way the application
// sees one SerialLink; only the wait between frames differs (a blocking
// SYS_READ, or WFI until the RX interrupt has moved a byte).
class LockstepLink {
 public:
  void start() {
    if (open_semihosting_link()) {
      g_fault_report_handle = files_.transmit_handle();
      return;
    }
    uart_.start(mps2::kSystemClockHz, kLinkBaud);
    stm32f7::Nvic::set_priority(mps2::irq::uart0_rx, kPriorityUartRx);
    stm32f7::Nvic::set_priority(mps2::irq::uart_overrun, kPriorityUartRx);
    stm32f7::Nvic::set_priority(mps2::irq::uart0_tx, kPriorityUartTx);
    stm32f7::Nvic::enable(mps2::irq::uart0_rx);
    stm32f7::Nvic::enable(mps2::irq::uart_overrun);
    stm32f7::Nvic::enable(mps2::irq::uart0_tx);
  }

  // --- SerialLink ---
  bool try_send(std::span<const std::uint8_t> frame) {
    return on_files_ ? files_.try_send(frame) : uart_.try_send(frame);
  }
  std::size_t receive(std::span<std::uint8_t> buffer) {
    return on_files_ ? files_.receive(buffer) : uart_.receive(buffer);
  }
  std::uint32_t receive_overruns() const { return on_files_ ? files_.receive_overruns() : uart_.receive_overruns(); }
  std::size_t transmit_room() const { return on_files_ ? files_.transmit_room() : uart_.transmit_room(); }

  // The main loop's wait for the host's next bytes. On the FIFOs, the host
  // closing its end is the end of the run: QEMU exits with status 0.
  void wait_for_bytes() {
    if (!on_files_) {
      // PRIMASK around the test, so a byte between the test and the WFI still wakes us.
      stm32f7::cpu::sleep_until([this] { return uart_.receive_pending(); });
    } else if (!files_.wait_for_bytes()) {
      mps2::semihosting::exit(true);
    }
  }

  LinkUart& uart() { return uart_; }

 private:
  // "semihosting-link TO_HOST FROM_HOST": opens the two files; any other
  // command line is not for this link. Named files that cannot be opened are
  // a host that asked for the link and cannot have it: exit with status 1.
  bool open_semihosting_link() {
    std::array<char, kCommandLineCapacity> line{};  // needed only here: on the stack
    const std::int32_t length = mps2::semihosting::command_line(line);
    if (length <= 0 || static_cast<std::size_t>(length) >= line.size()) return false;
    std::array<std::string_view, 3> words{};
    std::size_t count = 0;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= static_cast<std::size_t>(length); ++i) {
      if (line[i] != ' ' && line[i] != '\0') continue;
      line[i] = '\0';  // each word NUL-terminated in place, as SYS_OPEN wants its path
      if (i > start && count == words.size()) return false;
      if (i > start) words[count++] = std::string_view(&line[start], i - start);
      start = i + 1;
    }
    if (count != words.size() || words[0] != kSemihostingLinkWord) return false;
    if (!files_.open(words[1], words[2])) mps2::semihosting::exit(false);
    on_files_ = true;
    return true;
  }

  bool on_files_ = false;
  LinkUart uart_;
  LinkFiles files_;
};
static_assert(hal::ReportsTransmitRoom<LockstepLink>);

}  // namespace hmcl::boards::qemu_mps2_an500
