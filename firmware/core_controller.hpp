// The core's control step (core/include/hmcl/control/control_step.hpp) as a
// Controller for the application: the free functions bound into one type.
// The float instantiation also takes its configuration as a config blob
// (AcceptsConfigBlob), which is how main.cpp gets the board's default
// configuration and how a host uploads a new one.
#pragma once

#include <concepts>
#include <cstdint>
#include <limits>
#include <span>
#include <type_traits>

#include "firmware/controller.hpp"
#include "hmcl/calibration/calibration_frame.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/control/control_step.hpp"
#include "hmcl/units.hpp"

namespace hmcl::firmware {

template <typename T>
struct CoreController {
  using State = control::ControlState<T>;
  using Config = control::ControlConfig<T>;

  static void reset(State& state, const Config& config) { control::reset(state, config); }
  static void reconfigure(State& state, const Config& config) { control::reconfigure(state, config); }
  static auto step(State& state, const Config& config, const io::SensorSample& sample) {
    return control::step(state, config, sample);
  }
  static control::CommandReply apply_command(State& state, const Config& config, telemetry::CommandCode code,
                                             float value) {
    return control::apply_command(state, config, code, value);
  }
  static void latch_fault(State& state, std::uint16_t fault_bits) { control::latch_fault(state, fault_bits); }
  // A calibration has the valves as a run does (and uploads wait for both).
  static bool running(const State& state) { return state.running || state.calibration.active(); }
  static bool take_calibration(State& state, Config& config) { return control::take_calibration(state, config); }
  static bool calibration_active(const State& state) { return state.calibration.active(); }
  static bool cushions_vented(const State& state) { return control::cushions_vented(state); }
  static telemetry::CalibrationReport calibration_report(const State& state) {
    return calibration::report_frame(state.calibration.report());
  }
  // The CRC a configuration's blob has (the blob holds floats: a double
  // configuration is taken field by field), encoded in `scratch`.
  static std::uint16_t config_crc(const Config& config, std::span<std::uint8_t> scratch) {
    if constexpr (std::same_as<T, float>) {
      return config::encode(config, scratch).crc;
    } else {
      control::ControlConfig<float> as_float{};
      config::visit_fields(
          [](config::Field, std::uint8_t, auto& to, const auto& from) {
            to = static_cast<std::remove_cvref_t<decltype(to)>>(from);
          },
          as_float, config);
      return config::encode(as_float, scratch).crc;
    }
  }

  // What the last step knew, for the decimated Telemetry frame. V_ref is
  // NaN while the controller is not running (there is no reference then).
  static void fill_telemetry(const State& state, const Config&, telemetry::Telemetry& message) {
    const auto& report = state.report;
    message.v_lv_estimate_ml = static_cast<float>(units::m3_to_ml(report.estimate[model::kLvLiquidVolume]));
    message.v_ref_ml = state.running ? static_cast<float>(units::m3_to_ml(report.v_ref_m3))
                                     : std::numeric_limits<float>::quiet_NaN();
    constexpr T kMgPerKg = T(1.0e6);
    message.collective_capacitance_mg_per_mmhg =
        static_cast<float>(report.collective_capacitance_kg_per_pa * kMgPerKg * T(units::kPaPerMmHg));
    message.heart_rate_bpm = static_cast<float>(state.reference.heart_rate_bpm());
    message.r_ao_estimate_dyn_s_cm5 = static_cast<float>(units::pa_s_m3_to_dyn_s_cm5(report.aortic_resistance_estimate));
    message.r_sys_estimate_dyn_s_cm5 =
        static_cast<float>(units::pa_s_m3_to_dyn_s_cm5(report.systemic_resistance_estimate));
    message.r_mitral_estimate_dyn_s_cm5 =
        static_cast<float>(units::pa_s_m3_to_dyn_s_cm5(report.mitral_resistance_estimate));
    message.fault_code = state.supervisor.latched;
  }

  // The blob is for ControlConfig<float> only.
  static config::DecodeResult decode_config(std::span<const std::uint8_t> blob, const config::BoardConstraints& board,
                                            const Config& /*active*/, Config& decoded)
    requires std::same_as<T, float>
  {
    return config::decode_for_board(blob, board, decoded);
  }
  static io::SensorCalibration<float> sensor_calibration(const Config& active)
    requires std::same_as<T, float>
  {
    return active.sensors;
  }
};

static_assert(AcceptsConfigBlob<CoreController<float>>);
static_assert(Calibrates<CoreController<float>>);
static_assert(!AcceptsConfigBlob<CoreController<double>>);
static_assert(FillsTelemetry<CoreController<float>>);
static_assert(HoldsVents<CoreController<float>> && HoldsVents<CoreController<double>>);
static_assert(LatchesFaults<CoreController<float>>);

}  // namespace hmcl::firmware
