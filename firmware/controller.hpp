// What the application needs from a controller: the operations of the core's
// control step (core/include/hmcl/control/control_step.hpp) bound into one
// type, so the application can be tested with a double and run on the board
// with the bring-up SafeStateController or the core (CoreController,
// core_controller.hpp).
#pragma once

#include <array>
#include <concepts>
#include <utility>
#include <cstdint>
#include <span>

#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/io/sensor_sample.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::firmware {

// The step's output: one code per valve, the conductance each code gives,
// and what the supervisor says.
template <typename O>
concept ValveOutputsLike = requires(const O& outputs, int valve) {
  { outputs.dac_codes } -> std::convertible_to<std::array<std::uint16_t, layout::kGasValveCount>>;
  { static_cast<float>(outputs.conductances[valve]) };
  { outputs.status } -> std::convertible_to<std::uint16_t>;
  { outputs.fault_code } -> std::convertible_to<std::uint16_t>;
};

template <typename R>
concept CommandReplyLike = requires(const R& reply) {
  { reply.result } -> std::convertible_to<telemetry::CommandResult>;
  { reply.value_in_effect } -> std::convertible_to<float>;
};

// A run is on from an accepted start until stop (always accepted), a fault
// or a reset; running() is the one place that says so.
template <typename C>
concept Controller = requires(typename C::State& state, const typename C::State& const_state,
                              const typename C::Config& config, const io::SensorSample& sample,
                              telemetry::CommandCode code, float value) {
  { C::reset(state, config) } -> std::same_as<void>;
  { C::step(state, config, sample) } -> ValveOutputsLike;
  { C::apply_command(state, config, code, value) } -> CommandReplyLike;
  { C::running(const_state) } -> std::same_as<bool>;
};

// Optional: a controller whose safe state holds some vents shut (the core's
// ordered venting, docs/control.md §7): bit v of its outputs' held_vents is
// valve v. While it does not drive, the application writes the board's safe
// codes with those vents shut (application.hpp); a controller without it
// gets the board's safe state as it is.
template <typename C>
concept HoldsVents = Controller<C> && requires(typename C::State& state, const typename C::Config& config,
                                               const io::SensorSample& sample) {
  { C::step(state, config, sample).held_vents } -> std::convertible_to<std::uint8_t>;
};

// Optional: a controller that knows estimates (V_LV, V_ref, capacitance...)
// fills them into the decimated Telemetry message.
template <typename C>
concept FillsTelemetry = Controller<C> && requires(const typename C::State& state, const typename C::Config& config,
                                                   telemetry::Telemetry& message) {
  { C::fill_telemetry(state, config, message) } -> std::same_as<void>;
};

// Optional: a controller that latches a fault the application found (late
// steps: safety::faults::kOverrun) as its own, until clear_faults.
template <typename C>
concept LatchesFaults = Controller<C> && requires(typename C::State& state, std::uint16_t fault_bits) {
  { C::latch_fault(state, fault_bits) } -> std::same_as<void>;
};

// Optional: a controller whose configuration is a config blob
// (config/control_config_blob.hpp) takes new configurations over the link
// (ConfigChunk frames) while stopped. decode_config() checks the blob and
// that it fits the board; it is given the configuration in effect, for a
// controller whose configuration no blob holds (the host's double core takes
// only the blob of its own, docs/formats.md, "Logs"). reconfigure() starts
// the state over with a new configuration but keeps latched faults latched
// (only clear_faults clears them). sensor_calibration() is the counts -> Pa
// line the configuration holds, for the gauge pressures in Telemetry;
// cushions_vented() whether the last sample read every cushion vented (a
// flash write waits for it: save_config).
template <typename C>
concept AcceptsConfigBlob =
    Controller<C> && requires(std::span<const std::uint8_t> blob, const config::BoardConstraints& board,
                              typename C::Config& decoded, const typename C::Config& active,
                              typename C::State& state) {
      { C::decode_config(blob, board, active, decoded) } -> std::same_as<config::DecodeResult>;
      C::reconfigure(state, active);
      { C::sensor_calibration(active) } -> std::convertible_to<io::SensorCalibration<float>>;
      { C::cushions_vented(std::as_const(state)) } -> std::same_as<bool>;
    };

// Optional: a controller that calibrates its transducers on a command
// (docs/control.md §9). After every step take_calibration() folds a
// calibration that has just succeeded into the configuration (true: the
// configuration changed, as by an upload); calibration_active() says whether
// one is on, calibration_report() what the last one found, for the
// CalibrationReport frame, and config_crc() the changed configuration's CRC.
template <typename C>
concept Calibrates = AcceptsConfigBlob<C> && requires(typename C::State& state, const typename C::State& const_state,
                                                      typename C::Config& config) {
  { C::take_calibration(state, config) } -> std::same_as<bool>;
  { C::calibration_active(const_state) } -> std::same_as<bool>;
  { C::calibration_report(const_state) } -> std::same_as<telemetry::CalibrationReport>;
  { C::config_crc(config, std::span<std::uint8_t>{}) } -> std::same_as<std::uint16_t>;
};

}  // namespace hmcl::firmware
