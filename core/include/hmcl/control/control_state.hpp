// The controller's state between steps, what a step reports, and what
// changes the state outside a step: a reset, a new configuration, a fault
// found by whoever runs the step, a calibration's result (control_step.hpp
// is the step itself, command_handling.hpp the commands).
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/calibration/sensor_calibration_procedure.hpp"
#include "hmcl/control/control_config.hpp"
#include "hmcl/control/cushion_charge.hpp"
#include "hmcl/control/fbl_controller.hpp"
#include "hmcl/control/reference_generator.hpp"
#include "hmcl/estimation/ekf.hpp"
#include "hmcl/safety/gas_balance.hpp"
#include "hmcl/safety/overrun_watch.hpp"
#include "hmcl/safety/supervisor.hpp"

namespace hmcl::control {

// What one step did, for telemetry, CSV and tests.
template <typename T>
struct StepReport {
  T v_ref_m3{};
  model::BenchState<T> estimate = model::BenchState<T>::Zero();
  model::BenchPressures<T> estimated_pressures_pa = model::BenchPressures<T>::Zero();
  T collective_capacitance_kg_per_pa{};
  FblCommand<T> fbl{};
  model::BenchPressures<T> measured_gauge_pa = model::BenchPressures<T>::Zero();  // this sample's readings
  std::uint8_t usable_mask = 0;
  std::uint8_t railed_mask = 0;  // enabled channels at the top code (safety::SupervisorInputs::railed_mask)
  std::uint8_t rejected_mask = 0;
  std::array<float, layout::kPressureChannelCount> normalized_innovation_squared{};
  // The estimated path resistances (Pa·s/m³) the controller used this step.
  T mitral_resistance_estimate{}, aortic_resistance_estimate{}, systemic_resistance_estimate{};
  bool model_disagreement = false;  // this sample: two or more channels beyond the gate
  int beat_index = 0;
};

template <typename T>
struct ValveOutputs {
  std::array<std::uint16_t, layout::kGasValveCount> dac_codes{};
  model::GasConductances<T> conductances = model::GasConductances<T>::Zero();  // what the codes give
  std::uint16_t status = 0;      // status_bits
  std::uint16_t fault_code = 0;  // safety::faults, latched
  std::uint8_t held_vents = 0;   // bit v: vent v held shut by the safe state (safety::held_vents)
};

template <typename T>
struct ControlState {
  estimation::Ekf<T> ekf{};
  ReferenceGenerator<T> reference{};
  ReferenceSettings<T> requested{};
  FblMemory<T> fbl{};
  safety::SupervisorState supervisor{};
  model::GasConductances<T> applied = model::GasConductances<T>::Zero();
  T p1_ref_pa{};  // absolute
  bool running = false;
  // The transducer calibration (a command): while active it has the valves,
  // and the estimator and controller wait.
  calibration::SensorCalibrationProcedure<T> calibration{};
  bool calibration_taken = false;  // its result is in the configuration
  safety::LiquidBalance<T> liquid_balance{};  // the measured heads against the stated fill
  safety::GasBalance<T> gas_balance{};        // the measured gas masses against what the valves passed
  CushionCharge<T> cushion_charge{};  // set_ao/la_cushion_mmhg: acts while running
  std::uint32_t step_index = 0;
  StepReport<T> report{};
};

template <typename T>
void reset(ControlState<T>& s, const ControlConfig<T>& c) {
  s = ControlState<T>{};
  s.requested = c.reference;
  s.reference.reset(c.reference, c.control_period_s);
  s.p1_ref_pa = c.bench.atmospheric_pressure_pa + c.p1_ref_gauge_pa;
  s.applied = safety::safe_state_conductances(c.max_conductances(), 0);
}

// A new configuration while stopped: the state starts over as after reset,
// except the faults latched under the old one, which stay latched until
// clear_faults (docs/control.md §7): an upload is not a way to clear them,
// nor to shorten the run a cause must be gone for before they clear.
// The last calibration's report stays too (what it found is still news).
template <typename T>
void reconfigure(ControlState<T>& s, const ControlConfig<T>& c) {
  const std::uint16_t latched = s.supervisor.latched;
  const auto absent_run = s.supervisor.absent_run;  // how long each cause has been gone (clear_faults)
  const calibration::SensorCalibrationProcedure<T> last_calibration = s.calibration;
  const bool taken = s.calibration_taken;
  reset(s, c);
  s.supervisor.latched = latched;
  s.supervisor.absent_run = absent_run;
  s.calibration = last_calibration;
  s.calibration_taken = taken;
}

// A fault found outside the step, by whoever runs it (the firmware's
// timing: safety::faults::kOverrun): latched as the supervisor's own are, so
// the next step is in the safe state and only clear_faults clears it.
template <typename T>
void latch_fault(ControlState<T>& s, std::uint16_t fault_bits) {
  s.supervisor.latched = static_cast<std::uint16_t>(s.supervisor.latched | fault_bits);
}

// A copy of a target's core (the lockstep mirror, a replay) after one of
// the target's frames: late periods latched the target's `overrun` after
// it, by the application's rule (safety/overrun_watch.hpp); the copy does
// the same from the frame's overrun status bit.
template <typename T>
void follow_target_timing(ControlState<T>& s, safety::OverrunWatch& watch, bool frame_was_late) {
  if (watch.note(frame_was_late)) latch_fault(s, safety::faults::kOverrun);
}

// After a step: a calibration that has just succeeded becomes the
// configuration's transducer lines (and the state starts over on them, as
// after an upload). True when `c` changed: a board stores it as it would an
// uploaded configuration.
template <typename T>
bool take_calibration(ControlState<T>& s, ControlConfig<T>& c) {
  if (s.calibration.report().phase != calibration::Phase::succeeded || s.calibration_taken) return false;
  c.sensors = s.calibration.calibrated(c.sensors);
  reconfigure(s, c);
  s.calibration_taken = true;
  return true;
}

}  // namespace hmcl::control
