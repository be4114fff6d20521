// The emulated board: an MPS2 with the AN500 FPGA image (Cortex-M7) under
// QEMU (`qemu-system-arm -M mps2-an500`), running the same application and
// core as the STM32F746G-DISCO for firmware-in-the-loop co-simulation.
// There are no sensors and no valves: the host's plant is the bench. The
// sensor samples arrive over the serial link as SensorSample frames (one
// frame = one control period) and the valve codes leave in the ValveCommand
// that answers it (docs/formats.md, "Lockstep"). The link is one of two,
// chosen at boot (peripherals.hpp, LockstepLink): two host FIFOs read and
// written by semihosting, whole frames at a time, when QEMU's semihosting
// command line names them (what hmcl-sim does by default), else CMSDK UART 0,
// which QEMU connects to its first -serial character device. SysTick counts
// the step's instructions (mps2/systick.hpp); semihosting also gives the
// exit status (the unit-test image, and the fault path).
//
// Everything a configuration blob must agree with is the STM32 board's, so
// that one blob (the pv scenario's, the STM32 board's built-in default)
// runs on both and a host can upload the same blob to either.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/config/board_constraints.hpp"
#include "hmcl/hal/bench_channels.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/mps2/memory_map.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::boards::qemu_mps2_an500 {

namespace reference_board = boards::stm32f746g_disco;

inline constexpr std::string_view kName = "QEMU MPS2-AN500";
inline constexpr telemetry::BoardId kBoardId = telemetry::BoardId::qemu_mps2_an500;

// The control period is the host's: it sends one SensorSample per period of
// its plant. The configuration's period must still be the reference board's
// (the core integrates its model over it), and so must the code ranges.
inline constexpr float kControlPeriodS = reference_board::kControlPeriodS;
// No Telemetry frames in lockstep: every ValveCommand answers one
// SensorSample and nothing else is sent unasked, so the stream (and the
// link log) is strictly request and reply, the same as a host run's log.
// What Telemetry would carry is in the ValveCommands and the host's mirror.
inline constexpr std::uint32_t kTelemetryDivider = 0;
inline constexpr io::SensorCalibration<float> kDefaultCalibration = reference_board::kDefaultCalibration;
// A step is late past the reference board's period in its core cycles,
// counting one cycle per instruction (SysTick counts instructions here):
// 216 000. The M7 issues up to two instructions a cycle and waits on flash
// and memory too, so this is the period a step of that many instructions
// would roughly take there, not an exact bound (docs/safety.md).
inline constexpr std::uint32_t kStepDeadlineInstructions =
    static_cast<std::uint32_t>(reference_board::kClockTree.sysclk_hz() / reference_board::kControlTickHz);
static_assert(kStepDeadlineInstructions == 216'000);
inline constexpr config::BoardConstraints kConfigConstraints = reference_board::kConfigConstraints;
// The plant's actuator model reads the codes as the reference board's valve
// drivers would: all seven normally closed, so the safe state energises the vents.
inline constexpr hal::ValveCodes kSafeValveCodes = reference_board::kSafeValveCodes;

// ---------------------------------------------------------------- serial link
// QEMU's UART has no baud timing, so the divider only has to be legal (>= 16);
// 921 600 baud is what the reference board's link runs at, and what a real
// board in lockstep would need (a ValveCommand per period, 600 kbit/s).
inline constexpr std::uint32_t kLinkBaud = reference_board::kVcpBaud;
// RX: a SensorSample or a ConfigChunk at a time in lockstep; 512 B leaves
// room for a host that sends a command right behind a sample. TX: one
// period's batch (Application::kMaxBatchSize, 261 B) plus one more in flight.
inline constexpr std::size_t kLinkRxCapacity = 512;
inline constexpr std::size_t kLinkTxCapacity = 1024;

// The semihosting link: QEMU's semihosting command line (`-semihosting-config
// enable=on,target=native,arg=semihosting-link,arg=TO_HOST,arg=FROM_HOST`)
// is this word and the two FIFOs, the one the target writes first. Any
// other command line (none, or a test image's) leaves the link on UART 0.
inline constexpr std::string_view kSemihostingLinkWord = "semihosting-link";
inline constexpr std::size_t kCommandLineCapacity = 512;  // the word and two paths

// UART 0's interrupts (mps2/memory_map.hpp): priorities 0 = most urgent.
inline constexpr std::uint8_t kPriorityUartRx = 1;
inline constexpr std::uint8_t kPriorityUartTx = 2;

}  // namespace hmcl::boards::qemu_mps2_an500
