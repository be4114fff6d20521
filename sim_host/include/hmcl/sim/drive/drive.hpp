// What moves the bench's valves in a run: each control period a drive turns
// the ADC sample into gas-valve conductances, and says what it was aiming at.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>

#include "hmcl/calibration/sensor_calibration_procedure.hpp"
#include "hmcl/control/control_step.hpp"
#include "hmcl/model/bench_state.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/sim/drive/supervisor_channels.hpp"
#include "hmcl/sim/plant/sensor_model.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::sim {

inline constexpr double kNotAvailable = std::numeric_limits<double>::quiet_NaN();

struct DriveStep {
  // Either conductances for the plant directly, or valve DAC codes that the
  // actuator model turns into conductances at the bench's true pressures.
  model::GasConductances<double> conductances = model::GasConductances<double>::Zero();
  bool drives_valve_codes = false;
  std::array<std::uint16_t, layout::kGasValveCount> dac_codes{};
  double v_ref_m3 = kNotAvailable;
  double v_lv_estimate_m3 = kNotAvailable;
  model::BenchPressures<double> estimated_pressures_pa =
      model::BenchPressures<double>::Constant(kNotAvailable);
  double collective_capacitance_kg_per_pa = kNotAvailable;  // eq. 53 on the drive's own state
  int beat_index = 0;
  unsigned status = 0;
  unsigned fault_code = 0;
  double pressure_error_pa = kNotAvailable;  // FBL e_P, for the CSV
  // The estimator's path resistances (Pa·s/m³) and its sample verdict.
  double r_mitral_estimate_pa_s_per_m3 = kNotAvailable;
  double r_ao_estimate_pa_s_per_m3 = kNotAvailable;
  double r_sys_estimate_pa_s_per_m3 = kNotAvailable;
  bool model_disagreement = false;
  std::optional<SupervisorChannels> supervisor;  // none without a controller (open loop)
};

// The channels' counts of a core's supervisor after its step; a channel is
// implausible by the rule safety::evaluate latches sensor_implausible on.
inline SupervisorChannels supervisor_channels(const safety::SupervisorState& supervisor,
                                              std::uint16_t max_rejected_steps) {
  SupervisorChannels channels;
  channels.rejected_samples = supervisor.rejected_total;
  channels.gas_imbalance_mask = supervisor.gas_imbalance_mask;
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    if (supervisor.rejected_run[std::size_t(ch)] > max_rejected_steps) {
      channels.implausible_mask = static_cast<std::uint8_t>(channels.implausible_mask | (1u << ch));
    }
  }
  return channels;
}

// A core's calibration report in double.
template <typename T>
calibration::CalibrationReport<double> report_in_double(const calibration::CalibrationReport<T>& r) {
  calibration::CalibrationReport<double> d;
  d.phase = r.phase;
  d.failure = r.failure;
  d.channel = r.channel;
  d.failure_value = double(r.failure_value);
  for (int i = 0; i < layout::kPressureChannelCount; ++i) {
    d.offset_pa[i] = double(r.offset_pa[i]);
    d.span_error[i] = double(r.span_error[i]);
  }
  d.hold_gauge_pa = double(r.hold_gauge_pa);
  d.head_pa = double(r.head_pa);
  d.periods = r.periods;
  return d;
}

// What a core knew after its step, into a DriveStep whose valve outputs and
// `status` are already set (the host core's own, or a target's mirrored).
template <typename T>
void describe_core_step(DriveStep& d, const control::ControlState<T>& state, const control::ControlConfig<T>& config) {
  const auto& r = state.report;
  const bool running = (d.status & telemetry::status_bits::kRunning) != 0;
  d.v_ref_m3 = running ? double(r.v_ref_m3) : kNotAvailable;
  d.v_lv_estimate_m3 = double(r.estimate[model::kLvLiquidVolume]);
  for (int i = 0; i < layout::kPressureChannelCount; ++i) d.estimated_pressures_pa[i] = double(r.estimated_pressures_pa[i]);
  d.collective_capacitance_kg_per_pa = double(r.collective_capacitance_kg_per_pa);
  d.beat_index = r.beat_index;
  d.pressure_error_pa = double(r.fbl.pressure_error_pa);
  d.r_mitral_estimate_pa_s_per_m3 = double(r.mitral_resistance_estimate);
  d.r_ao_estimate_pa_s_per_m3 = double(r.aortic_resistance_estimate);
  d.r_sys_estimate_pa_s_per_m3 = double(r.systemic_resistance_estimate);
  d.model_disagreement = r.model_disagreement;
  d.supervisor = supervisor_channels(state.supervisor, config.safety.max_rejected_steps);
}

struct LockstepReport;  // lockstep_drive.hpp

class Drive {
 public:
  virtual ~Drive() = default;
  virtual DriveStep step(long period_index, const AdcSample& sample) = 0;
  // A command as the serial link would bring it (scenario events); applied
  // before the next step. Drives without a controller refuse every command.
  virtual telemetry::CommandResult command(telemetry::CommandCode, float) {
    return telemetry::CommandResult::unknown_command;
  }
  // What the run saw of a target on a link; none for a drive on the host.
  virtual const LockstepReport* target_report() const { return nullptr; }
  // Writes `bytes` of noise on the link before the next frame (a scenario's
  // fault.link_garbage_bytes); false for a drive without a link.
  virtual bool inject_link_garbage(std::size_t /*bytes*/) { return false; }
  // The last transducer calibration (docs/control.md §9); none for a drive
  // without a controller or before any.
  virtual std::optional<calibration::CalibrationReport<double>> calibration_report() const { return std::nullopt; }
};

// A periodic g2/g3 schedule at the heart rate (systole: fill the LV cushion
// from Tank 1; diastole: vent it), with P1 held by the paper's eq. 63 on the
// measured P1. It makes the bench beat without any volume feedback.
std::unique_ptr<Drive> make_open_loop_drive(const Scenario& scenario, const SensorModel& sensors);

// The core's control step (EKF, reference, controller, supervisor, valve
// map) in the scenario's scalar type, started at the first period.
std::unique_ptr<Drive> make_closed_loop_drive(const Scenario& scenario);

}  // namespace hmcl::sim
