// The Application's loop in lockstep (firmware/application.hpp; the QEMU
// board, application_config.hpp): every SensorSample received is one
// period, answered at once by its ValveCommand.
#pragma once

#include "firmware/application.hpp"

namespace hmcl::firmware {

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline bool Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::poll_lockstep() {
  const std::uint32_t periods_before = counters_.samples_received;
  handle_received_bytes();
  // Answers (and the Hello at boot) go out now: the host waits for them
  // before it sends anything else.
  if (frames_.reliable_frames_pending()) (void)send(OutgoingFrames::PeriodFrames{});
  return counters_.samples_received != periods_before;
}

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
inline void Application<Adc, Valves, Tick, Link, Dog, Cycles, Ctl>::handle_sensor_sample(const telemetry::SensorSample& frame, std::uint32_t sequence) {
  const std::uint32_t step_start = hw_.cycles.now();
  io::SensorSample sample{};
  sample.counts = frame.counts;
  sample.valid_mask = frame.channel_valid_mask;
  ++counters_.samples_received;
  const StepOutcome outcome = step(sample);
  spend_step_load();
  const std::uint32_t step_cycles = hw_.cycles.now() - step_start;
  // Flagged before the period's frame, so that frame says this step was late.
  const bool late = config_.step_deadline_cycles != 0 && step_cycles > config_.step_deadline_cycles;
  if (late) note_overrun();
  send_period_frames(sample, outcome, step_cycles, &sequence);
  after_period();
  ++counters_.iterations;
  if (!late) hw_.watchdog.feed();
  watch_overruns(late);
}

}  // namespace hmcl::firmware
