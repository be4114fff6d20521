// Shared pieces of the firmware host tests: a scriptable controller double,
// the application on the host fakes, and frame helpers.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "firmware/application.hpp"
#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/hal/host/fake_control_tick.hpp"
#include "hmcl/hal/host/fake_cycle_counter.hpp"
#include "hmcl/hal/host/fake_pressure_adc.hpp"
#include "hmcl/hal/host/fake_serial_link.hpp"
#include "hmcl/hal/host/fake_valve_driver.hpp"
#include "hmcl/hal/host/fake_watchdog.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::firmware::testing {

// What the controller double does, set by the test while the loop runs.
struct ControllerScript {
  hal::ValveCodes codes{100, 200, 300, 400, 500, 600, 700};
  hal::host::FakeControlTick* tick_to_fire_during_step = nullptr;  // simulates a step that overruns
  bool reject_start = false;
  std::uint16_t fault_code = telemetry::kFaultCodeNone;
  std::uint8_t held_vents = 0;  // what the controller's safe state holds shut (bit v: valve v)
  int steps = 0;
  io::SensorSample last_sample{};
  std::vector<telemetry::CommandCode> commands;
};

struct ScriptedController {
  struct State {
    int resets = 0;
    bool running = false;
    std::uint16_t latched = telemetry::kFaultCodeNone;  // by the application (latch_fault), until clear_faults
  };
  struct Config {
    ControllerScript* script;
  };

  static void reset(State& state, const Config&) {
    ++state.resets;
    state.running = false;
  }
  static bool running(const State& state) { return state.running; }

  struct Outputs {
    std::array<std::uint16_t, layout::kGasValveCount> dac_codes{};
    std::array<float, layout::kGasValveCount> conductances{};
    std::uint16_t status = 0;
    std::uint16_t fault_code = telemetry::kFaultCodeNone;
    std::uint8_t held_vents = 0;
  };
  struct Reply {
    telemetry::CommandResult result = telemetry::CommandResult::ok;
    float value_in_effect = 0.0f;
  };

  static Outputs step(State& state, const Config& config, const io::SensorSample& sample) {
    ControllerScript& script = *config.script;
    if ((script.fault_code | state.latched) != telemetry::kFaultCodeNone) state.running = false;  // a fault ends the run
    ++script.steps;
    script.last_sample = sample;
    if (script.tick_to_fire_during_step != nullptr) script.tick_to_fire_during_step->fire();
    Outputs outputs{};
    outputs.dac_codes = script.codes;
    outputs.conductances.fill(1.0e-8f);
    outputs.fault_code = static_cast<std::uint16_t>(script.fault_code | state.latched);
    outputs.held_vents = script.held_vents;
    return outputs;
  }
  static void latch_fault(State& state, std::uint16_t fault_bits) {
    state.latched = static_cast<std::uint16_t>(state.latched | fault_bits);
  }

  static Reply apply_command(State& state, const Config& config, telemetry::CommandCode code, float value) {
    config.script->commands.push_back(code);
    if (code == telemetry::CommandCode::start && config.script->reject_start)
      return {telemetry::CommandResult::rejected_while_faulted, 0.0f};
    if (code == telemetry::CommandCode::start) state.running = true;
    if (code == telemetry::CommandCode::stop) state.running = false;
    if (code == telemetry::CommandCode::clear_faults) state.latched = telemetry::kFaultCodeNone;
    return {telemetry::CommandResult::ok, value};
  }
};
static_assert(Controller<ScriptedController> && HoldsVents<ScriptedController>);
static_assert(LatchesFaults<ScriptedController>);


inline std::vector<std::uint8_t> command_frame(telemetry::CommandCode code, float value = 0.0f,
                                               std::uint32_t sequence = 1) {
  std::array<std::uint8_t, telemetry::kMaxFrameSize> buffer{};
  telemetry::Command command{};
  command.command = code;
  command.value = value;
  const auto result = telemetry::encode(command, sequence, buffer);
  return {buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(result.size)};
}

// A lockstep SensorSample frame, all channels valid.
inline std::vector<std::uint8_t> sample_frame(std::uint32_t sequence) {
  std::array<std::uint8_t, telemetry::kMaxFrameSize> buffer{};
  telemetry::SensorSample sample{};
  sample.counts = {1000, 1100, 1200, 1300, 1400, 1500, 1600};
  sample.channel_valid_mask = 0x7F;
  const auto result = telemetry::encode(sample, sequence, buffer);
  return {buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(result.size)};
}

// Splits everything the target sent into frames and decodes each one.
inline std::vector<telemetry::Message> decode_all(const std::vector<std::vector<std::uint8_t>>& batches,
                                                  int* errors = nullptr) {
  std::vector<telemetry::Message> messages;
  telemetry::StreamDecoder decoder;
  for (const auto& batch : batches) {
    for (std::uint8_t byte : batch) {
      const auto event = decoder.push(byte);
      if (event.has_message()) messages.push_back(decoder.message());
      if (event.is_error() && errors != nullptr) ++*errors;
    }
  }
  return messages;
}

template <telemetry::WireMessage M>
std::vector<M> messages_of(const std::vector<telemetry::Message>& messages) {
  std::vector<M> found;
  for (const auto& message : messages) {
    if (const M* payload = message.get_if<M>()) found.push_back(*payload);
  }
  return found;
}

// The host fakes, wired into an application for controller Ctl the way
// main.cpp wires the board's drivers.
template <Controller Ctl>
struct Fakes {
  using App = Application<hal::host::FakePressureAdc, hal::host::FakeValveDriver, hal::host::FakeControlTick,
                          hal::host::FakeSerialLink, hal::host::FakeWatchdog, hal::host::FakeCycleCounter, Ctl>;

  hal::host::FakePressureAdc adc;
  hal::host::FakeValveDriver valves{boards::stm32f746g_disco::kSafeValveCodes};
  hal::host::FakeControlTick tick;
  hal::host::FakeSerialLink link;
  hal::host::FakeWatchdog watchdog;
  hal::host::FakeCycleCounter cycles{1234};

  typename App::Hardware hardware() { return {adc, valves, tick, link, watchdog, cycles}; }
};

inline ApplicationConfig rig_config(std::uint32_t telemetry_divider) {
  ApplicationConfig c{};
  c.control_period_s = boards::stm32f746g_disco::kControlPeriodS;
  c.telemetry_divider = telemetry_divider;
  c.calibration = boards::stm32f746g_disco::kDefaultCalibration;
  c.board_id = boards::stm32f746g_disco::kBoardId;
  c.firmware_version = telemetry::make_firmware_version(0, 1, 0);
  return c;
}

using HostApplication = Fakes<ScriptedController>::App;

// The application with the scripted controller, begun.
struct Rig : Fakes<ScriptedController> {
  ControllerScript script;
  HostApplication app;

  explicit Rig(std::uint32_t telemetry_divider = 1000)
      : app(hardware(), ScriptedController::Config{&script}, rig_config(telemetry_divider)) {
    app.begin();
  }

  // One control period: a fresh scan, the tick, one loop pass.
  bool period(const hal::PressureCounts& counts = {1000, 1100, 1200, 1300, 1400, 1500, 1600}) {
    adc.publish(counts);
    tick.fire();
    return app.poll();
  }

  void send(telemetry::CommandCode code, float value = 0.0f) {
    const auto frame = command_frame(code, value);
    link.inject(frame);
  }

  std::vector<telemetry::Message> sent_messages(int* errors = nullptr) const {
    return decode_all(link.sent_frames(), errors);
  }
};

}  // namespace hmcl::firmware::testing
