// The commands the controller takes between steps (apply_command: start,
// stop, set-points, clear_faults, calibrate, the cushions' charge) and what
// their acks report; the firmware's own commands (save_config,
// test_step_load) are its application's (firmware/application.hpp).
#pragma once

#include <cstdint>

#include "hmcl/control/command.hpp"
#include "hmcl/control/control_state.hpp"
#include "hmcl/units.hpp"

namespace hmcl::control {

// A cushion within this of atmospheric is vented (save_config's condition).
inline constexpr double kVentedCushionGaugePa = 666.6;  // 5 mmHg

// Every tank's cushion read, at the last sample, within
// kVentedCushionGaugePa of atmospheric: the bench can be left unsupervised
// for a flash erase (docs/firmware.md, save_config).
template <typename T>
bool cushions_vented(const ControlState<T>& s) {
  bool vented = true;
  for (int t = 0; t < model::kLiquidTankCount; ++t) {
    const int gas = model::tank_gas_index(t);
    vented = vented && ((s.report.usable_mask >> gas) & 1u) && s.report.measured_gauge_pa[gas] <= T(kVentedCushionGaugePa);
  }
  return vented;
}

struct CommandReply {
  CommandResult result = CommandResult::ok;
  float value_in_effect = 0.0f;
};

// The set-point a set_* command sets, as it is now held (in the command's
// unit): what its ack says, accepted or not (docs/formats.md, CommandAck).
// Held in SI, so it may differ from the value sent by the unit conversion's
// rounding.
template <typename T>
float set_point_in_effect(const ControlState<T>& s, const ControlConfig<T>& c, CommandCode code) {
  switch (code) {
    case CommandCode::set_heart_rate_bpm: return float(s.requested.heart_rate_bpm);
    case CommandCode::set_v_ref_max_ml: return float(units::m3_to_ml(s.requested.v_max_m3));
    case CommandCode::set_v_ref_min_ml: return float(units::m3_to_ml(s.requested.v_min_m3));
    case CommandCode::set_p1_ref_mmhg: return float(units::pa_to_mmhg(s.p1_ref_pa - c.bench.atmospheric_pressure_pa));
    default: return 0.0f;
  }
}

// Commands from the serial link. Set-points are range-checked; HR and V_ref
// changes take effect at the next beat.
template <typename T>
CommandReply apply_command(ControlState<T>& s, const ControlConfig<T>& c, CommandCode code, float value) {
  const T v = T(value);
  const bool finite = value == value && value - value == 0.0f;
  auto reject = [&](float now) { return CommandReply{CommandResult::rejected_out_of_range, now}; };
  switch (code) {
    case CommandCode::start:
      if (s.calibration.active()) return {CommandResult::rejected_while_calibrating, 0.0f};
      if (s.supervisor.latched != 0 || !s.ekf.initialized()) return {CommandResult::rejected_while_faulted, 0.0f};
      if (!s.running) {
        s.reference.reset(s.requested, c.control_period_s);
        s.fbl = FblMemory<T>{};
        s.running = true;
      }
      return {CommandResult::ok, 1.0f};
    case CommandCode::stop:
      s.running = false;
      s.calibration.abort(calibration::Failure::stopped);
      return {CommandResult::ok, 0.0f};
    case CommandCode::calibrate:
      // From the bench at rest: its result replaces the transducer lines
      // (take_calibration); the estimator starts again after it.
      if (s.running) return {CommandResult::rejected_while_running, 0.0f};
      if (s.calibration.active()) return {CommandResult::rejected_while_calibrating, 1.0f};
      if (s.supervisor.latched != 0) return {CommandResult::rejected_while_faulted, 0.0f};
      s.calibration.begin(c.calibration, c.bench, c.sensors, c.control_period_s);
      s.calibration_taken = false;
      s.ekf = {};
      return {CommandResult::ok, s.calibration.active() ? 1.0f : 0.0f};
    case CommandCode::set_heart_rate_bpm:
      if (!finite || !(v >= T(kMinHeartRateBpm) && v <= T(kMaxHeartRateBpm))) {
        return reject(float(s.requested.heart_rate_bpm));
      }
      s.requested.heart_rate_bpm = v;
      break;
    case CommandCode::set_v_ref_max_ml: {
      const T m3 = units::ml_to_m3(v);
      if (!finite || !(m3 > s.requested.v_min_m3 && m3 < c.safety.max_lv_volume_m3)) {
        return reject(float(units::m3_to_ml(s.requested.v_max_m3)));
      }
      s.requested.v_max_m3 = m3;
      break;
    }
    case CommandCode::set_v_ref_min_ml: {
      const T m3 = units::ml_to_m3(v);
      if (!finite || !(m3 > c.safety.min_lv_volume_m3 && m3 < s.requested.v_max_m3)) {
        return reject(float(units::m3_to_ml(s.requested.v_min_m3)));
      }
      s.requested.v_min_m3 = m3;
      break;
    }
    case CommandCode::set_p1_ref_mmhg: {
      const T pa = units::mmhg_to_pa(v);
      // Below the tanks' limit (no inlet feeds a tank from above it), and
      // below the compressor: above it g1 could never lift P1 to the target.
      if (!finite || !(pa >= T(0) && pa < c.safety.max_balance_gauge_pa && pa < c.safety.max_tank_gauge_pa &&
                       pa + c.bench.atmospheric_pressure_pa < c.bench.compressor_pressure_pa)) {
        return reject(float(units::pa_to_mmhg(s.p1_ref_pa - c.bench.atmospheric_pressure_pa)));
      }
      s.p1_ref_pa = c.bench.atmospheric_pressure_pa + pa;
      return {CommandResult::ok, set_point_in_effect(s, c, code)};
    }
    case CommandCode::clear_faults: {
      // A filter that diverged or that the samples kept contradicting would
      // latch the same fault at the next step: it starts again from the next
      // sample, as after reset.
      if (s.supervisor.latched & (safety::faults::kEstimatorDiverged | safety::faults::kSensorImplausible)) {
        s.ekf = {};
      }
      // A cause judged on the readings stays latched until it has been gone
      // for a run (the ack names what stays); the rest clear, and latch
      // again at the next step if still present.
      const std::uint16_t kept = safety::persisting_causes(s.supervisor, c.safety);
      s.supervisor.latched = kept;
      safety::restart_estimator_runs(s.supervisor);
      s.gas_balance.restart();
      if (kept != 0) return {CommandResult::rejected_cause_persists, float(kept)};
      return {CommandResult::ok, 0.0f};
    }
    case CommandCode::ping:
      return {CommandResult::ok, value};
    case CommandCode::set_ao_cushion_mmhg:
    case CommandCode::set_la_cushion_mmhg: {
      // Taken in any state; the charge acts while running (stopped, the safe
      // state vents the cushions), and a new target replaces the old one.
      const int cushion = code == CommandCode::set_ao_cushion_mmhg ? 0 : 1;
      if (!s.cushion_charge.request(c, s.p1_ref_pa, cushion, value)) return reject(s.cushion_charge.value_in_effect(cushion));
      return {CommandResult::ok, s.cushion_charge.value_in_effect(cushion)};
    }
    default:
      return {CommandResult::unknown_command, 0.0f};
  }
  s.reference.request(s.requested);
  return {CommandResult::ok, set_point_in_effect(s, c, code)};
}

}  // namespace hmcl::control
