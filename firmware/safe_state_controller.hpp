// The bring-up controller: whatever it is told, it asks for the safe state
// (inlets closed, vents open). It lets the firmware, the board wiring and the
// serial protocol be brought up on the bench before the real control step
// exists; start/stop are accepted so the host tools can be exercised, but the
// valves never move. Replace it by the core's control step (see
// controller.hpp) once that is written.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/controller.hpp"
#include "hmcl/hal/bench_channels.hpp"
#include "hmcl/io/sensor_sample.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::firmware {

struct SafeStateController {
  struct State {
    bool started = false;
  };
  struct Config {
    hal::ValveCodes safe_codes{};
  };
  struct Outputs {
    std::array<std::uint16_t, layout::kGasValveCount> dac_codes{};
    std::array<float, layout::kGasValveCount> conductances{};
    std::uint16_t status = 0;
    std::uint16_t fault_code = telemetry::kFaultCodeNone;
  };
  struct Reply {
    telemetry::CommandResult result = telemetry::CommandResult::ok;
    float value_in_effect = 0.0f;
  };

  static void reset(State& state, const Config&) { state = State{}; }
  static bool running(const State& state) { return state.started; }

  static Outputs step(State&, const Config& config, const io::SensorSample&) {
    Outputs outputs{};
    outputs.dac_codes = config.safe_codes;
    outputs.status = telemetry::status_bits::kSafeState;
    return outputs;
  }

  static Reply apply_command(State& state, const Config&, telemetry::CommandCode code, float value) {
    switch (code) {
      case telemetry::CommandCode::start: state.started = true; return {telemetry::CommandResult::ok, 1.0f};
      case telemetry::CommandCode::stop: state.started = false; return {telemetry::CommandResult::ok, 0.0f};
      case telemetry::CommandCode::ping: return {telemetry::CommandResult::ok, value};
      default: return {telemetry::CommandResult::unknown_command, 0.0f};
    }
  }
};

static_assert(Controller<SafeStateController> && !HoldsVents<SafeStateController>);

}  // namespace hmcl::firmware
