// Faults and unexpected interrupts on the emulated board. There are no
// valves to make safe and nothing survives a reset under QEMU, so instead of
// recording and resetting (the STM32 board's firmware/fault_handlers.cpp)
// the handler reports and stops the emulation:
//   1. masks interrupts and moves to the fault stack (the main stack may be
//      what overflowed), keeping the stacked frame;
//   2. sends a FaultRecord frame (kind, stacked PC/LR/xPSR, CFSR, HFSR,
//      MMFAR, BFAR) on the link (the semihosting FIFO if that is the one
//      open, else UART 0 with polled writes), after a delimiter so a host
//      decoder in the middle of a frame is back in step;
//   3. exits QEMU through semihosting with status 1.
// A lockstep host thus sees a FaultRecord, then the link closing, and says
// both; a unit-test run fails with status 1.
#include <array>
#include <cstdint>
#include <span>

#include "firmware/fault_entry.hpp"
#include "hmcl/boards/qemu_mps2_an500/peripherals.hpp"
#include "hmcl/mps2/semihosting.hpp"
#include "hmcl/stm32f7/scb.hpp"
#include "hmcl/telemetry/frames.hpp"

extern "C" [[noreturn]] void hmcl_fault_entry(const std::uint32_t* frame, std::uint32_t kind) {
  using namespace hmcl;
  using stm32f7::Scb;
  telemetry::FaultRecord record{};
  record.fault_kind = static_cast<telemetry::FaultKind>(kind);
  record.cfsr = Scb::CFSR::read();
  record.hfsr = Scb::HFSR::read();
  record.mmfar = (record.cfsr & stm32f7::scb_cfsr::mmfar_valid) ? Scb::MMFAR::read() : 0;
  record.bfar = (record.cfsr & stm32f7::scb_cfsr::bfar_valid) ? Scb::BFAR::read() : 0;
  if (firmware::fault_frame::readable(frame, record.cfsr)) {
    record.lr = frame[firmware::fault_frame::kLr];
    record.pc = frame[firmware::fault_frame::kPc];
    record.psr = frame[firmware::fault_frame::kPsr];
  }
  std::array<std::uint8_t, telemetry::kFrameSizeOf<telemetry::FaultRecord>> wire{};
  const auto encoded = telemetry::encode(record, 0, wire);
  const std::uint8_t delimiter = telemetry::kFrameDelimiter;
  boards::qemu_mps2_an500::write_fault_report(std::span<const std::uint8_t>{&delimiter, 1});
  boards::qemu_mps2_an500::write_fault_report(std::span<const std::uint8_t>{wire}.first(encoded.size));
  mps2::semihosting::exit(false);
}

HMCL_DEFINE_FAULT_STUBS();
