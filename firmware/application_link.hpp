// The Application's side of the link (firmware/application.hpp, step 5):
// received bytes decoded under flow control, and each Command and
// ConfigChunk answered — the controller's commands through apply_command,
// the board's own (save_config, test_step_load) here.
#pragma once

#include "firmware/application.hpp"

namespace hmcl::firmware {

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline telemetry::CommandAck Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::take_step_load(float instructions) {
  telemetry::CommandAck ack{};
  ack.command = telemetry::CommandCode::test_step_load;
  if (config_.step_load.spend == nullptr) {
    ack.result = telemetry::CommandResult::unknown_command;
    return ack;
  }
  // A whole number of instructions (below 2^24, a float's integers are exact).
  const bool whole = instructions >= 0.0f && instructions <= kMaxStepLoadInstructions &&  // (false for NaN)
                     static_cast<float>(static_cast<std::uint32_t>(instructions)) == instructions;
  if (whole) {
    step_load_instructions_ = static_cast<std::uint32_t>(instructions);
  } else {
    ack.result = telemetry::CommandResult::rejected_out_of_range;
  }
  ack.value = static_cast<float>(step_load_instructions_);
  return ack;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline bool Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::can_take_a_frame() const {
  if (frames_.command_ack_queue_full() || frames_.config_ack_pending()) return false;
  if constexpr (hal::ReportsTransmitRoom<Link>) {
    if (config_.lockstep && hw_.link.transmit_room() < kMaxBatchSize) return false;
  }
  return true;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline void Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::handle_received_bytes() {
  std::size_t budget = kMaxReceiveBytesPerTick;
  while (budget > 0) {
    if (received_next_ == received_end_) {
      received_next_ = 0;
      received_end_ = hw_.link.receive(std::span<std::uint8_t>{received_}.first(std::min(budget, received_.size())));
      if (received_end_ == 0) break;
    }
    for (; received_next_ < received_end_ && budget > 0; ++received_next_, --budget) {
      if (received_[received_next_] == telemetry::kFrameDelimiter && !can_take_a_frame()) {
        counters_.receive_overruns = hw_.link.receive_overruns();
        return;
      }
      const telemetry::StreamEvent event = decoder_.push(received_[received_next_]);
      if (!event.has_message()) continue;
      const telemetry::Message& message = decoder_.message();
      if (const auto* command = message.template get_if<telemetry::Command>()) {
        handle_command(*command);
      } else if (const auto* config_chunk = message.template get_if<telemetry::ConfigChunk>()) {
        handle_config_chunk(*config_chunk);
      } else if (const auto* sensor_frame = message.template get_if<telemetry::SensorSample>();
                 sensor_frame != nullptr && config_.lockstep) {
        handle_sensor_sample(*sensor_frame, message.sequence);
      } else {
        ++counters_.unexpected_messages;
      }
      // In lockstep a reply goes out now: the host may be waiting for it.
      if (config_.lockstep && frames_.reliable_frames_pending()) (void)send(OutgoingFrames::PeriodFrames{});
    }
  }
  counters_.receive_overruns = hw_.link.receive_overruns();
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline void Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::handle_command(const telemetry::Command& command) {
  ++counters_.commands_received;
  telemetry::CommandAck ack{};
  ack.command = command.command;
  if (locked_in_safe_state()) {
    // Nothing reaches a controller without a configuration.
    const bool harmless = command.command == telemetry::CommandCode::stop ||
                          command.command == telemetry::CommandCode::ping;
    ack.result = harmless ? telemetry::CommandResult::ok : telemetry::CommandResult::rejected_while_faulted;
    ack.value = command.command == telemetry::CommandCode::ping ? command.value : 0.0f;
  } else if (command.command == telemetry::CommandCode::save_config) {
    ack.result = save_configuration();
    ack.value = float(counters_.configs_persisted);
  } else if (command.command == telemetry::CommandCode::test_step_load) {
    ack = take_step_load(command.value);
  } else if ((command.command == telemetry::CommandCode::start ||
              command.command == telemetry::CommandCode::calibrate) && on_built_in_default()) {
    ack.result = telemetry::CommandResult::rejected_no_configuration;
  } else {
    const auto reply = Ctl::apply_command(state_, controller_config_, command.command, command.value);
    ack.result = reply.result;
    ack.value = reply.value_in_effect;
  }
  if (frames_.queue_command_ack(ack)) ++counters_.acks_dropped;
  // A ping's ack is followed by the link's counters: how a host that paces
  // itself (lockstep: no Telemetry) reads them.
  if (command.command == telemetry::CommandCode::ping) frames_.queue_link_status();
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline void Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::handle_config_chunk(const telemetry::ConfigChunk& chunk) {
  ++counters_.config_chunks_received;
  const UploadGate gate = locked_in_safe_state() ? UploadGate::locked_in_safe_state
                          : Ctl::running(state_) ? UploadGate::running
                                                 : UploadGate::open;
  telemetry::ConfigAck ack = upload_.take(chunk, gate, config_.board_constraints, controller_config_,
                                          [this](const auto& decoded, std::uint16_t crc) { apply(decoded, crc); });
  if (ack.result == telemetry::ConfigResult::rejected_invalid_blob) ++counters_.configs_rejected;
  ack.config_crc = config_.config_crc;
  if (frames_.queue_config_ack(ack)) ++counters_.config_acks_dropped;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline void Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::apply(const typename Ctl::Config& decoded, std::uint16_t crc) {
  const auto status_bits = config_.config_status_bits & ~telemetry::status_bits::kConfigFallback;
  use_configuration(decoded, crc, static_cast<std::uint16_t>(status_bits));
  Ctl::reconfigure(state_, controller_config_);  // faults stay latched until clear_faults
  ++counters_.configs_applied;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
telemetry::CommandResult Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::save_configuration() {
  if constexpr (kAcceptsConfigUploads) {
    if (Ctl::running(state_)) {
      if constexpr (Calibrates<Ctl>) {
        if (Ctl::calibration_active(state_)) return telemetry::CommandResult::rejected_while_calibrating;
      }
      return telemetry::CommandResult::rejected_while_running;
    }
    if (persistence_.store == nullptr) return telemetry::CommandResult::rejected_no_storage;
    if (last_fault_code_ != telemetry::kFaultCodeNone) return telemetry::CommandResult::rejected_while_faulted;
    if (!Ctl::cushions_vented(state_)) return telemetry::CommandResult::rejected_not_at_rest;
    (void)upload_.crc_of(controller_config_);  // leaves the blob staged
    if (persistence_.store(persistence_.context, upload_.staged_blob())) {
      ++counters_.configs_persisted;
      // In flash now: the next boot reads it, and this one may run on it.
      config_.config_status_bits =
          static_cast<std::uint16_t>(config_.config_status_bits & ~telemetry::status_bits::kConfigFallback);
      return telemetry::CommandResult::ok;
    }
    ++counters_.config_persist_failures;
    return telemetry::CommandResult::write_failed;
  } else {
    return telemetry::CommandResult::rejected_no_storage;
  }
}

}  // namespace hmcl::firmware
