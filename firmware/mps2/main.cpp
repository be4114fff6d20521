// Firmware entry on the emulated MPS2-AN500: the same application and
// control step as the STM32 board's main.cpp (Application, CoreController
// <float>, the configuration blob), in lockstep with a host plant. Samples
// come over the link (the host's FIFOs or UART 0, whichever QEMU was started
// with: board::LockstepLink), one SensorSample frame per period; the ValveCommand
// answering each carries its sequence number and the step's instruction
// count (SysTick under QEMU -icount, mps2/systick.hpp). The board boots on
// the built-in default configuration (the pv scenario's, shared with the
// STM32 board); a host normally uploads the one it wants before `start`.
#include <cstdint>
#include <span>

#include "firmware/application.hpp"
#include "firmware/boot_configuration.hpp"
#include "firmware/core_controller.hpp"
#include "hmcl/boards/qemu_mps2_an500/board.hpp"
#include "hmcl/boards/qemu_mps2_an500/peripherals.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"

namespace {

namespace board = hmcl::boards::qemu_mps2_an500;
namespace fw = hmcl::firmware;

using Controller = fw::CoreController<float>;
using App = fw::Application<board::NoPressureAdc, board::LinkedValves, board::NoControlTick, board::LockstepLink,
                            board::NoWatchdog, board::InstructionCounter, Controller>;
static_assert(2 * App::kMaxBatchSize <= board::kLinkTxCapacity, "a period's frames, and one more batch in flight");

board::NoPressureAdc g_no_adc;
board::LinkedValves g_valves;
board::NoControlTick g_no_tick;
board::LockstepLink g_link;
board::NoWatchdog g_no_watchdog;
board::InstructionCounter g_instructions;

// The test hook's load (test_step_load): two instructions an iteration
// (subs, bne), counted by SysTick like the step's own.
void spend_instructions(void*, std::uint32_t instructions) {
  std::uint32_t iterations = instructions / 2u;
  if (iterations == 0) return;
  asm volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(iterations) : : "cc");
}

constexpr fw::ApplicationConfig application_config() {
  fw::ApplicationConfig config{};
  config.control_period_s = board::kControlPeriodS;
  config.telemetry_divider = board::kTelemetryDivider;
  config.calibration = board::kDefaultCalibration;
  config.board_id = board::kBoardId;
  config.firmware_version =
      hmcl::telemetry::make_firmware_version(HMCL_VERSION_MAJOR, HMCL_VERSION_MINOR, HMCL_VERSION_PATCH);
  config.board_constraints = board::kConfigConstraints;
  config.lockstep = true;
  config.step_deadline_cycles = board::kStepDeadlineInstructions;
  config.step_load = {spend_instructions, nullptr};
  return config;
}

App g_app{App::Hardware{g_no_adc, g_valves, g_no_tick, g_link, g_no_watchdog, g_instructions}, Controller::Config{},
          application_config()};

}  // namespace

extern "C" void UART0_RX_IRQHandler() { g_link.uart().on_receive_interrupt(); }
extern "C" void UART0_TX_IRQHandler() { g_link.uart().on_transmit_interrupt(); }
extern "C" void UART_OVERRUN_IRQHandler() { g_link.uart().on_overrun_interrupt(); }

int main() {
  board::InstructionCounter::start();
  g_link.start();
  // No flash slots on this board: the built-in default, flagged config_fallback
  // until the host uploads a configuration.
  (void)fw::load_boot_configuration(g_app, {}, {}, hmcl::boards::stm32f746g_disco::kDefaultConfigBlob,
                                    board::kConfigConstraints);
  g_app.begin();
  for (;;) {
    // Wait (under QEMU: no host CPU spent) until the host's next bytes.
    if (!g_app.poll()) g_link.wait_for_bytes();
  }
}
