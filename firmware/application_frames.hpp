// The frames a period of the Application reports (firmware/application.hpp,
// step 4): its ValveCommand and, every telemetry_divider periods, its
// Telemetry and LinkStatus, the status word they carry, and the batch that
// takes them to the link with the reliable frames waiting.
#pragma once

#include "firmware/application.hpp"

namespace hmcl::firmware {

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
void Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::send_period_frames(const io::SensorSample& sample, const StepOutcome& outcome,
                                            std::uint32_t step_cycles, const std::uint32_t* echoed_sequence) {
  counters_.step_cycles_last = step_cycles;
  counters_.step_cycles_max = std::max(counters_.step_cycles_max, step_cycles);
  telemetry_.note_step_cycles(step_cycles);

  telemetry::ValveCommand valve_frame{};
  const ControllerOutputs& outputs = outcome.outputs;
  valve_frame.dac_codes = outcome.written;
  // The conductances describe the codes sent: the controller's whenever the
  // valves got its codes (always while it drives; in the safe state when
  // its safe codes are the board's, as the core's are), otherwise unknown (0).
  if (valve_frame.dac_codes == outputs.dac_codes) {
    for (std::size_t v = 0; v < layout::kGasValveCount; ++v) {
      valve_frame.conductance[v] = static_cast<float>(outputs.conductances[static_cast<int>(v)]);
    }
  }
  valve_frame.status = status_word(outputs.status, outcome.drive);
  valve_frame.fault_code = outputs.fault_code;
  valve_frame.step_cycles = step_cycles;

  OutgoingFrames::PeriodFrames period{};
  period.valve_command = &valve_frame;
  if (echoed_sequence != nullptr) {
    period.echoes_sample = true;
    period.sample_sequence = *echoed_sequence;
  }
  const bool telemetry_due = telemetry_.period_due(config_.telemetry_divider);
  const telemetry::Telemetry telemetry_frame =
      telemetry_due ? telemetry_message(sample, valve_frame.status) : telemetry::Telemetry{};
  if (telemetry_due) period.telemetry = &telemetry_frame;
  if (telemetry_due) frames_.queue_link_status();  // the link's counters go with every Telemetry
  if (send(period) && telemetry_due) telemetry_.frame_sent();
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline std::uint16_t Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::status_word(std::uint16_t controller_status, bool drive) const {
  std::uint16_t status = static_cast<std::uint16_t>(controller_status | sticky_status_ | config_.config_status_bits);
  if (config_.lockstep) status |= telemetry::status_bits::kLockstep;
  // A calibration drives the valves too, but is not a run.
  const bool calibrating = (controller_status & telemetry::status_bits::kCalibrating) != 0;
  status = static_cast<std::uint16_t>(status & ~telemetry::status_bits::kRunning);
  if (drive && !calibrating) status |= telemetry::status_bits::kRunning;
  if (!drive) status |= telemetry::status_bits::kSafeState;
  return status;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline telemetry::Telemetry Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::telemetry_message(const io::SensorSample& sample, std::uint16_t status) const {
  const float time_s = static_cast<float>(counters_.iterations) * config_.control_period_s;
  telemetry::Telemetry message = telemetry_.message(sample, config_.calibration, time_s, status);
  if constexpr (FillsTelemetry<Ctl>) {
    if (!locked_in_safe_state()) Ctl::fill_telemetry(state_, controller_config_, message);
  }
  message.fault_code = last_fault_code_;
  return message;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline bool Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::send(const OutgoingFrames::PeriodFrames& period) {
  const auto result = frames_.send(hw_.link, period, [this] { return hello_message(); },
                                   [this] { return link_status_message(); });
  if (result.sent) {
    ++counters_.batches_sent;
    sticky_status_ = static_cast<std::uint16_t>(sticky_status_ & ~telemetry::status_bits::kOverrun);
  }
  counters_.valve_commands_dropped += result.valve_commands_dropped;
  counters_.telemetry_dropped += result.telemetry_dropped;
  counters_.frames_dropped += result.valve_commands_dropped + result.telemetry_dropped;
  return result.sent;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline telemetry::LinkStatus Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::link_status_message() const {
  telemetry::LinkStatus status{};
  status.valve_commands_dropped = counters_.valve_commands_dropped;
  status.telemetry_dropped = counters_.telemetry_dropped;
  status.command_acks_dropped = counters_.acks_dropped;
  status.config_acks_dropped = counters_.config_acks_dropped;
  status.receive_bytes_lost = hw_.link.receive_overruns();
  status.frames_received = decoder_.counters().good_frames;
  status.frame_errors = decoder_.counters().total_errors();
  status.commands_received = counters_.commands_received;
  status.samples_received = counters_.samples_received;
  status.config_chunks_received = counters_.config_chunks_received;
  return status;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline telemetry::Hello Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::hello_message() const {
  telemetry::Hello hello{};
  hello.firmware_version = config_.firmware_version;
  hello.config_crc = config_.config_crc;
  hello.board_id = config_.board_id;
  return hello;
}

}  // namespace hmcl::firmware
