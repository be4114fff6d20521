// What the Application (firmware/application.hpp) is given and what it
// counts: its configuration, the test hook, the fault codes of a locked
// board, and its counters.
//
// Lockstep (ApplicationConfig::lockstep, the QEMU board): the host paces the
// loop instead of a tick. Every SensorSample frame received is one control
// period with that sample (steps 2-4 above); the ValveCommand answering it
// carries the SensorSample's sequence number, so the host can pair them, and
// every status word has the lockstep bit. Frames that answer a command or a
// chunk go out at once rather than with the next period's batch, since no
// period comes until the host sends the next sample. There is no tick, so
// no missed-tick accounting, and the watchdog is fed once per period; a step
// is late when its cycle count passes ApplicationConfig::step_deadline_cycles
// (the emulated board's: the reference board's period), and late steps
// count, flag and latch as the tick loop's overruns do.
//
// Test hook (ApplicationConfig::step_load, the emulated board only): the
// test_step_load command makes every step that many instructions longer,
// inside its timed window, so a late step can be produced on the target
// (docs/safety.md). Without the hook the command is unknown_command.
#pragma once

#include <cstdint>

#include "firmware/lockout_fault_codes.hpp"
#include "hmcl/config/board_constraints.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::firmware {

// The emulated board's test hook (see above): spends `instructions` more.
struct StepLoad {
  void (*spend)(void* context, std::uint32_t instructions) = nullptr;
  void* context = nullptr;
};

// The largest test_step_load a board takes (instructions per step).
inline constexpr float kMaxStepLoadInstructions = 1.0e6f;

struct ApplicationConfig {
  float control_period_s = 1.0e-3f;
  std::uint32_t telemetry_divider = 100;  // one Telemetry frame every N ticks; 0: none
  io::SensorCalibration<float> calibration{};  // for the gauge pressures in Telemetry
  telemetry::BoardId board_id = telemetry::BoardId::unknown;
  std::uint32_t firmware_version = 0;
  std::uint16_t config_crc = 0;          // of the configuration in effect (Hello, ConfigAck)
  std::uint16_t config_status_bits = 0;  // e.g. status_bits::kConfigFallback, sent in every status word
  config::BoardConstraints board_constraints{};  // what an uploaded configuration must agree with
  bool lockstep = false;  // samples arrive as SensorSample frames, one per period (see above)
  std::uint32_t step_deadline_cycles = 0;  // lockstep: a step past this many cycles is late; 0: never
  StepLoad step_load{};                    // the test hook; none on a real board
};

struct ApplicationCounters {
  std::uint32_t iterations = 0;
  std::uint32_t overruns = 0;        // a tick arrived before the iteration finished (lockstep: a step past its deadline)
  std::uint32_t missed_ticks = 0;    // ticks that passed with no iteration at all
  std::uint32_t stale_samples = 0;   // no new scan since the previous tick
  std::uint32_t batches_sent = 0;
  std::uint32_t frames_dropped = 0;  // ValveCommand/Telemetry frames lost to a busy link (the two below)
  std::uint32_t valve_commands_dropped = 0;
  std::uint32_t telemetry_dropped = 0;
  std::uint32_t acks_dropped = 0;    // acks lost because the ack queue was full
  std::uint32_t commands_received = 0;
  std::uint32_t unexpected_messages = 0;  // intact frames of a type the target does not take
  std::uint32_t receive_overruns = 0;     // as reported by the link
  std::uint32_t step_cycles_last = 0;
  std::uint32_t step_cycles_max = 0;
  std::uint32_t config_chunks_received = 0;
  std::uint32_t configs_applied = 0;
  std::uint32_t configs_rejected = 0;      // complete blobs refused (invalid or not for this board)
  std::uint32_t config_acks_dropped = 0;   // a ConfigAck replaced before it was sent
  std::uint32_t configs_persisted = 0;     // save_config commands that wrote a flash slot
  std::uint32_t config_persist_failures = 0;  // ... whose write failed (the previous slot stays in effect at boot)
  std::uint32_t samples_received = 0;      // lockstep: SensorSample frames, i.e. periods run
};

}  // namespace hmcl::firmware
