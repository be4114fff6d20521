// The commands the controller takes (apply_command) and its answers. The
// serial link carries both as one byte each in Command and CommandAck
// (docs/formats.md), so telemetry re-exports them.
#pragma once

#include <cstdint>

namespace hmcl::control {

enum class CommandCode : std::uint8_t {
  start = 1,
  stop = 2,
  set_heart_rate_bpm = 3,
  set_v_ref_max_ml = 4,
  set_v_ref_min_ml = 5,
  set_p1_ref_mmhg = 6,
  clear_faults = 7,
  ping = 8,
  calibrate = 9,  // the transducer calibration (docs/control.md §9); stop aborts it
  save_config = 10,  // the configuration in effect to the flash slot the next boot reads (the board's, not the core's)
  set_ao_cushion_mmhg = 11,  // the AO cushion's gas to this pressure at its stated liquid (docs/control.md §10)
  set_la_cushion_mmhg = 12,  // the LA cushion's, the same
  // The emulated board's test hook (docs/safety.md, "Fault matrix"): this many
  // more instructions in every control step, inside its timed window; 0 ends
  // it. A board without the hook (the STM32's, the core) answers unknown_command.
  test_step_load = 13,
};

enum class CommandResult : std::uint8_t {
  ok = 0,
  rejected_out_of_range = 1,
  rejected_while_faulted = 2,
  unknown_command = 3,
  rejected_while_running = 4,      // calibrate while a run is on: stop first
  rejected_while_calibrating = 5,  // start or calibrate while a calibration is on
  rejected_no_storage = 6,         // save_config on a board without a configuration slot
  write_failed = 7,                // save_config: the slot did not verify (the previous one stays)
  rejected_cause_persists = 8,     // clear_faults: a cause is still present; the ack's value is the fault bits still latched
  rejected_no_configuration = 9,   // start or calibrate on the board's built-in default: upload or save a configuration first
  rejected_not_at_rest = 10,       // save_config while a cushion reads more than 5 mmHg above atmospheric
};

[[nodiscard]] constexpr const char* to_string(CommandCode command) noexcept {
  switch (command) {
    case CommandCode::start: return "start";
    case CommandCode::stop: return "stop";
    case CommandCode::set_heart_rate_bpm: return "set_heart_rate_bpm";
    case CommandCode::set_v_ref_max_ml: return "set_v_ref_max_ml";
    case CommandCode::set_v_ref_min_ml: return "set_v_ref_min_ml";
    case CommandCode::set_p1_ref_mmhg: return "set_p1_ref_mmhg";
    case CommandCode::clear_faults: return "clear_faults";
    case CommandCode::ping: return "ping";
    case CommandCode::calibrate: return "calibrate";
    case CommandCode::save_config: return "save_config";
    case CommandCode::set_ao_cushion_mmhg: return "set_ao_cushion_mmhg";
    case CommandCode::set_la_cushion_mmhg: return "set_la_cushion_mmhg";
    case CommandCode::test_step_load: return "test_step_load";
  }
  return "unknown command";
}

[[nodiscard]] constexpr const char* to_string(CommandResult result) noexcept {
  switch (result) {
    case CommandResult::ok: return "ok";
    case CommandResult::rejected_out_of_range: return "rejected_out_of_range";
    case CommandResult::rejected_while_faulted: return "rejected_while_faulted";
    case CommandResult::unknown_command: return "unknown_command";
    case CommandResult::rejected_while_running: return "rejected_while_running";
    case CommandResult::rejected_while_calibrating: return "rejected_while_calibrating";
    case CommandResult::rejected_no_storage: return "rejected_no_storage";
    case CommandResult::write_failed: return "write_failed";
    case CommandResult::rejected_cause_persists: return "rejected_cause_persists";
    case CommandResult::rejected_no_configuration: return "rejected_no_configuration";
    case CommandResult::rejected_not_at_rest: return "rejected_not_at_rest";
  }
  return "unknown command result";
}

}  // namespace hmcl::control
